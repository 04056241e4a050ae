# liftmpc::types: the plain OCP / estimate / solution structs (header-only, no deps).
add_library(liftmpc_types INTERFACE)
add_library(liftmpc::types ALIAS liftmpc_types)
target_include_directories(liftmpc_types INTERFACE
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
  $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
target_compile_features(liftmpc_types INTERFACE cxx_std_20)

# liftmpc::json: JSON forms of the plain structs (nlohmann-json, header-only in Debian).
file(GLOB LIFTMPC_JSON_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/*.cpp)
if(LIFTMPC_JSON_SOURCES)
  find_package(nlohmann_json 3 REQUIRED)
  add_library(liftmpc_json STATIC ${LIFTMPC_JSON_SOURCES})
  add_library(liftmpc::json ALIAS liftmpc_json)
  target_link_libraries(liftmpc_json PUBLIC liftmpc_types PRIVATE nlohmann_json::nlohmann_json)
endif()
