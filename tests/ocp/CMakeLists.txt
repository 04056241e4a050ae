# OCP validation, benchmark problems and JSON forms.
liftmpc_add_test(test_ocp_validate SOURCES test_ocp_validate.cpp LIBS liftmpc_ocp liftmpc_models)
liftmpc_add_test(test_ocp_json SOURCES test_ocp_json.cpp LIBS liftmpc_json liftmpc_ocp liftmpc_models)
target_compile_definitions(test_ocp_json PRIVATE LIFTMPC_EXAMPLES_DIR="${PROJECT_SOURCE_DIR}/examples")
# Writes the JSON of a benchmark problem (used to generate examples/*.json).
add_executable(liftmpc_ocp_examples ocp_examples_main.cpp)
target_link_libraries(liftmpc_ocp_examples PRIVATE liftmpc_json liftmpc_ocp liftmpc_models)
# The one-contract rule: IDL vs the field descriptions of liftmpc/types.hpp.
liftmpc_add_test(test_contract SOURCES test_contract.cpp LIBS liftmpc_types)
target_compile_definitions(test_contract PRIVATE LIFTMPC_IDL_FILE="${PROJECT_SOURCE_DIR}/idl/liftmpc.idl")
# The scheme table: names, values, supported S; validation == integrator factory.
if(TARGET liftmpc_integrators)
  liftmpc_add_test(test_schemes SOURCES test_schemes.cpp LIBS liftmpc_json liftmpc_ocp liftmpc_integrators liftmpc_models)
endif()
# The memory estimate against the heap a real OcpSolver holds (allocation hook).
if(TARGET liftmpc_solver)
  liftmpc_add_test(test_memory_estimate SOURCES test_memory_estimate.cpp LIBS liftmpc_solver liftmpc_test_alloc)
endif()
