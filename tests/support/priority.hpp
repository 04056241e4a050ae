// Raises the calling thread's scheduling priority (its nice value) for a scope,
// where the system permits it (root or CAP_SYS_NICE; otherwise nothing changes
// and permitted() says so).
//
// Why: the tests that assert real-time behaviour (a 50 Hz closed loop answered
// within 15 ms, a failover gap of at most 3 sample periods) measure the service,
// not the machine's other work. On the shared 2-core machines the suite also runs
// beside parallel builds (load 13-14), and a deadline of 15 ms is then missed by
// CPU starvation alone (2 of 5 suite runs at that load, 2026-12-15). A robot runs
// its controller at a raised priority for the same reason; these tests do so too.
// Threads and processes created by this thread while the scope is active (the
// client's Fast DDS threads, forked service processes) inherit the nice value.
//
// Thread safety: affects only the calling thread (Linux nice values are per thread).
#pragma once

#include <sys/resource.h>
#include <sys/syscall.h>
#include <unistd.h>

#include <cerrno>

namespace liftmpc::support {

class ScopedNice {
 public:
  explicit ScopedNice(int nice_value) {
    const auto tid = static_cast<id_t>(::syscall(SYS_gettid));
    errno = 0;
    const int before = ::getpriority(PRIO_PROCESS, tid);
    if (errno != 0) return;
    if (::setpriority(PRIO_PROCESS, tid, nice_value) == 0) {
      before_ = before;
      permitted_ = true;
    }
  }
  ~ScopedNice() {
    if (permitted_) (void)::setpriority(PRIO_PROCESS, static_cast<id_t>(::syscall(SYS_gettid)), before_);
  }
  ScopedNice(const ScopedNice&) = delete;
  ScopedNice& operator=(const ScopedNice&) = delete;

  /// The nice value was changed (false: not permitted here; the test runs at the default priority).
  bool permitted() const { return permitted_; }

 private:
  int before_ = 0;
  bool permitted_ = false;
};

}  // namespace liftmpc::support
