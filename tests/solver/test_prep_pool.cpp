// The preparation pool (solver/src/rti/prep_pool.hpp): every item exactly once per
// call, whatever the timing (helpers that wake late, sleep, or hold the caller up),
// thread indices in range, the caller's part without allocation.
#include <gtest/gtest.h>

#include <atomic>
#include <chrono>
#include <thread>
#include <vector>

#include "alloc_counter.hpp"
#include "prep_pool.hpp"

using liftmpc::rti::PreparationPool;

namespace {

struct Count {
  std::vector<std::atomic<int>> hits;
  std::atomic<int> bad_thread{0};
  std::atomic<int> by_helpers{0};
  int threads = 1;
  int slow_item = -1;            ///< this item sleeps slow_us
  int slow_us = 0;
  bool slow_only_on_helper = false;
  explicit Count(int n, int t) : hits(static_cast<std::size_t>(n)), threads(t) {}
  static void item(void* c, int t, int k) {
    Count& x = *static_cast<Count*>(c);
    if (t < 0 || t >= x.threads) x.bad_thread.fetch_add(1);
    if (t != 0) x.by_helpers.fetch_add(1);
    if (k == x.slow_item && (!x.slow_only_on_helper || t != 0))
      std::this_thread::sleep_for(std::chrono::microseconds(x.slow_us));
    x.hits[static_cast<std::size_t>(k)].fetch_add(1);
  }
  void expect_each_once(const char* what) {
    for (std::size_t k = 0; k < hits.size(); ++k) {
      EXPECT_EQ(hits[k].load(), 1) << what << ": item " << k;
      hits[k].store(0);
    }
    EXPECT_EQ(bad_thread.load(), 0) << what;
  }
};

}  // namespace

TEST(PreparationPool, EveryItemExactlyOncePerCall) {
  for (int threads : {1, 2, 3}) {
    PreparationPool pool(threads);
    EXPECT_EQ(pool.size(), threads);
    for (int n : {0, 1, 2, 3, 7, 21, 161}) {
      Count c(n, threads);
      for (int rep = 0; rep < 300; ++rep) {
        pool.run(n, &Count::item, &c);
        c.expect_each_once("back to back");
        if (::testing::Test::HasFailure()) return;
      }
    }
  }
}

TEST(PreparationPool, HelpersThatSleptAndASlowHelperItem) {
  for (int threads : {2, 3}) {
    PreparationPool pool(threads);
    const int n = 21;
    Count c(n, threads);
    // A pause between calls: the helpers are asleep on the condition variable.
    for (int rep = 0; rep < 20; ++rep) {
      std::this_thread::sleep_for(std::chrono::microseconds(300));
      pool.run(n, &Count::item, &c);
      c.expect_each_once("after a sleep");
    }
    // A helper's item that lasts longer than kCallerSpinNs: the caller sleeps and is woken.
    c.slow_item = n - 1;  // the helpers start from the back
    c.slow_us = static_cast<int>(PreparationPool::kCallerSpinNs / 1000) + 3000;
    c.slow_only_on_helper = true;
    for (int rep = 0; rep < 3; ++rep) {
      pool.run(n, &Count::item, &c);
      c.expect_each_once("slow helper item");
    }
  }
}

TEST(PreparationPool, HelpersTakeItemsAndTheCallerDoesNotAllocate) {
  PreparationPool pool(2);
  const int n = 64;
  Count c(n, 2);
  c.slow_item = 0;  // the caller's first item: long enough for the helper to wake
  c.slow_us = 2000;
  pool.run(n, &Count::item, &c);  // warm-up
  c.expect_each_once("warm-up");
  c.by_helpers.store(0);
  liftmpc::test::AllocationCounter alloc;
  // While the caller's first item sleeps 2 ms the helper wakes and takes items from the
  // back (on a loaded machine a wake-up can take longer: up to 200 calls).
  for (int rep = 0; rep < 200 && (rep < 5 || c.by_helpers.load() == 0); ++rep) {
    pool.run(n, &Count::item, &c);
    c.expect_each_once("helper takes part");
  }
  EXPECT_EQ(alloc.count(), 0u);
  EXPECT_GT(c.by_helpers.load(), 0);
}
