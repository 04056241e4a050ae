# Models: delta robot, chain, pendulum, registry, AD Jacobians.
liftmpc_add_test(liftmpc_models_test
  SOURCES test_delta_robot.cpp test_chain.cpp test_pendulum.cpp test_registry.cpp test_jacobians.cpp
  LIBS liftmpc_models liftmpc_jet liftmpc_test_alloc)
# model.hpp without Ceres/Eigen (compile-time check) and a Model written against it alone.
liftmpc_add_test(test_model_header SOURCES test_model_header.cpp LIBS liftmpc_models)
# Expression models (defined in the OCP, compiled at run time): against the compiled models, errors.
liftmpc_add_test(liftmpc_expression_test
  SOURCES test_expression.cpp test_expression_errors.cpp
  LIBS liftmpc_models liftmpc_test_alloc)
if(TARGET liftmpc_integrators)
  liftmpc_add_test(liftmpc_expression_integrators_test
    SOURCES test_expression_integrators.cpp
    LIBS liftmpc_integrators liftmpc_models)
endif()
