# liftmpc::client (consumer library of liftmpc-service) and the liftmpc-client CLI
# (install rules and the package config: cmake/install.cmake).
if(NOT LIFTMPC_BUILD_DDS)
  return()
endif()
if(NOT TARGET liftmpc_dds)
  message(STATUS "liftmpc client: liftmpc_dds not available, skipping liftmpc_client and liftmpc-client")
  return()
endif()

# --- library ---------------------------------------------------------------------
add_library(liftmpc_client STATIC src/client.cpp)
add_library(liftmpc::client ALIAS liftmpc_client)
target_include_directories(liftmpc_client PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
  $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
# Public headers use only the plain structs; DDS stays private (link-only for consumers).
target_link_libraries(liftmpc_client PUBLIC liftmpc_types Threads::Threads PRIVATE liftmpc_dds)
set_target_properties(liftmpc_client PROPERTIES EXPORT_NAME client)

# References by name (liftmpc/references.hpp): plain structs + the model registry, no DDS.
if(TARGET liftmpc_models)
  find_package(nlohmann_json 3 REQUIRED)
  add_library(liftmpc_references STATIC src/references.cpp)
  add_library(liftmpc::references ALIAS liftmpc_references)
  target_include_directories(liftmpc_references PUBLIC
    $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
    $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
  target_link_libraries(liftmpc_references PUBLIC liftmpc_types PRIVATE liftmpc_models nlohmann_json::nlohmann_json)
endif()

# --- CLI -------------------------------------------------------------------------
find_package(CLI11 CONFIG QUIET)
if(CLI11_FOUND AND TARGET liftmpc_json AND TARGET liftmpc_logging)
  set(_cli_src cli/main.cpp cli/diagnostics_view.cpp)
  set(_cli_libs liftmpc_client liftmpc_json liftmpc_logging CLI11::CLI11)
  # closed-loop needs the benchmark problems, the models, the integrators and the
  # solver's Simulator (the plant).
  set(_have_closed_loop ON)
  foreach(t liftmpc_ocp liftmpc_integrators liftmpc_models liftmpc_solver)
    if(NOT TARGET ${t})
      set(_have_closed_loop OFF)
    endif()
  endforeach()
  if(_have_closed_loop AND EXISTS ${PROJECT_SOURCE_DIR}/solver/include/liftmpc/problems.hpp)
    list(APPEND _cli_src cli/closed_loop.cpp cli/scenario.cpp)
    list(APPEND _cli_libs liftmpc_references nlohmann_json::nlohmann_json liftmpc_solver liftmpc_ocp liftmpc_integrators liftmpc_models)
  else()
    set(_have_closed_loop OFF)
    message(STATUS "liftmpc-client: closed-loop disabled (needs liftmpc_ocp, liftmpc_integrators, liftmpc_models, liftmpc_solver)")
  endif()
  add_executable(liftmpc-client ${_cli_src})
  target_link_libraries(liftmpc-client PRIVATE ${_cli_libs})
  if(_have_closed_loop)
    target_compile_definitions(liftmpc-client PRIVATE LIFTMPC_CLIENT_CLOSED_LOOP=1)
  endif()
  install(TARGETS liftmpc-client RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR} COMPONENT runtime)
else()
  message(STATUS "liftmpc-client: CLI disabled (needs CLI11, liftmpc_json and liftmpc_logging)")
endif()

# Install rules and the package config (liftmpc::client and the other SDK
# components): cmake/install.cmake.
