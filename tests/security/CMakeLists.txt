# The ownership rule of the service, without DDS (service/src/ownership.cpp).
if(TARGET liftmpc_service_core)
  liftmpc_add_test(test_ownership SOURCES test_ownership.cpp LIBS liftmpc_service_core)
endif()

if(NOT TARGET liftmpc_client OR NOT TARGET liftmpc-service OR NOT TARGET liftmpc_ocp)
  return()
endif()
# Ownership against a real liftmpc-service: two client participants and a raw
# Fast DDS participant (domains 36..39).
liftmpc_add_test(test_ownership_service SOURCES test_ownership_service.cpp LIBS liftmpc_client liftmpc_dds liftmpc_ocp)
target_include_directories(test_ownership_service PRIVATE ${PROJECT_SOURCE_DIR}/tests/client)
target_compile_definitions(test_ownership_service PRIVATE
  LIFTMPC_SERVICE_PATH="$<TARGET_FILE:liftmpc-service>"
  LIFTMPC_TEST_TMP="${CMAKE_CURRENT_BINARY_DIR}/tmp")
add_dependencies(test_ownership_service liftmpc-service)

# DDS Security: profiles/secure.xml with a test PKI from scripts/make_test_pki.sh
# (openssl), against a real liftmpc-service. Domain ids 40..46.
find_program(LIFTMPC_OPENSSL openssl)
if(NOT LIFTMPC_OPENSSL)
  liftmpc_test_dependency_missing("tests/security: openssl not found (scripts/setup.sh installs it)"
                                  "the DDS Security tests")
  return()
endif()
liftmpc_add_test(test_security SOURCES test_security.cpp LIBS liftmpc_client liftmpc_dds liftmpc_ocp)
target_include_directories(test_security PRIVATE ${PROJECT_SOURCE_DIR}/tests/client)
target_compile_definitions(test_security PRIVATE
  LIFTMPC_SERVICE_PATH="$<TARGET_FILE:liftmpc-service>"
  LIFTMPC_PROFILES_DIR="${PROJECT_SOURCE_DIR}/profiles"
  LIFTMPC_MAKE_PKI="${PROJECT_SOURCE_DIR}/scripts/make_test_pki.sh"
  LIFTMPC_TEST_TMP="${CMAKE_CURRENT_BINARY_DIR}/tmp")
add_dependencies(test_security liftmpc-service)

