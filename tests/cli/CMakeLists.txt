# One CLI style (docs/cli.md): --help / --version / usage errors of every binary and
# subcommand, the warnings of `watch`, `liftmpc-service --definitions`, statistics only when changed, watch --format, --log-level, list / stats / top, targets by name, closed-loop scenarios, the client's --log-level. Domain ids 60, 61, 66, 67, 68, 69, 73, 74, 75, 76, 78.
set(_cli_bins "")
foreach(t liftmpc-service liftmpc-client liftmpc-fit liftmpc-bench)
  if(TARGET ${t})
    list(APPEND _cli_bins $<TARGET_FILE:${t}>)
  endif()
endforeach()
if(_cli_bins)
  add_test(NAME cli_help_version
    COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/help_version.sh ${PROJECT_VERSION} ${_cli_bins})
  set_tests_properties(cli_help_version PROPERTIES TIMEOUT 120)
endif()
if(TARGET liftmpc-service AND TARGET liftmpc-client)
  add_test(NAME cli_watch_warnings
    COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/watch_warning.sh $<TARGET_FILE:liftmpc-service>
      $<TARGET_FILE:liftmpc-client> 60 61 ${CMAKE_CURRENT_BINARY_DIR}/tmp)
  set_tests_properties(cli_watch_warnings PROPERTIES TIMEOUT 60)
endif()
if(TARGET liftmpc-service AND TARGET liftmpc-client)
  add_test(NAME cli_service_definitions
    COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/definitions.sh $<TARGET_FILE:liftmpc-service>
      $<TARGET_FILE:liftmpc-client> ${PROJECT_SOURCE_DIR}/examples 67 ${CMAKE_CURRENT_BINARY_DIR}/tmp-definitions)
  set_tests_properties(cli_service_definitions PROPERTIES TIMEOUT 120)
endif()
if(TARGET liftmpc-service AND TARGET liftmpc-client)
  add_test(NAME cli_service_statistics
    COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/stats.sh $<TARGET_FILE:liftmpc-service>
      $<TARGET_FILE:liftmpc-client> ${PROJECT_SOURCE_DIR}/examples 68 ${CMAKE_CURRENT_BINARY_DIR}/tmp-stats)
  set_tests_properties(cli_service_statistics PROPERTIES TIMEOUT 60)
endif()
if(TARGET liftmpc-service AND TARGET liftmpc-client)
  add_test(NAME cli_watch_formats
    COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/watch_formats.sh $<TARGET_FILE:liftmpc-service>
      $<TARGET_FILE:liftmpc-client> ${PROJECT_SOURCE_DIR}/examples 69 ${CMAKE_CURRENT_BINARY_DIR}/tmp-watch-formats)
  set_tests_properties(cli_watch_formats PROPERTIES TIMEOUT 120)
endif()
if(TARGET liftmpc-service AND TARGET liftmpc-client)
  add_test(NAME cli_service_log_levels
    COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/log_levels.sh $<TARGET_FILE:liftmpc-service>
      $<TARGET_FILE:liftmpc-client> ${PROJECT_SOURCE_DIR}/examples 66 ${CMAKE_CURRENT_BINARY_DIR}/tmp-log-levels)
  set_tests_properties(cli_service_log_levels PROPERTIES TIMEOUT 120)
endif()
if(TARGET liftmpc-service AND TARGET liftmpc-client)
  add_test(NAME cli_diagnostics
    COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/diagnostics.sh $<TARGET_FILE:liftmpc-service>
      $<TARGET_FILE:liftmpc-client> ${PROJECT_SOURCE_DIR}/examples 73 74 ${CMAKE_CURRENT_BINARY_DIR}/tmp-diagnostics)
  set_tests_properties(cli_diagnostics PROPERTIES TIMEOUT 120)
endif()
if(TARGET liftmpc-service AND TARGET liftmpc-client)
  add_test(NAME cli_references
    COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/references.sh $<TARGET_FILE:liftmpc-service>
      $<TARGET_FILE:liftmpc-client> ${PROJECT_SOURCE_DIR}/examples 75 ${CMAKE_CURRENT_BINARY_DIR}/tmp-references
      $<$<TARGET_EXISTS:liftmpc-fit>:$<TARGET_FILE:liftmpc-fit>>)
  set_tests_properties(cli_references PROPERTIES TIMEOUT 180)
endif()
if(TARGET liftmpc-service AND TARGET liftmpc-client)
  add_test(NAME cli_closed_loop_scenario
    COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/scenario.sh $<TARGET_FILE:liftmpc-service>
      $<TARGET_FILE:liftmpc-client> ${PROJECT_SOURCE_DIR}/examples 76 ${CMAKE_CURRENT_BINARY_DIR}/tmp-scenario)
  set_tests_properties(cli_closed_loop_scenario PROPERTIES TIMEOUT 300)
endif()
if(TARGET liftmpc-client)
  add_test(NAME cli_client_log_levels
    COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/client_log_levels.sh $<TARGET_FILE:liftmpc-client>
      ${PROJECT_SOURCE_DIR}/examples 78 ${CMAKE_CURRENT_BINARY_DIR}/tmp-client-log-levels)
  set_tests_properties(cli_client_log_levels PROPERTIES TIMEOUT 60)
endif()
