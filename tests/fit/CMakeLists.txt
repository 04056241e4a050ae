# liftmpc-fit tests (only when the fit library could be built).
if(TARGET liftmpc_fit_core)
  liftmpc_add_test(test_fit_data SOURCES test_fit_data.cpp LIBS liftmpc_fit_core)
  liftmpc_add_test(test_fit_identify SOURCES test_fit_identify.cpp LIBS liftmpc_fit_core)
  if(TARGET liftmpc_solver AND TARGET liftmpc_json)
    liftmpc_add_test(test_fit_model SOURCES test_fit_model.cpp LIBS liftmpc_fit_core liftmpc_solver liftmpc_json)
    if(TARGET test_fit_model)
      target_compile_definitions(test_fit_model PRIVATE LIFTMPC_EXAMPLES_DIR="${PROJECT_SOURCE_DIR}/examples"
        LIFTMPC_FIT_BIN="$<TARGET_FILE:liftmpc-fit>")
      add_dependencies(test_fit_model liftmpc-fit)
    endif()
  endif()
  if(LIFTMPC_FIT_HAVE_VERIFY)
    liftmpc_add_test(test_fit_verify SOURCES test_fit_verify.cpp LIBS liftmpc_fit_core)
  endif()
endif()

# One solver build (docs/fit.md): liftmpc-fit and liftmpc-bench run the solver /
# models build the service runs, and Ceres stays behind its shared-library
# boundary. The reference program links what liftmpc-service links.
if(TARGET liftmpc-fit AND TARGET liftmpc_solver AND TARGET liftmpc_fit_ceres_abi_probe)
  add_executable(liftmpc_solver_build_reference solver_build_reference.cpp)
  if(TARGET liftmpc_service_core)
    target_link_libraries(liftmpc_solver_build_reference PRIVATE liftmpc_service_core liftmpc_solver)
  else()
    target_link_libraries(liftmpc_solver_build_reference PRIVATE liftmpc_solver)
  endif()
  set(_bench_arg "")
  if(TARGET liftmpc-bench)
    set(_bench_arg -DBENCH=$<TARGET_FILE:liftmpc-bench>)
  endif()
  add_test(NAME fit_one_solver_build
    COMMAND ${CMAKE_COMMAND} -DFIT=$<TARGET_FILE:liftmpc-fit>
      -DREFERENCE=$<TARGET_FILE:liftmpc_solver_build_reference>
      -DPROBE=$<TARGET_FILE:liftmpc_fit_ceres_abi_probe> ${_bench_arg}
      -P ${CMAKE_CURRENT_SOURCE_DIR}/check_one_build.cmake)
  set_tests_properties(fit_one_solver_build PROPERTIES TIMEOUT 120)
endif()

# The command line: every subcommand answers --help (exit 0, defaults shown);
# bad input exits 2 with a message naming the option.
if(TARGET liftmpc-fit)
  set(_fit $<TARGET_FILE:liftmpc-fit>)
  add_test(NAME fit_cli_help COMMAND ${_fit} --help)
  set_tests_properties(fit_cli_help PROPERTIES PASS_REGULAR_EXPRESSION "simulate.*identify.*verify.*build-info")
  add_test(NAME fit_cli_simulate_help COMMAND ${_fit} simulate --help)
  set_tests_properties(fit_cli_simulate_help PROPERTIES PASS_REGULAR_EXPRESSION "--noise FLOAT=0.0001")
  add_test(NAME fit_cli_identify_help COMMAND ${_fit} identify --help)
  set_tests_properties(fit_cli_identify_help PROPERTIES PASS_REGULAR_EXPRESSION "--segment INT=25")
  add_test(NAME fit_cli_build_info_help COMMAND ${_fit} build-info --help)
  set_tests_properties(fit_cli_build_info_help PROPERTIES PASS_REGULAR_EXPRESSION "Eigen ABI")
  if(LIFTMPC_FIT_HAVE_VERIFY)
    add_test(NAME fit_cli_verify_help COMMAND ${_fit} verify --help)
    set_tests_properties(fit_cli_verify_help PROPERTIES PASS_REGULAR_EXPRESSION "--check-iterations INT=2")
  endif()
  # Exit status 2 and the option's name, for: an unknown option, a missing
  # required option, a value that is not a number, an unknown problem.
  add_test(NAME fit_cli_bad_input COMMAND ${CMAKE_COMMAND} -DFIT=${_fit}
    -P ${CMAKE_CURRENT_SOURCE_DIR}/check_cli.cmake)
endif()
