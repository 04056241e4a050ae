#include "prep_pool.hpp"

#include <chrono>

#if defined(__x86_64__) || defined(__i386__)
#include <immintrin.h>
#define LIFTMPC_PAUSE() _mm_pause()
#else
#define LIFTMPC_PAUSE() std::atomic_signal_fence(std::memory_order_seq_cst)
#endif

namespace liftmpc::rti {

namespace {
std::int64_t now_ns() {
  using namespace std::chrono;
  return duration_cast<nanoseconds>(steady_clock::now().time_since_epoch()).count();
}
// Spins until pred() or until ns have passed (the clock is read every 64 pauses); returns pred().
template <class Pred>
bool spin_until(Pred pred, std::int64_t ns) {
  const std::int64_t end = now_ns() + ns;
  for (;;) {
    for (int i = 0; i < 64; ++i) {
      if (pred()) return true;
      LIFTMPC_PAUSE();
    }
    if (now_ns() >= end) return pred();
  }
}
}  // namespace

PreparationPool::PreparationPool(int threads) {
  const int helpers = threads > 1 ? threads - 1 : 0;
  helpers_.reserve(static_cast<std::size_t>(helpers));
  for (int t = 1; t <= helpers; ++t) helpers_.emplace_back([this, t] { helper_loop(t); });
}

PreparationPool::~PreparationPool() {
  {
    std::lock_guard<std::mutex> lk(mu_);
    stop_.store(true);
  }
  start_cv_.notify_all();
  for (auto& th : helpers_) th.join();
}

void PreparationPool::work(std::uint32_t gen, int thread) {
  std::uint64_t s = state_.load(std::memory_order_acquire);
  for (;;) {
    if (gen_of(s) != gen) return;
    const int front = static_cast<int>((s >> 16) & 0xffff), back = static_cast<int>(s & 0xffff);
    if (front >= back) return;
    const int item = thread == 0 ? front : back - 1;
    const std::uint64_t claimed = thread == 0 ? pack(gen, front + 1, back) : pack(gen, front, back - 1);
    if (!state_.compare_exchange_weak(s, claimed, std::memory_order_acq_rel, std::memory_order_acquire)) continue;
    // The claim succeeded with this call's generation: fn_ and ctx_ are this call's
    // (run() does not return, nor start another call, before this item is done).
    fn_(ctx_, thread, item);
    done_.fetch_add(1, std::memory_order_seq_cst);
    if (thread != 0 && caller_sleeps_.load(std::memory_order_seq_cst)) {
      // The caller sleeps (it set the flag under mu_, then tests done_): wake it.
      { std::lock_guard<std::mutex> lk(mu_); }
      done_cv_.notify_one();
    }
    s = state_.load(std::memory_order_acquire);
  }
}

void PreparationPool::run(int n, ItemTask fn, void* ctx) {
  if (n <= 0) return;
  if (helpers_.empty() || n > kMaxItems) {
    for (int k = 0; k < n; ++k) fn(ctx, 0, k);
    return;
  }
  fn_ = fn;
  ctx_ = ctx;
  done_.store(0, std::memory_order_relaxed);
  const std::uint32_t gen = gen_of(state_.load(std::memory_order_relaxed)) + 1;
  state_.store(pack(gen, 0, n), std::memory_order_seq_cst);  // publishes fn_, ctx_, done_ = 0
  if (sleepers_.load(std::memory_order_seq_cst) > 0) {
    { std::lock_guard<std::mutex> lk(mu_); }  // a helper between its check and its wait holds mu_
    start_cv_.notify_all();
  }
  work(gen, 0);
  // Every item is claimed; wait until the helpers' claimed items are done.
  auto all_done = [&] { return done_.load(std::memory_order_acquire) == n; };
  if (spin_until(all_done, kCallerSpinNs)) return;
  std::unique_lock<std::mutex> lk(mu_);
  caller_sleeps_.store(true, std::memory_order_seq_cst);
  done_cv_.wait(lk, all_done);
  caller_sleeps_.store(false, std::memory_order_relaxed);
}

void PreparationPool::helper_loop(int t) {
  std::uint32_t seen = gen_of(state_.load(std::memory_order_acquire));
  for (;;) {
    auto fresh = [&] {
      return stop_.load(std::memory_order_seq_cst) || gen_of(state_.load(std::memory_order_seq_cst)) != seen;
    };
    if (!fresh()) {  // no spinning here: see kCallerSpinNs in prep_pool.hpp
      std::unique_lock<std::mutex> lk(mu_);
      sleepers_.fetch_add(1, std::memory_order_seq_cst);
      start_cv_.wait(lk, fresh);
      sleepers_.fetch_sub(1, std::memory_order_relaxed);
    }
    if (stop_.load(std::memory_order_acquire)) return;
    seen = gen_of(state_.load(std::memory_order_acquire));
    work(seen, t);
  }
}

}  // namespace liftmpc::rti
