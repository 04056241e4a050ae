# Fuzzing (docs/fuzzing.md). Three targets, each one LLVMFuzzerTestOneInput:
#   fuzz_json  the JSON reader (liftmpc_json)
#   fuzz_ocp   from_msg + check_ocp on plain-CDR OcpDefinitions
#   fuzz_cdr   raw CDR payloads through the type support (deserialize, getKey, from_msg)
# Always (any compiler): <target>_replay, which feeds fuzz/corpus/<name>/ to the
# target, registered with ctest (fuzz_replay_<name>). With LIFTMPC_FUZZ=ON (clang;
# the top-level CMakeLists instruments every library with
# -fsanitize=fuzzer-no-link,address,undefined): the libFuzzer binaries <target>.
if(NOT TARGET liftmpc_json OR NOT TARGET liftmpc_dds OR NOT TARGET liftmpc_ocp)
  message(STATUS "fuzz: needs liftmpc_json, liftmpc_dds and liftmpc_ocp; skipped")
  return()
endif()

set(_corpus ${CMAKE_CURRENT_SOURCE_DIR}/corpus)
foreach(t json ocp cdr)
  set(_libs liftmpc_json)
  if(NOT t STREQUAL "json")
    set(_libs liftmpc_dds liftmpc_ocp)
  endif()
  add_library(fuzz_${t}_target OBJECT fuzz_${t}.cpp)
  target_link_libraries(fuzz_${t}_target PRIVATE ${_libs})
  add_executable(fuzz_${t}_replay replay_main.cpp)
  target_link_libraries(fuzz_${t}_replay PRIVATE fuzz_${t}_target ${_libs})
  if(LIFTMPC_BUILD_TESTS)
    add_test(NAME fuzz_replay_${t} COMMAND fuzz_${t}_replay ${_corpus}/${t})
    set_tests_properties(fuzz_replay_${t} PROPERTIES TIMEOUT 120)
  endif()
  if(LIFTMPC_FUZZ)
    add_executable(fuzz_${t} $<TARGET_OBJECTS:fuzz_${t}_target>)
    target_link_libraries(fuzz_${t} PRIVATE ${_libs})
    target_link_options(fuzz_${t} PRIVATE -fsanitize=fuzzer)
  endif()
endforeach()

if(TARGET liftmpc_json)
  add_executable(fuzz_make_seeds make_seeds.cpp)
  target_link_libraries(fuzz_make_seeds PRIVATE liftmpc_dds liftmpc_ocp liftmpc_json)
endif()
