# Unit tests of liftmpc-service's parts (service/src/*.hpp): no DDS traffic.
if(NOT TARGET liftmpc_service_core)
  return()
endif()
liftmpc_add_test(test_service_parts SOURCES test_service_parts.cpp LIBS liftmpc_service_core liftmpc_solver)
# Diagnostics and logging parts (statistics, diagnostics, logging): the libraries
# liftmpc-service links (no service source compiled a second time here).
liftmpc_add_test(test_service_diagnostics SOURCES test_diagnostics.cpp LIBS liftmpc_service_core liftmpc_logging)
