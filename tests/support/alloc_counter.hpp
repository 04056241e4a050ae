// Counts heap allocations of the calling thread, to prove that a hot path does
// not allocate. Link the `liftmpc_test_alloc` library into the test: it
// interposes malloc/calloc/realloc/aligned_alloc/posix_memalign (glibc exports
// __libc_* entry points to forward to), which catches Eigen's allocations and
// operator new alike.
//
//   liftmpc::test::AllocationCounter counter;   // starts counting
//   hot_path();
//   EXPECT_EQ(counter.count(), 0u);
//
// thread_live_bytes() measures what a setup keeps (e.g. an OcpSolver):
//   const long long before = thread_live_bytes();  auto s = build();
//   const long long held = thread_live_bytes() - before;
#pragma once

#include <cstddef>

namespace liftmpc::test {

/// Allocations made by this thread since the last reset (monotonic counter).
std::size_t thread_allocations();

/// Bytes this thread has allocated minus the bytes it has freed (usable sizes,
/// as malloc_usable_size reports them): the heap held by what the thread built,
/// when the thread frees only its own blocks.
long long thread_live_bytes();

class AllocationCounter {
 public:
  AllocationCounter() : start_(thread_allocations()) {}
  std::size_t count() const { return thread_allocations() - start_; }
  void reset() { start_ = thread_allocations(); }

 private:
  std::size_t start_;
};

}  // namespace liftmpc::test
