# Test support: allocation counting (see alloc_counter.hpp).
add_library(liftmpc_test_alloc STATIC alloc_counter.cpp)
target_include_directories(liftmpc_test_alloc PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})

# The one launcher of child processes (start, stop, wait, log capture) for tests
# and benchmarks (tests/client, tests/dds, liftmpc-bench dds). Added by the top
# level before bench/ and tests/, so liftmpc-bench can use it without the tests.
add_library(liftmpc_test_process STATIC child_process.cpp)
target_include_directories(liftmpc_test_process PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
