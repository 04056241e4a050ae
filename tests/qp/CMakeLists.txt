# Dense QP solver: generated QPs with known solutions, special cases, no allocation.
if(TARGET liftmpc_qp)
  liftmpc_add_test(test_qp SOURCES test_qp.cpp LIBS liftmpc_qp liftmpc_test_alloc)
endif()
if(TARGET liftmpc_qp)
  liftmpc_add_test(test_ocp_qp SOURCES test_ocp_qp.cpp LIBS liftmpc_qp liftmpc_test_alloc)
endif()
