# Client tests: the installed-package consumer build, the client API against a
# real liftmpc-service process, and the liftmpc-client CLI (define/solve/remove on
# examples/*.json, watch, a short closed loop). Domain ids 171..180.
if(NOT TARGET liftmpc_client)
  return()
endif()

# find_package(liftmpc) from an install prefix, with the example consumer project.
add_test(NAME client_install_example_consumer
  COMMAND ${CMAKE_COMMAND}
    -DBUILD_DIR=${PROJECT_BINARY_DIR}
    -DPREFIX=${CMAKE_CURRENT_BINARY_DIR}/install-test
    -DEXAMPLE_DIR=${PROJECT_SOURCE_DIR}/client/example
    -DGENERATOR=${CMAKE_GENERATOR}
    -DDOMAIN_ID=180
    -P ${CMAKE_CURRENT_SOURCE_DIR}/install_example.cmake)
set_tests_properties(client_install_example_consumer PROPERTIES TIMEOUT 600)

if(TARGET liftmpc-service AND TARGET liftmpc-client AND TARGET liftmpc_ocp AND TARGET liftmpc_json)
  liftmpc_add_test(test_client SOURCES test_client.cpp
    LIBS liftmpc_client liftmpc_json liftmpc_ocp)
  target_compile_definitions(test_client PRIVATE
    LIFTMPC_SERVICE_PATH="$<TARGET_FILE:liftmpc-service>"
    LIFTMPC_CLIENT_PATH="$<TARGET_FILE:liftmpc-client>"
    LIFTMPC_EXAMPLES_DIR="${PROJECT_SOURCE_DIR}/examples"
    LIFTMPC_TEST_TMP="${CMAKE_CURRENT_BINARY_DIR}/tmp")
  # The test starts these binaries: build them with it.
  add_dependencies(test_client liftmpc-service liftmpc-client)
endif()

# References by name (liftmpc/references.hpp): no DDS, no service.
if(TARGET liftmpc_references AND TARGET liftmpc_json)
  liftmpc_add_test(test_references SOURCES test_references.cpp
    LIBS liftmpc_references liftmpc_models liftmpc_json)
  target_compile_definitions(test_references PRIVATE LIFTMPC_EXAMPLES_DIR="${PROJECT_SOURCE_DIR}/examples")
endif()

# Fresh processes, mixed transports, endpoints on first use (domains 30..36).
if(TARGET liftmpc-service AND TARGET liftmpc-client AND TARGET liftmpc_ocp AND TARGET liftmpc_json)
  # RUN_SERIAL: the 50-process test saturates both cores with two busy loops on
  # purpose; nothing else runs meanwhile (it would make timing-based tests flaky).
  add_executable(test_client_fresh test_client_fresh.cpp)
  target_link_libraries(test_client_fresh PRIVATE liftmpc_client liftmpc_dds liftmpc_json liftmpc_ocp
    liftmpc_test_process GTest::gtest GTest::gtest_main)
  gtest_discover_tests(test_client_fresh DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 600 RUN_SERIAL TRUE)
  target_compile_definitions(test_client_fresh PRIVATE
    LIFTMPC_SERVICE_PATH="$<TARGET_FILE:liftmpc-service>"
    LIFTMPC_CLIENT_PATH="$<TARGET_FILE:liftmpc-client>"
    LIFTMPC_TEST_TMP="${CMAKE_CURRENT_BINARY_DIR}/tmp")
  add_dependencies(test_client_fresh liftmpc-service liftmpc-client)
endif()

# A deleted participant's shared-memory segment lingers (idl/src/shm_linger.cpp;
# domains 190-191). RUN_SERIAL: the tests compare the host's lingering segments
# before and after one process exits, which other tests' processes would change.
if(TARGET liftmpc-client AND TARGET liftmpc_dds)
  add_executable(test_shm_linger test_shm_linger.cpp)
  target_link_libraries(test_shm_linger PRIVATE liftmpc_dds liftmpc_test_process GTest::gtest GTest::gtest_main)
  gtest_discover_tests(test_shm_linger DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 120 RUN_SERIAL TRUE)
  target_compile_definitions(test_shm_linger PRIVATE LIFTMPC_CLIENT_PATH="$<TARGET_FILE:liftmpc-client>")
  add_dependencies(test_shm_linger liftmpc-client)
endif()
