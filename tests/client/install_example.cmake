# Installs the liftmpc_types, liftmpc_dds and liftmpc_client components of BUILD_DIR into PREFIX, then configures,
# builds and runs client/example against it (find_package(liftmpc) via
# CMAKE_PREFIX_PATH only). The example, with no service on DOMAIN_ID, must report
# a clean timeout (exit code 3).
include(${CMAKE_CURRENT_LIST_DIR}/../support/script_helpers.cmake)
require_defined(install_example.cmake BUILD_DIR PREFIX EXAMPLE_DIR GENERATOR DOMAIN_ID)
file(REMOVE_RECURSE ${PREFIX})
run(${CMAKE_COMMAND} --install ${BUILD_DIR} --prefix ${PREFIX} --component liftmpc_types)
run(${CMAKE_COMMAND} --install ${BUILD_DIR} --prefix ${PREFIX} --component liftmpc_dds)
run(${CMAKE_COMMAND} --install ${BUILD_DIR} --prefix ${PREFIX} --component liftmpc_client)
foreach(f include/liftmpc/client.hpp include/liftmpc/types.hpp)
  if(NOT EXISTS ${PREFIX}/${f})
    message(FATAL_ERROR "not installed: ${PREFIX}/${f}")
  endif()
endforeach()
file(GLOB_RECURSE _cfg ${PREFIX}/*/liftmpcConfig.cmake)
if(NOT _cfg)
  message(FATAL_ERROR "liftmpcConfig.cmake not installed under ${PREFIX}")
endif()
run(${CMAKE_COMMAND} -S ${EXAMPLE_DIR} -B ${PREFIX}/example-build -G ${GENERATOR}
    -DCMAKE_BUILD_TYPE=Release -DCMAKE_PREFIX_PATH=${PREFIX} -DCMAKE_FIND_PACKAGE_NO_PACKAGE_REGISTRY=ON)
string(FIND "${run_out}" "from ${PREFIX}" _pos)
if(_pos LESS 0)
  message(FATAL_ERROR "the example did not find liftmpc in ${PREFIX}:\n${run_out}")
endif()
run(${CMAKE_COMMAND} --build ${PREFIX}/example-build)
expect_clean_timeout(${PREFIX}/example-build/liftmpc-example ${DOMAIN_ID})
message(STATUS "example consumer built against ${PREFIX} and ran: ${run_out}")
