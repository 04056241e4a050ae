if(TARGET liftmpc_solver)
  liftmpc_add_test(test_ocp_solver SOURCES test_ocp_solver.cpp LIBS liftmpc_solver liftmpc_test_alloc)
  liftmpc_add_test(test_closed_loop SOURCES test_closed_loop.cpp LIBS liftmpc_solver)
endif()
