# The Python package against a real liftmpc-service (docs/python.md). Domain ids 63-65.
if(NOT TARGET liftmpc_python OR NOT TARGET liftmpc-service)
  return()
endif()
set(_env PYTHONPATH=${LIFTMPC_PYTHONPATH} LIFTMPC_SERVICE=$<TARGET_FILE:liftmpc-service>
  LIFTMPC_EXAMPLES=${PROJECT_SOURCE_DIR}/examples LIFTMPC_VERSION=${PROJECT_VERSION} PYTHONDONTWRITEBYTECODE=1)
add_test(NAME python_client
  COMMAND ${CMAKE_COMMAND} -E env ${_env} ${LIFTMPC_PYTHON_EXECUTABLE} -m unittest -v test_python_client
  WORKING_DIRECTORY ${CMAKE_CURRENT_SOURCE_DIR})
set_tests_properties(python_client PROPERTIES TIMEOUT 180)
# The example, as a user runs it, against its own service.
add_test(NAME python_example
  COMMAND ${CMAKE_COMMAND} -E env ${_env} bash ${CMAKE_CURRENT_SOURCE_DIR}/run_example.sh
    $<TARGET_FILE:liftmpc-service> ${LIFTMPC_PYTHON_EXECUTABLE} ${PROJECT_SOURCE_DIR}/python/examples/solve.py
    ${PROJECT_SOURCE_DIR}/examples/chain4.json 65 ${CMAKE_CURRENT_BINARY_DIR}/tmp)
set_tests_properties(python_example PROPERTIES TIMEOUT 120)
