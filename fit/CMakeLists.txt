# liftmpc-fit: the offline Ceres tool (parameter estimation, Gauss-Newton cost
# verification). Ceres is used here only; the online solver uses ceres/jet.h.
if(NOT LIFTMPC_BUILD_FIT)
  return()
endif()
find_package(Ceres QUIET)
find_package(nlohmann_json 3 QUIET)
if(NOT TARGET Ceres::ceres OR NOT nlohmann_json_FOUND OR NOT TARGET liftmpc_models)
  message(STATUS "liftmpc-fit: skipped (needs Ceres, nlohmann_json and liftmpc_models)")
  return()
endif()

set(_fit_sources src/collocation.cpp src/data.cpp src/identify.cpp)
set(_fit_libs liftmpc_models Ceres::ceres nlohmann_json::nlohmann_json Eigen3::Eigen)
# The verification needs the solver (and the JSON reader for OCP files).
if(TARGET liftmpc_solver AND TARGET liftmpc_json AND EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/src/verify.cpp)
  list(APPEND _fit_sources src/verify.cpp)
  list(APPEND _fit_libs liftmpc_solver liftmpc_json)
  set(LIFTMPC_FIT_HAVE_VERIFY ON PARENT_SCOPE)
  set(LIFTMPC_FIT_HAVE_VERIFY ON)
else()
  message(STATUS "liftmpc-fit: 'verify' disabled (needs liftmpc_solver and liftmpc_json)")
endif()

add_library(liftmpc_fit_core STATIC ${_fit_sources})
target_include_directories(liftmpc_fit_core PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(liftmpc_fit_core PUBLIC ${_fit_libs})
if(LIFTMPC_FIT_HAVE_VERIFY)
  target_compile_definitions(liftmpc_fit_core PUBLIC LIFTMPC_FIT_HAVE_VERIFY=1)
endif()

add_executable(liftmpc-fit src/main.cpp)
target_link_libraries(liftmpc-fit PRIVATE liftmpc_fit_core)
install(TARGETS liftmpc-fit RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
