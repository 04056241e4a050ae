# One folder per component, each with its own CMakeLists.txt.
include(GoogleTest)
# liftmpc_test_dependency_missing(WHAT SKIPPED): something a test needs is not there: an
# error in CI (environment variable CI set, as .ci/run does: scripts/setup.sh installs
# every dependency, so nothing is skipped there), else a warning saying what is skipped.
# The caller returns.
function(liftmpc_test_dependency_missing what skipped)
  if(DEFINED ENV{CI})
    message(FATAL_ERROR "${what}")
  endif()
  message(WARNING "${what}; ${skipped} skipped")
endfunction()
# liftmpc_add_test(NAME SOURCES... LIBS ...): a GoogleTest executable registered with ctest.
function(liftmpc_add_test name)
  cmake_parse_arguments(T "" "" "SOURCES;LIBS" ${ARGN})
  # Several engineers share one work tree: a test whose source is not written
  # yet is skipped with a warning locally, and is an error in CI.
  foreach(src ${T_SOURCES})
    if(NOT EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${src} AND NOT EXISTS ${src})
      liftmpc_test_dependency_missing("test ${name}: source ${src} is missing" "the test")
      return()
    endif()
  endforeach()
  add_executable(${name} ${T_SOURCES})
  # Every test may start child processes with the one launcher (support/child_process.hpp,
  # support/service_fixture.hpp).
  target_link_libraries(${name} PRIVATE ${T_LIBS} liftmpc_test_process GTest::gtest GTest::gtest_main)
  gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 600)
endfunction()
file(GLOB _dirs LIST_DIRECTORIES true ${CMAKE_CURRENT_SOURCE_DIR}/*)
foreach(d ${_dirs})
  # support/ is added by the top level (liftmpc-bench uses it too).
  if(IS_DIRECTORY ${d} AND EXISTS ${d}/CMakeLists.txt AND NOT d STREQUAL ${CMAKE_CURRENT_SOURCE_DIR}/support)
    add_subdirectory(${d})
  endif()
endforeach()
