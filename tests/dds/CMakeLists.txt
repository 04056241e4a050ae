# DDS tests: real participants on loopback, each test on its own domain id
# (contract: 120-126, service: 130-139).
if(NOT TARGET liftmpc_dds OR NOT TARGET liftmpc_ocp)
  return()
endif()
liftmpc_add_test(test_dds_contract SOURCES test_dds_contract.cpp LIBS liftmpc_dds liftmpc_ocp liftmpc_test_alloc)
target_compile_definitions(test_dds_contract PRIVATE LIFTMPC_PROFILES_DIR="${PROJECT_SOURCE_DIR}/profiles")

if(TARGET liftmpc-service AND TARGET liftmpc_solver)
  liftmpc_add_test(test_dds_service SOURCES test_dds_service.cpp LIBS liftmpc_dds liftmpc_solver)
  target_compile_definitions(test_dds_service PRIVATE LIFTMPC_SERVICE_BIN="$<TARGET_FILE:liftmpc-service>")
  add_dependencies(test_dds_service liftmpc-service)
endif()

# Hostile and careless peers against real service processes (domains 10..29).
if(TARGET liftmpc-service AND TARGET liftmpc_solver)
  liftmpc_add_test(test_dds_hardening SOURCES test_dds_hardening.cpp LIBS liftmpc_dds liftmpc_solver)
  target_compile_definitions(test_dds_hardening PRIVATE LIFTMPC_SERVICE_BIN="$<TARGET_FILE:liftmpc-service>")
  add_dependencies(test_dds_hardening liftmpc-service)
endif()

# Admission control, capacity and overload on the wire; lost = 0 at a servable rate (domains 22..29).
if(TARGET liftmpc-service AND TARGET liftmpc_solver AND TARGET liftmpc_client)
  liftmpc_add_test(test_dds_admission SOURCES test_dds_admission.cpp LIBS liftmpc_dds liftmpc_solver liftmpc_client)
  target_compile_definitions(test_dds_admission PRIVATE LIFTMPC_SERVICE_BIN="$<TARGET_FILE:liftmpc-service>")
  add_dependencies(test_dds_admission liftmpc-service)
endif()

# Models carried in the definition, through a real service (domain ids 50-59).
if(TARGET liftmpc-service AND TARGET liftmpc_solver AND TARGET liftmpc_json)
  liftmpc_add_test(test_dds_expression SOURCES test_dds_expression.cpp LIBS liftmpc_dds liftmpc_solver liftmpc_json)
  target_compile_definitions(test_dds_expression PRIVATE LIFTMPC_SERVICE_BIN="$<TARGET_FILE:liftmpc-service>"
    LIFTMPC_EXAMPLES_DIR="${PROJECT_SOURCE_DIR}/examples")
  add_dependencies(test_dds_expression liftmpc-service)
endif()

# The diagnostics topic received by liftmpc::client from real services (domains 70..72).
if(TARGET liftmpc-service AND TARGET liftmpc_solver AND TARGET liftmpc_client)
  liftmpc_add_test(test_dds_diagnostics SOURCES test_dds_diagnostics.cpp LIBS liftmpc_dds liftmpc_solver liftmpc_client liftmpc_json)
  target_compile_definitions(test_dds_diagnostics PRIVATE LIFTMPC_SERVICE_BIN="$<TARGET_FILE:liftmpc-service>")
  add_dependencies(test_dds_diagnostics liftmpc-service)
endif()

# A group of service processes on one domain (docs/scale-out.md; domains 80..94).
if(TARGET liftmpc-service AND TARGET liftmpc_service_core)
  liftmpc_add_test(test_dds_group SOURCES test_dds_group.cpp LIBS liftmpc_dds liftmpc_solver liftmpc_service_core)
  target_compile_definitions(test_dds_group PRIVATE LIFTMPC_SERVICE_BIN="$<TARGET_FILE:liftmpc-service>")
  add_dependencies(test_dds_group liftmpc-service)
  # Failover timing (a 50 Hz closed loop across a SIGKILL, domains 85-86): alone on the machine.
  if(TARGET liftmpc_client)
    add_executable(test_dds_group_failover test_dds_group_failover.cpp)
    target_link_libraries(test_dds_group_failover PRIVATE liftmpc_dds liftmpc_solver liftmpc_service_core
                          liftmpc_client liftmpc_test_process GTest::gtest GTest::gtest_main)
    gtest_discover_tests(test_dds_group_failover DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 300 RUN_SERIAL TRUE)
    target_compile_definitions(test_dds_group_failover PRIVATE LIFTMPC_SERVICE_BIN="$<TARGET_FILE:liftmpc-service>")
    add_dependencies(test_dds_group_failover liftmpc-service)
  endif()
  # Two "hosts" in network namespaces joined by a veth pair (root; skipped otherwise; domain 90).
  add_executable(test_dds_group_netns test_dds_group_netns.cpp)
  target_link_libraries(test_dds_group_netns PRIVATE liftmpc_dds liftmpc_solver liftmpc_service_core
                        liftmpc_test_process GTest::gtest GTest::gtest_main)
  gtest_discover_tests(test_dds_group_netns DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 300 RUN_SERIAL TRUE)
  target_compile_definitions(test_dds_group_netns PRIVATE LIFTMPC_SERVICE_BIN="$<TARGET_FILE:liftmpc-service>")
  add_dependencies(test_dds_group_netns liftmpc-service)
endif()
