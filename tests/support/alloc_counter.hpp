// Counts heap allocations of the calling thread, to prove that a hot path does
// not allocate. Link the `liftmpc_test_alloc` library into the test: it
// interposes malloc/calloc/realloc/aligned_alloc/posix_memalign (glibc exports
// __libc_* entry points to forward to), which catches Eigen's allocations and
// operator new alike.
//
//   liftmpc::test::AllocationCounter counter;   // starts counting
//   hot_path();
//   EXPECT_EQ(counter.count(), 0u);
#pragma once

#include <cstddef>

namespace liftmpc::test {

/// Allocations made by this thread since the last reset (monotonic counter).
std::size_t thread_allocations();

class AllocationCounter {
 public:
  AllocationCounter() : start_(thread_allocations()) {}
  std::size_t count() const { return thread_allocations() - start_; }
  void reset() { start_ = thread_allocations(); }

 private:
  std::size_t start_;
};

}  // namespace liftmpc::test
