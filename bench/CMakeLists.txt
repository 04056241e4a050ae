# liftmpc-bench: one subcommand per file bench/bench_<name>.cpp, which defines
#   int liftmpc_bench_<name>(int argc, char** argv);
# The table of subcommands is generated from the files present.
file(GLOB _bench_src CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/bench_*.cpp)
set(_decl "")
set(_table "")
foreach(f ${_bench_src})
  get_filename_component(n ${f} NAME_WE)
  string(REPLACE "bench_" "" n ${n})
  string(APPEND _decl "int liftmpc_bench_${n}(int argc, char** argv);\n")
  string(APPEND _table "    {\"${n}\", &liftmpc_bench_${n}},\n")
endforeach()
file(CONFIGURE OUTPUT ${CMAKE_CURRENT_BINARY_DIR}/bench_commands.inc CONTENT
"${_decl}\nstatic const BenchCommand kCommands[] = {\n${_table}};\n")
add_executable(liftmpc-bench main.cpp machine.cpp ${_bench_src})
target_include_directories(liftmpc-bench PRIVATE ${CMAKE_CURRENT_BINARY_DIR} ${CMAKE_CURRENT_SOURCE_DIR})
set(_bench_libs liftmpc_models)
foreach(t liftmpc_integrators liftmpc_qp liftmpc_ocp liftmpc_solver liftmpc_dds liftmpc_service_core liftmpc_client liftmpc_json)
  if(TARGET ${t})
    list(APPEND _bench_libs ${t})
  endif()
endforeach()
target_link_libraries(liftmpc-bench PRIVATE ${_bench_libs} Threads::Threads)
