# ROS 2 naming (docs/dds.md, "Naming"): a Cyclone DDS peer (Debian cyclonedds-dev +
# cyclonedds-tools, scripts/setup.sh) built from idl/liftmpc.idl by Cyclone's idlc at build
# time, against liftmpc-service --ros2-names and liftmpc-client --ros2-names. Domain 77.
# The ROS 2 message package ros2/liftmpc against idl/liftmpc.idl, field by field (types,
# order, names, keys, constants), and mutated copies that must fail (--self-test).
# ROS 2 is not in Debian 12: the package itself is not built here (ros2/README.md).
find_program(LIFTMPC_PYTHON3 python3)
if(LIFTMPC_PYTHON3)
  add_test(NAME ros2_msgs
    COMMAND ${LIFTMPC_PYTHON3} ${CMAKE_CURRENT_SOURCE_DIR}/check_ros2_msgs.py ${PROJECT_SOURCE_DIR}/idl/liftmpc.idl
      ${PROJECT_SOURCE_DIR}/ros2/liftmpc --self-test)
  set_tests_properties(ros2_msgs PROPERTIES TIMEOUT 60 ENVIRONMENT PYTHONDONTWRITEBYTECODE=1)
elseif(DEFINED ENV{CI})
  message(FATAL_ERROR "tests/ros2: python3 not found")
endif()

if(NOT TARGET liftmpc-service OR NOT TARGET liftmpc-client)
  return()
endif()
find_package(CycloneDDS CONFIG QUIET)
find_program(LIFTMPC_IDLC idlc)
if(NOT CycloneDDS_FOUND OR NOT LIFTMPC_IDLC)
  liftmpc_test_dependency_missing(
    "tests/ros2: Cyclone DDS (cyclonedds-dev, cyclonedds-tools) not found: run scripts/setup.sh" ros2_names_cyclone)
  return()
endif()
enable_language(C)
set(_gen ${CMAKE_CURRENT_BINARY_DIR}/cyclone)
add_custom_command(OUTPUT ${_gen}/liftmpc.c ${_gen}/liftmpc.h
  COMMAND ${CMAKE_COMMAND} -E make_directory ${_gen}
  COMMAND ${LIFTMPC_IDLC} -o ${_gen} ${PROJECT_SOURCE_DIR}/idl/liftmpc.idl
  DEPENDS ${PROJECT_SOURCE_DIR}/idl/liftmpc.idl
  COMMENT "idlc (Cyclone DDS): idl/liftmpc.idl")
add_executable(liftmpc_cyclone_peer cyclone_peer.c ${_gen}/liftmpc.c)
target_include_directories(liftmpc_cyclone_peer PRIVATE ${_gen})
target_link_libraries(liftmpc_cyclone_peer PRIVATE CycloneDDS::ddsc)
add_test(NAME ros2_names_cyclone
  COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/ros2_names.sh $<TARGET_FILE:liftmpc-service>
    $<TARGET_FILE:liftmpc-client> $<TARGET_FILE:liftmpc_cyclone_peer> ${PROJECT_SOURCE_DIR}/examples 77
    ${CMAKE_CURRENT_BINARY_DIR}/tmp)
set_tests_properties(ros2_names_cyclone PROPERTIES TIMEOUT 120)
if(TARGET liftmpc_python)
  set_property(TEST ros2_names_cyclone PROPERTY ENVIRONMENT
    PYTHONPATH=${LIFTMPC_PYTHONPATH} LIFTMPC_PYTHON=${LIFTMPC_PYTHON_EXECUTABLE} PYTHONDONTWRITEBYTECODE=1)
endif()
