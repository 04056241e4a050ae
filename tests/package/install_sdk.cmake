# The installed SDK, as a consumer sees it (docs/sdk.md):
#   1. `cmake --install BUILD_DIR --prefix PREFIX` (every component);
#   2. every public header, library and config file is there, share/liftmpc has the
#      examples and profiles, and no installed CMake file names the build or source tree;
#   3. examples/sdk/solver (find_package(liftmpc COMPONENTS solver json)) builds against
#      PREFIX only and runs 3 RTI steps of the installed delta_robot.json in-process;
#   4. client/example (find_package(liftmpc COMPONENTS client)) builds against PREFIX
#      and reports a clean timeout with no service on DOMAIN_ID (exit code 3).
include(${CMAKE_CURRENT_LIST_DIR}/../support/script_helpers.cmake)
require_defined(install_sdk.cmake BUILD_DIR SOURCE_DIR PREFIX GENERATOR DOMAIN_ID VERSION LIBDIR)
file(REMOVE_RECURSE ${PREFIX})
set(inst ${PREFIX}/usr)
run(${CMAKE_COMMAND} --install ${BUILD_DIR} --prefix ${inst})

foreach(f
    include/liftmpc/types.hpp include/liftmpc/version.hpp include/liftmpc/json.hpp
    include/liftmpc/model.hpp include/liftmpc/registry.hpp include/liftmpc/models/delta_robot.hpp
    include/liftmpc/models/mass_spring.hpp include/liftmpc/ocp_solver.hpp include/liftmpc/integrator.hpp
    include/liftmpc/qp.hpp include/liftmpc/ocp_validate.hpp include/liftmpc/client.hpp include/liftmpc/references.hpp
    include/liftmpc/dds/convert.hpp include/liftmpc/dds/participant.hpp include/liftmpc/msg/liftmpc.h
    include/liftmpc/msg/liftmpcPubSubTypes.h
    lib/libliftmpc_json.a lib/libliftmpc_models.a lib/libliftmpc_solver.a
    lib/libliftmpc_integrators.a lib/libliftmpc_qp.a lib/libliftmpc_ocp.a lib/libliftmpc_dds.a
    lib/libliftmpc_client.a lib/libliftmpc_references.a
    lib/cmake/liftmpc/liftmpcConfig.cmake lib/cmake/liftmpc/liftmpcConfigVersion.cmake
    share/liftmpc/examples/delta_robot.json share/liftmpc/examples/sdk/solver/main.cpp
    share/liftmpc/sdk/client/main.cpp share/liftmpc/profiles/shm.xml
    bin/liftmpc-service bin/liftmpc-client lib/systemd/system/liftmpc-service.service)
  string(REPLACE "lib/" "${LIBDIR}/" _f "${f}")
  if(f MATCHES "^lib/systemd")
    set(_f ${f})
  endif()
  if(NOT EXISTS ${inst}/${_f})
    message(FATAL_ERROR "not installed: ${inst}/${_f}")
  endif()
