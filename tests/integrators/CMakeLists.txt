# Collocation tableaus and the five integrator schemes.
if(NOT TARGET liftmpc_integrators)
  return()
endif()
liftmpc_add_test(test_collocation SOURCES test_collocation.cpp LIBS liftmpc_integrators)
liftmpc_add_test(test_integrators SOURCES test_integrators.cpp
  LIBS liftmpc_integrators liftmpc_models liftmpc_jet liftmpc_test_alloc)
liftmpc_add_test(test_model_directional SOURCES test_model_directional.cpp
  LIBS liftmpc_models liftmpc_jet liftmpc_test_alloc)
