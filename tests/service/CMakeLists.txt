# Unit tests of liftmpc-service's parts (service/src/*.hpp): no DDS traffic.
if(NOT TARGET liftmpc_service_core)
  return()
endif()
liftmpc_add_test(test_service_parts SOURCES test_service_parts.cpp LIBS liftmpc_service_core liftmpc_solver)
