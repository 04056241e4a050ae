# Models: delta robot, chain, pendulum, registry, AD Jacobians.
liftmpc_add_test(liftmpc_models_test
  SOURCES test_delta_robot.cpp test_chain.cpp test_pendulum.cpp test_registry.cpp test_jacobians.cpp
  LIBS liftmpc_models liftmpc_test_alloc)
