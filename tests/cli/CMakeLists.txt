# One CLI style (docs/cli.md): --help / --version / usage errors of every binary and
# subcommand, the warnings of `watch`, `liftmpc-service --definitions`, statistics only when changed, watch --format, --log-level, list / stats / top, targets by name, closed-loop scenarios, the client's --log-level. Domain ids 60, 61, 66, 67, 68, 69, 73, 74, 75, 76, 78.

# liftmpc_cli_test(NAME SCRIPT TIMEOUT ARGS...): `bash SCRIPT ARGS...` as test NAME,
# failing after TIMEOUT seconds.
function(liftmpc_cli_test name script timeout)
  add_test(NAME ${name} COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/${script} ${ARGN})
  set_tests_properties(${name} PROPERTIES TIMEOUT ${timeout})
endfunction()
set(_cli_bins "")
foreach(t liftmpc-service liftmpc-client liftmpc-fit liftmpc-bench)
  if(TARGET ${t})
    list(APPEND _cli_bins $<TARGET_FILE:${t}>)
  endif()
endforeach()
if(_cli_bins)
  liftmpc_cli_test(cli_help_version help_version.sh 120 ${PROJECT_VERSION} ${_cli_bins})
endif()
set(_examples ${PROJECT_SOURCE_DIR}/examples)
set(_tmp ${CMAKE_CURRENT_BINARY_DIR})
if(TARGET liftmpc-service AND TARGET liftmpc-client)
  # Every one of these scripts takes the service and the client binary first.
  set(_bins $<TARGET_FILE:liftmpc-service> $<TARGET_FILE:liftmpc-client>)
  liftmpc_cli_test(cli_watch_warnings watch_warning.sh 60 ${_bins} 60 61 ${_tmp}/tmp)
  liftmpc_cli_test(cli_service_definitions definitions.sh 120 ${_bins} ${_examples} 67 ${_tmp}/tmp-definitions)
  liftmpc_cli_test(cli_service_statistics stats.sh 60 ${_bins} ${_examples} 68 ${_tmp}/tmp-stats)
  liftmpc_cli_test(cli_watch_formats watch_formats.sh 120 ${_bins} ${_examples} 69 ${_tmp}/tmp-watch-formats)
  liftmpc_cli_test(cli_service_log_levels log_levels.sh 120 ${_bins} ${_examples} 66 ${_tmp}/tmp-log-levels)
  liftmpc_cli_test(cli_diagnostics diagnostics.sh 120 ${_bins} ${_examples} 73 74 ${_tmp}/tmp-diagnostics)
  liftmpc_cli_test(cli_references references.sh 180 ${_bins} ${_examples} 75 ${_tmp}/tmp-references
    $<$<TARGET_EXISTS:liftmpc-fit>:$<TARGET_FILE:liftmpc-fit>>)
  liftmpc_cli_test(cli_closed_loop_scenario scenario.sh 300 ${_bins} ${_examples} 76 ${_tmp}/tmp-scenario)
endif()
if(TARGET liftmpc-client)
  liftmpc_cli_test(cli_client_log_levels client_log_levels.sh 60 $<TARGET_FILE:liftmpc-client> ${_examples} 78
    ${_tmp}/tmp-client-log-levels)
endif()
