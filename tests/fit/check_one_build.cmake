# One solver build (docs/fit.md). Run by ctest as
#   cmake -DFIT=<liftmpc-fit> -DREFERENCE=<service's link set> -DPROBE=<Ceres-flags probe>
#         [-DBENCH=<liftmpc-bench>] -P check_one_build.cmake
# Fails when
#  1. liftmpc-fit (or liftmpc-bench) runs a solver/models build other than the
#     service's (compared: the Eigen ABI and ISA each library was compiled with), or
#     its Ceres-facing code was compiled with other flags than the solver;
#  2. Ceres is not the loaded shared libceres.so (i.e. linked statically), or
#     liftmpc-fit defines Ceres' own functions;
#  3. libceres exports Eigen symbols (its Eigen code could then be merged with ours);
#  4. the probe compiled "like Ceres" does not see the Eigen alignment Ceres' machine
#     code implies (no AVX instructions in libceres => SSE2 => 16 bytes);
#  5. a Ceres type passed across the boundary has another size or alignment under
#     Ceres' flags than under liftmpc-fit's.
function(run out)
  execute_process(COMMAND ${ARGN} OUTPUT_VARIABLE o ERROR_VARIABLE e RESULT_VARIABLE rc)
  if(NOT rc EQUAL 0)
    message(FATAL_ERROR "'${ARGN}' failed (${rc}): ${e}")
  endif()
  set(${out} "${o}" PARENT_SCOPE)
endfunction()
function(field text key out)
  string(REGEX MATCH "(^|\n)${key}: ([^\n]*)" m "${text}")
  if(NOT m)
    message(FATAL_ERROR "no '${key}:' line in:\n${text}")
  endif()
  set(${out} "${CMAKE_MATCH_2}" PARENT_SCOPE)
endfunction()
function(expect_equal what a b)
  if(NOT "${a}" STREQUAL "${b}")
    message(FATAL_ERROR "${what}: '${a}' != '${b}'")
  endif()
  message(STATUS "ok: ${what}: ${a}")
endfunction()

run(fit_out ${FIT} build-info)
run(ref_out ${REFERENCE})
run(probe_out ${PROBE})

# 1. One build.
foreach(k solver_abi models_abi)
  field("${ref_out}" ${k} ref)
  field("${fit_out}" ${k} fit)
  expect_equal("liftmpc-fit ${k} == the service's" "${fit}" "${ref}")
  if(BENCH)
    run(bench_out ${BENCH} abi)
    field("${bench_out}" ${k} bench)
    expect_equal("liftmpc-bench ${k} == the service's" "${bench}" "${ref}")
  endif()
endforeach()
field("${ref_out}" solver_abi ref)
field("${fit_out}" fit_abi fit)
expect_equal("liftmpc-fit's Ceres-facing code == the solver build" "${fit}" "${ref}")

# 2. Ceres is the shared library, not linked in.
field("${fit_out}" ceres_library lib)
if(NOT lib MATCHES "/libceres\\.so")
  message(FATAL_ERROR "liftmpc-fit does not run the shared libceres.so (ceres_library: ${lib})")
endif()
message(STATUS "ok: libceres loaded from ${lib}")
run(fit_syms nm -C --defined-only ${FIT})
string(REGEX MATCH "\n[0-9a-f]+ T ceres::Solve\\(" m "\n${fit_syms}")
if(m)
  message(FATAL_ERROR "liftmpc-fit defines ceres::Solve: Ceres is linked statically")
endif()

# 3. libceres keeps its Eigen code private.
run(ceres_syms nm -D --defined-only ${lib})
string(REGEX MATCHALL " _ZN?K?5Eigen[^\n]*" eig "${ceres_syms}")
list(LENGTH eig neig)
if(neig GREATER 0)
  list(GET eig 0 first)
  message(FATAL_ERROR "${lib} exports ${neig} Eigen symbols (e.g.${first}): its Eigen code can interpose ours")
endif()
message(STATUS "ok: ${lib} exports no Eigen symbol")

# 4. Ceres' Eigen alignment, from its machine code.
run(dis objdump -d --no-show-raw-insn ${lib})
string(REGEX MATCH "%zmm" z "${dis}")
string(REGEX MATCH "%ymm" y "${dis}")
if(z)
  set(ceres_align 64)
elseif(y)
  set(ceres_align 32)
else()
  set(ceres_align 16)
endif()
string(REGEX MATCH "eigen_max_align_bytes=([0-9]+)" m "${probe_out}")
expect_equal("EIGEN_MAX_ALIGN_BYTES of the Ceres-flags probe == Ceres' build" "${CMAKE_MATCH_1}" "${ceres_align}")
string(REGEX MATCH "eigen_max_static_align_bytes=([0-9]+)" m "${probe_out}")
expect_equal("EIGEN_MAX_STATIC_ALIGN_BYTES of the Ceres-flags probe == Ceres' build" "${CMAKE_MATCH_1}" "${ceres_align}")

# 5. The boundary types: same layout on both sides.
string(REGEX MATCHALL "ceres_layout: [^\n]*" lf "${fit_out}")
string(REGEX MATCHALL "ceres_layout: [^\n]*" lp "${probe_out}")
list(LENGTH lf n)
if(n LESS 5)
  message(FATAL_ERROR "too few ceres_layout lines (${n})")
endif()
expect_equal("layout of the Ceres boundary types (liftmpc-fit vs Ceres' flags)" "${lf}" "${lp}")
