# Dense QP solver: generated QPs with known solutions, special cases, no allocation.
if(TARGET liftmpc_qp)
  liftmpc_add_test(test_qp SOURCES test_qp.cpp LIBS liftmpc_qp liftmpc_test_alloc)
  # g++ 12 -O3: a -Warray-bounds false positive inside Eigen's AVX-512 code for a
  # Vector2d (docs/architecture.md, "Warnings"): visible, not an error.
  set_source_files_properties(test_qp.cpp PROPERTIES COMPILE_OPTIONS -Wno-error=array-bounds)
endif()
if(TARGET liftmpc_qp)
  liftmpc_add_test(test_ocp_qp SOURCES test_ocp_qp.cpp LIBS liftmpc_qp liftmpc_test_alloc)
endif()
