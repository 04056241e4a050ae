#include "worker_pool.hpp"

#include <algorithm>
#include <cerrno>
#include <exception>

#include <pthread.h>
#include <sys/resource.h>
#include <sys/syscall.h>
#include <unistd.h>

namespace liftmpc::service {

WorkerPool::WorkerPool(int threads, int nice) : ring_(64) {
  for (int i = 0; i < std::max(1, threads); ++i) threads_.emplace_back([this, nice] { loop(nice); });
}

WorkerPool::~WorkerPool() { stop(); }

void WorkerPool::reserve(std::size_t n) {
  std::lock_guard<std::mutex> l(m_);
  if (ring_.size() >= n) return;
  std::vector<std::shared_ptr<Task>> bigger(n);
  for (std::size_t i = 0; i < count_; ++i) bigger[i] = std::move(ring_[(head_ + i) % ring_.size()]);
  ring_.swap(bigger);
  head_ = 0;
}

void WorkerPool::schedule(std::shared_ptr<Task> t) {
  {
    std::lock_guard<std::mutex> l(m_);
    if (stopping_) return;
    if (count_ == ring_.size()) {  // beyond the reserved size (rare): grow
      std::vector<std::shared_ptr<Task>> bigger(std::max<std::size_t>(16, 2 * ring_.size()));
      for (std::size_t i = 0; i < count_; ++i) bigger[i] = std::move(ring_[(head_ + i) % ring_.size()]);
      ring_.swap(bigger);
      head_ = 0;
    }
    ring_[(head_ + count_) % ring_.size()] = std::move(t);
    ++count_;
  }
  cv_.notify_one();
}

std::size_t WorkerPool::pending() const {
  std::lock_guard<std::mutex> l(m_);
  return count_;
}

void WorkerPool::stop() {
  {
    std::lock_guard<std::mutex> l(m_);
    stopping_ = true;
  }
  cv_.notify_all();
  for (auto& t : threads_)
    if (t.joinable()) t.join();
  threads_.clear();
  std::lock_guard<std::mutex> l(m_);
  for (auto& r : ring_) r.reset();
  count_ = 0;
}

void WorkerPool::loop(int nice) {
  pthread_setname_np(pthread_self(), "liftmpc-worker");  // for top -H / perf
  // `nice` is added to the value this thread inherited (the service's own, e.g. -10
  // under `nice -n -10`): the workers stay below the service's DDS threads whatever
  // the service runs at. Raising one's own nice value is always allowed.
  if (nice > 0) {
    const auto tid = static_cast<id_t>(syscall(SYS_gettid));
    errno = 0;
    const int inherited = getpriority(PRIO_PROCESS, tid);
    if (errno == 0) setpriority(PRIO_PROCESS, tid, std::min(19, inherited + nice));
  }
  for (;;) {
    std::shared_ptr<Task> t;
    {
      std::unique_lock<std::mutex> l(m_);
      cv_.wait(l, [&] { return stopping_ || count_ > 0; });
      if (stopping_) return;
      t = std::move(ring_[head_]);
      head_ = (head_ + 1) % ring_.size();
      --count_;
    }
    if (t->run()) schedule(std::move(t));  // its turn is over: behind the others (round robin)
  }
}

SetupQueue::SetupQueue(std::function<void(const std::string&)> log) : log_(std::move(log)) {
  thread_ = std::thread([this] { loop(); });
}

SetupQueue::~SetupQueue() { stop(); }

void SetupQueue::post(std::function<void()> job) {
  {
    std::lock_guard<std::mutex> l(m_);
    if (stopping_) return;
    jobs_.push_back(std::move(job));
  }
  cv_.notify_one();
}

std::size_t SetupQueue::pending() const {
  std::lock_guard<std::mutex> l(m_);
  return jobs_.size();
}

void SetupQueue::stop() {
  {
    std::lock_guard<std::mutex> l(m_);
    stopping_ = true;
    jobs_.clear();
  }
  cv_.notify_all();
  if (thread_.joinable()) thread_.join();
}

void SetupQueue::loop() {
  pthread_setname_np(pthread_self(), "liftmpc-setup");
  for (;;) {
    std::function<void()> job;
    {
      std::unique_lock<std::mutex> l(m_);
      cv_.wait(l, [&] { return stopping_ || !jobs_.empty(); });
      if (stopping_) return;
      job = std::move(jobs_.front());
      jobs_.pop_front();
    }
    try {
      job();
    } catch (const std::exception& e) {
      if (log_) log_(std::string("error: set-up job failed: ") + e.what());
    } catch (...) {
      if (log_) log_("error: set-up job failed (unknown exception)");
    }
  }
}

}  // namespace liftmpc::service
