# liftmpc_service_core (the service as a library) and liftmpc-service.
# Needs liftmpc_dds (idl/) and liftmpc_solver; skipped (with a message) otherwise.
if(NOT LIFTMPC_BUILD_DDS)
  return()
endif()
find_package(spdlog CONFIG REQUIRED)  # Debian: libspdlog-dev (scripts/setup.sh)
# Logging (src/logging.hpp: levels, UTC timestamps, Fast DDS's log routed in), shared by
# liftmpc-service and liftmpc-client (--log-level, docs/observability.md).
if(TARGET liftmpc_dds)
  add_library(liftmpc_logging STATIC src/logging.cpp)
  target_include_directories(liftmpc_logging PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/src)
  target_link_libraries(liftmpc_logging PUBLIC spdlog::spdlog PRIVATE fastrtps)
endif()
if(NOT TARGET liftmpc_dds OR NOT TARGET liftmpc_solver)
  message(STATUS "liftmpc-service: needs liftmpc_dds and liftmpc_solver; skipped")
  return()
endif()
add_library(liftmpc_service_core STATIC src/service.cpp src/dds_endpoints.cpp src/ocp_runner.cpp
            src/worker_pool.cpp src/memory_budget.cpp src/statistics.cpp src/ownership.cpp
            src/diagnostics.cpp src/group_membership.cpp)
add_library(liftmpc::service_core ALIAS liftmpc_service_core)
target_include_directories(liftmpc_service_core PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
# The parts' headers (service/src/*.hpp) for the unit tests of tests/service.
target_include_directories(liftmpc_service_core INTERFACE ${CMAKE_CURRENT_SOURCE_DIR}/src)
target_link_libraries(liftmpc_service_core PUBLIC liftmpc_dds liftmpc_solver Threads::Threads)

find_package(CLI11 CONFIG REQUIRED)
add_executable(liftmpc-service src/main.cpp)
# --definitions DIR: JSON files, the service's validation, a client that defines them.
target_link_libraries(liftmpc-service PRIVATE liftmpc_service_core CLI11::CLI11 liftmpc_logging liftmpc_client liftmpc_json
                      liftmpc_ocp)
install(TARGETS liftmpc-service RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