endforeach()
file(GLOB_RECURSE _cmake_files ${inst}/${LIBDIR}/cmake/liftmpc/*.cmake)
foreach(f ${_cmake_files})
  file(READ ${f} _text)
  foreach(tree ${BUILD_DIR} ${SOURCE_DIR})
    string(FIND "${_text}" "${tree}" _pos)
    if(_pos GREATER_EQUAL 0)
      message(FATAL_ERROR "${f} names the build/source tree ${tree}")
    endif()
  endforeach()
endforeach()
file(READ ${inst}/include/liftmpc/version.hpp _v)
if(NOT _v MATCHES "LIFTMPC_VERSION_STRING \"${VERSION}\"")
  message(FATAL_ERROR "installed version.hpp does not say ${VERSION}")
endif()

# In-process solver consumer, from the installed copy of the example.
run(${CMAKE_COMMAND} -S ${inst}/share/liftmpc/examples/sdk/solver -B ${PREFIX}/solver-build -G ${GENERATOR}
    -DCMAKE_BUILD_TYPE=Release -DCMAKE_PREFIX_PATH=${inst} -DCMAKE_FIND_PACKAGE_NO_PACKAGE_REGISTRY=ON)
if(NOT run_out MATCHES "liftmpc ${VERSION} from ${inst}/")
  message(FATAL_ERROR "the solver example did not find liftmpc ${VERSION} in ${inst}:\n${run_out}")
endif()
run(${CMAKE_COMMAND} --build ${PREFIX}/solver-build)
run(${PREFIX}/solver-build/liftmpc-solver-example ${inst}/share/liftmpc/examples/delta_robot.json 3)
if(NOT run_out MATCHES "liftmpc ${VERSION}: .*nx 18, nu 3.*step 0: u0 = [-0-9.e]+ [-0-9.e]+ [-0-9.e]+ .*step 2: u0 =")
  message(FATAL_ERROR "liftmpc-solver-example: unexpected output:\n${run_out}")
endif()
message(STATUS "solver consumer:\n${run_out}")

# Client consumer (component client only: no solver, no Eigen needed).
run(${CMAKE_COMMAND} -S ${inst}/share/liftmpc/sdk/client -B ${PREFIX}/client-build -G ${GENERATOR}
    -DCMAKE_BUILD_TYPE=Release -DCMAKE_PREFIX_PATH=${inst} -DCMAKE_FIND_PACKAGE_NO_PACKAGE_REGISTRY=ON)
if(NOT run_out MATCHES "from ${inst}/")
  message(FATAL_ERROR "the client example did not find liftmpc in ${inst}:\n${run_out}")
endif()
run(${CMAKE_COMMAND} --build ${PREFIX}/client-build)
expect_clean_timeout(${PREFIX}/client-build/liftmpc-example ${DOMAIN_ID})
message(STATUS "client consumer: ${run_out}")

# References consumer (component references: targets by name on a definition file).
file(WRITE ${PREFIX}/refs-src/CMakeLists.txt "cmake_minimum_required(VERSION 3.20)
project(refs CXX)
set(CMAKE_CXX_STANDARD 20)
find_package(liftmpc REQUIRED COMPONENTS references json)
add_executable(refs main.cpp)
target_link_libraries(refs PRIVATE liftmpc::references liftmpc::json)
")
file(WRITE ${PREFIX}/refs-src/main.cpp "#include <liftmpc/json.hpp>
#include <liftmpc/references.hpp>
#include <iostream>
int main(int, char** argv) {
  std::string text, err;
  liftmpc::OcpDefinition d;
  if (!liftmpc::read_text_file(argv[1], &text, &err) || !liftmpc::from_json(text, d, &err) ||
      !liftmpc::client::set_targets(d, {{\"px\", 0.05}}, &err)) {
    std::cerr << err << std::endl;
    return 1;
  }
  std::cout << \"p_ref_x \" << d.model_parameters[5] << \" T1 \" << d.cost.yref[9] << std::endl;
}
")
run(${CMAKE_COMMAND} -S ${PREFIX}/refs-src -B ${PREFIX}/refs-build -G ${GENERATOR}
    -DCMAKE_BUILD_TYPE=Release -DCMAKE_PREFIX_PATH=${inst} -DCMAKE_FIND_PACKAGE_NO_PACKAGE_REGISTRY=ON)
run(${CMAKE_COMMAND} --build ${PREFIX}/refs-build)
run(${PREFIX}/refs-build/refs ${inst}/share/liftmpc/examples/delta_robot.json)
if(NOT run_out MATCHES "p_ref_x 0.05 T1 0.0[0-9]+")
  message(FATAL_ERROR "references consumer: unexpected output:\n${run_out}")
endif()
message(STATUS "references consumer: ${run_out}")
