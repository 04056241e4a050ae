# Helpers of the cmake -P test scripts (tests/client/install_example.cmake,
# tests/package/install_sdk.cmake): include(${CMAKE_CURRENT_LIST_DIR}/../support/script_helpers.cmake).

# require_defined(SCRIPT VAR...): stop naming SCRIPT and the first -DVAR=... missing.
function(require_defined script)
  foreach(v ${ARGN})
    if(NOT DEFINED ${v})
      message(FATAL_ERROR "${script}: -D${v}=... missing")
    endif()
  endforeach()
endfunction()

# run(COMMAND...): runs it, stops with its output when it fails; its stdout in run_out.
function(run)
  execute_process(COMMAND ${ARGN} RESULT_VARIABLE rc OUTPUT_VARIABLE out ERROR_VARIABLE err)
  if(NOT rc EQUAL 0)
    message(FATAL_ERROR "failed (${rc}): ${ARGN}\n${out}\n${err}")
  endif()
  set(run_out "${out}" PARENT_SCOPE)
endfunction()

# expect_clean_timeout(EXE DOMAIN): the client example EXE, with no service on DOMAIN,
# must report a clean timeout (exit code 3, "timeout: ... no liftmpc-service matched");
# its stdout in run_out.
function(expect_clean_timeout exe domain)
  execute_process(COMMAND ${exe} ${domain} example 300 RESULT_VARIABLE rc OUTPUT_VARIABLE out ERROR_VARIABLE err)
  if(NOT rc EQUAL 3 OR NOT out MATCHES "timeout: .*no liftmpc-service matched")
    message(FATAL_ERROR "liftmpc-example: expected a clean timeout (exit 3), got ${rc}:\n${out}\n${err}")
  endif()
  set(run_out "${out}" PARENT_SCOPE)
endfunction()
