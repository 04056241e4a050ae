#include "prep_pool.hpp"

namespace liftmpc::rti {

PreparationPool::PreparationPool(int threads) {
  const int helpers = threads > 1 ? threads - 1 : 0;
  helpers_.reserve(static_cast<std::size_t>(helpers));
  for (int t = 1; t <= helpers; ++t) helpers_.emplace_back([this, t] { helper_loop(t); });
}

PreparationPool::~PreparationPool() {
  {
    std::lock_guard<std::mutex> lk(mu_);
    stop_ = true;
  }
  start_cv_.notify_all();
  for (auto& th : helpers_) th.join();
}

void PreparationPool::run(Task fn, void* ctx) {
  if (helpers_.empty()) {
    fn(ctx, 0);
    return;
  }
  {
    std::lock_guard<std::mutex> lk(mu_);
    fn_ = fn;
    ctx_ = ctx;
    pending_ = static_cast<int>(helpers_.size());
    ++generation_;
  }
  start_cv_.notify_all();
  fn(ctx, 0);
  std::unique_lock<std::mutex> lk(mu_);
  done_cv_.wait(lk, [this] { return pending_ == 0; });
}

void PreparationPool::helper_loop(int t) {
  unsigned long seen = 0;
  for (;;) {
    Task fn;
    void* ctx;
    {
      std::unique_lock<std::mutex> lk(mu_);
      start_cv_.wait(lk, [&] { return stop_ || generation_ != seen; });
      if (stop_) return;
      seen = generation_;
      fn = fn_;
      ctx = ctx_;
    }
    fn(ctx, t);
    bool last;
    {
      std::lock_guard<std::mutex> lk(mu_);
      last = --pending_ == 0;
    }
    if (last) done_cv_.notify_one();
  }
}

}  // namespace liftmpc::rti
