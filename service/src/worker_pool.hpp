// The solving threads of liftmpc-service and the set-up thread.
//
// WorkerPool runs Tasks (an OcpRunner taking its turn: one estimate and the
// preparation after it): a task is scheduled at most once at a time (the
// runner's `busy` flag guarantees it; a task that returns true from run() is
// put back at the tail by the pool itself), so the ready ring needs one slot
// per OCP; reserve() sizes it
// when OCPs are added, and schedule() does not allocate below that size.
// SetupQueue runs control jobs (definition set-ups) on their own thread, FIFO:
// a slow set-up (a long horizon can take seconds) never occupies a solving
// worker, so it delays other definitions but no running OCP.
//
// Thread safety: schedule(), post(), reserve() from any thread; stop() (also
// called by the destructor) from the owner only, once the producers stopped.
#pragma once

#include <condition_variable>
#include <cstddef>
#include <deque>
#include <functional>
#include <memory>
#include <mutex>
#include <string>
#include <thread>
#include <vector>

namespace liftmpc::service {

/// Work a WorkerPool runs; run() must not throw (it is a thread boundary).
/// run() returns true when it stopped with work left (a turn of a
/// round robin): the pool appends it to the ready ring again, behind the
/// tasks already waiting.
class Task {
 public:
  virtual ~Task() = default;
  virtual bool run() noexcept = 0;
};

class WorkerPool {
 public:
  /// `threads` >= 1; `nice` > 0 raises the workers' nice value (preparation is
  /// background work: the DDS receive threads may preempt it).
  WorkerPool(int threads, int nice);
  ~WorkerPool();
  WorkerPool(const WorkerPool&) = delete;
  WorkerPool& operator=(const WorkerPool&) = delete;

  void schedule(std::shared_ptr<Task> t);
  /// At least `n` ready slots (call when OCPs are added; growing allocates).
  void reserve(std::size_t n);
  void stop();
  int threads() const { return static_cast<int>(threads_.size()); }
  std::size_t pending() const;

 private:
  void loop(int nice);
  mutable std::mutex m_;
  std::condition_variable cv_;
  std::vector<std::shared_ptr<Task>> ring_;
  std::size_t head_ = 0, count_ = 0;
  bool stopping_ = false;
  std::vector<std::thread> threads_;
};

class SetupQueue {
 public:
  /// `log` receives the message of a job that threw.
  explicit SetupQueue(std::function<void(const std::string&)> log);
  ~SetupQueue();
  SetupQueue(const SetupQueue&) = delete;
  SetupQueue& operator=(const SetupQueue&) = delete;

  void post(std::function<void()> job);
  /// Drops the jobs not started yet, finishes the running one, joins.
  void stop();
  std::size_t pending() const;

 private:
  void loop();
  std::function<void(const std::string&)> log_;
  mutable std::mutex m_;
  std::condition_variable cv_;
  std::deque<std::function<void()>> jobs_;
  bool stopping_ = false;
  std::thread thread_;
};

}  // namespace liftmpc::service
