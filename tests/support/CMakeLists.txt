# Test support: allocation counting (see alloc_counter.hpp).
add_library(liftmpc_test_alloc STATIC alloc_counter.cpp)
target_include_directories(liftmpc_test_alloc PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
