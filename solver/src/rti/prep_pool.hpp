// A small fixed pool for the preparation phase of one OCP (the shooting
// intervals are independent: issue 11 part 3).
//
// run(n, fn, ctx) hands the items [0, n) out one at a time to whichever thread
// asks first: the calling thread (thread 0) takes them from the front (0, 1, ...)
// and starts at once, the helpers (threads 1..) take them from the back (n - 1,
// n - 2, ...) as soon as they wake, and they meet somewhere in the middle. So a
// helper that wakes late (a futex wake-up costs ~20 us on this VM, as much as
// three intervals of the delta robot) takes fewer items instead of delaying the
// whole preparation, and from one call to the next an item tends to stay on the
// same thread (its data in that core's cache). fn is called as fn(ctx, thread, k)
// (thread: an index into per-thread scratch); which thread runs which item depends
// on the timing, so fn's results must depend only on the item (the solver's do:
// every interval's linearization is independent of the others and of the scratch).
// run returns when every item is done; a helper that wakes after all items were
// claimed touches nothing of that call.
//
// Hand-off: the helpers sleep on a condition variable between calls; the caller,
// once no item is left, spins (pause) up to kCallerSpinNs for the helpers' last
// items (at most one each, ~7-18 us) before it sleeps too, so the end of a call
// does not pay a second wake-up. Helpers that spin between calls for the next one
// were measured worse under load (load average 13, N = 20, 8 alternated runs x 600
// steps: RTI step median 339 us with 1 thread, 348 us with 2 sleeping helpers, 359
// with a 50 us helper spin, 507 with 200 us): a spinning thread uses up its fair
// share and then waits longest for a CPU when it has an item. No allocation after
// construction.
//
// Thread safety: run() from one thread at a time (the solver's owner).
#pragma once

#include <atomic>
#include <condition_variable>
#include <cstdint>
#include <mutex>
#include <thread>
#include <vector>

namespace liftmpc::rti {

class PreparationPool {
 public:
  using ItemTask = void (*)(void* ctx, int thread, int item);
  /// The caller spins this long for the helpers' last items before it sleeps (ns).
  static constexpr std::int64_t kCallerSpinNs = 100'000;
  static constexpr int kMaxItems = 0xffff;

  explicit PreparationPool(int threads);
  ~PreparationPool();
  PreparationPool(const PreparationPool&) = delete;
  PreparationPool& operator=(const PreparationPool&) = delete;

  int size() const { return static_cast<int>(helpers_.size()) + 1; }
  /// fn(ctx, thread, k) for k = 0..n-1 (0 <= n <= kMaxItems), each exactly once.
  void run(int n, ItemTask fn, void* ctx);

 private:
  // state_: generation (32 bits) | next item from the front (16) | one past the next
  // item from the back (16); a claim is one CAS, so it can never take an item of
  // another call. Items are left while front < back.
  static std::uint64_t pack(std::uint32_t gen, int front, int back) {
    return (static_cast<std::uint64_t>(gen) << 32) | (static_cast<std::uint64_t>(front) << 16) |
           static_cast<std::uint64_t>(back);
  }
  static std::uint32_t gen_of(std::uint64_t s) { return static_cast<std::uint32_t>(s >> 32); }
  /// Claims and runs items of generation gen (from the front for thread 0, else the back).
  void work(std::uint32_t gen, int thread);
  void helper_loop(int t);

  std::vector<std::thread> helpers_;
  alignas(64) std::atomic<std::uint64_t> state_{0};
  alignas(64) std::atomic<int> done_{0};      ///< items finished in the current call
  alignas(64) std::atomic<int> sleepers_{0};  ///< helpers waiting on start_cv_
  std::atomic<bool> caller_sleeps_{false};    ///< the caller waits on done_cv_
  std::atomic<bool> stop_{false};
  ItemTask fn_ = nullptr;  ///< of the current call (read by a helper only after a claim)
  void* ctx_ = nullptr;
  std::mutex mu_;
  std::condition_variable start_cv_, done_cv_;
};

}  // namespace liftmpc::rti
