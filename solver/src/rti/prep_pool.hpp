// A small fixed pool for the preparation phase of one OCP (the shooting
// intervals are independent: issue 11 part 3). run(fn, ctx) calls fn(ctx, t)
// for t = 0..size()-1, t = 0 on the calling thread, and returns when all are
// done. No allocation after construction (a mutex, two condition variables
// and a generation counter); the partition of the work is the caller's (a
// fixed one keeps results independent of the timing).
//
// Thread safety: run() from one thread at a time (the solver's owner).
#pragma once

#include <condition_variable>
#include <mutex>
#include <thread>
#include <vector>

namespace liftmpc::rti {

class PreparationPool {
 public:
  using Task = void (*)(void* ctx, int thread);
  explicit PreparationPool(int threads);
  ~PreparationPool();
  PreparationPool(const PreparationPool&) = delete;
  PreparationPool& operator=(const PreparationPool&) = delete;

  int size() const { return static_cast<int>(helpers_.size()) + 1; }
  void run(Task fn, void* ctx);

 private:
  void helper_loop(int t);
  std::vector<std::thread> helpers_;
  std::mutex mu_;
  std::condition_variable start_cv_, done_cv_;
  unsigned long generation_ = 0;
  int pending_ = 0;
  bool stop_ = false;
  Task fn_ = nullptr;
  void* ctx_ = nullptr;
};

}  // namespace liftmpc::rti
