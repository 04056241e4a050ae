# The shared child-process launcher (tests/support/child_process.hpp).
liftmpc_add_test(test_child_process SOURCES test_child_process.cpp LIBS liftmpc_test_process)
