// The raw-DDS clients of `liftmpc-bench dds` and `load` (bench_dds.cpp, bench_load.cpp):
// the participant, the matching wait and the pacing they share.
#pragma once

#include <dirent.h>
#include <sys/types.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <fstream>
#include <map>
#include <memory>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "liftmpc/dds/participant.hpp"
#include "machine.hpp"

namespace liftmpc::bench {

/// A participant with liftmpc_dds's loopback defaults; nullptr (the reason printed to
/// stderr under `who`) when it cannot be created.
inline std::unique_ptr<dds::Participant> bench_participant(const dds::ParticipantOptions& o, const char* who) {
  std::string err;
  auto p = dds::Participant::create(o, &err);
  if (!p) std::fprintf(stderr, "%s: %s\n", who, err.c_str());
  return p;
}

/// True as soon as every writer and every reader has matched a remote endpoint
/// (polled every 10 ms), false after `timeout`.
inline bool wait_matched(const std::vector<eprosima::fastdds::dds::DataWriter*>& writers,
                         const std::vector<eprosima::fastdds::dds::DataReader*>& readers,
                         std::chrono::milliseconds timeout) {
  const auto end = std::chrono::steady_clock::now() + timeout;
  while (std::chrono::steady_clock::now() < end) {
    bool all = true;
    for (auto* w : writers) {
      eprosima::fastdds::dds::PublicationMatchedStatus s;
      w->get_publication_matched_status(s);
      all = all && s.current_count > 0;
    }
    for (auto* r : readers) {
      eprosima::fastdds::dds::SubscriptionMatchedStatus s;
      r->get_subscription_matched_status(s);
      all = all && s.current_count > 0;
    }
    if (all) return true;
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  return false;
}

/// Sleeps until now_us() reaches `t_us` (returns at once when it has).
inline void sleep_until_us(double t_us) {
  const double wait = t_us - now_us();
  if (wait > 0) std::this_thread::sleep_for(std::chrono::microseconds(static_cast<int64_t>(wait)));
}

/// CPU time and context switches of every thread of a process, from
/// /proc/PID/task/TID/{schedstat,status,comm} (the kernel's own accounting: no
/// clock read in the measured threads, exact on a loaded machine). `take()`
/// adds the change since the previous snapshot to each thread's total; call it
/// before and after each measured block.
class ThreadCpu {
 public:
  struct Thread {
    std::string name;
    double cpu_us = 0;           // on-CPU time in the measured blocks
    double voluntary = 0;        // blocked (woken again later): wake-ups
    double involuntary = 0;      // preempted
  };
  explicit ThreadCpu(pid_t pid) : pid_(pid) {}
  /// `count`: add the change since the last call to the totals (false: only
  /// remember the current values, e.g. before a block).
  void take(bool count) {
    const std::string dir = "/proc/" + std::to_string(pid_) + "/task";
    DIR* d = opendir(dir.c_str());
    if (!d) return;
    while (dirent* e = readdir(d)) {
      if (e->d_name[0] == '.') continue;
      const std::string t = dir + "/" + e->d_name;
      Raw now;
      {
        std::ifstream f(t + "/schedstat");
        double ns = 0;
        if (!(f >> ns)) continue;
        now.cpu_us = ns * 1e-3;
      }
      {
        std::ifstream f(t + "/status");
        std::string line;
        while (std::getline(f, line)) {
          if (line.rfind("voluntary_ctxt_switches:", 0) == 0) now.vol = std::stod(line.substr(24));
          if (line.rfind("nonvoluntary_ctxt_switches:", 0) == 0) now.invol = std::stod(line.substr(27));
        }
      }
      const long tid = std::atol(e->d_name);
      Thread& tot = totals_[tid];
      if (tot.name.empty()) {
        std::ifstream f(t + "/comm");
        std::getline(f, tot.name);
      }
      auto it = last_.find(tid);
      if (count && it != last_.end()) {
        tot.cpu_us += now.cpu_us - it->second.cpu_us;
        tot.voluntary += now.vol - it->second.vol;
        tot.involuntary += now.invol - it->second.invol;
      }
      last_[tid] = now;
    }
    closedir(d);
  }
  /// Per-thread totals divided by `per` (round trips), busiest first; threads
  /// below `min_us` of CPU per round trip are summed into one "other" line.
  std::vector<Thread> per(double n, double min_us = 0.5) const {
    std::vector<Thread> v, out;
    Thread other{"(other threads)"};
    for (const auto& [tid, t] : totals_) {
      Thread x{t.name + " [" + std::to_string(tid) + "]", t.cpu_us / n, t.voluntary / n, t.involuntary / n};
      v.push_back(x);
    }
    std::sort(v.begin(), v.end(), [](const Thread& a, const Thread& b) { return a.cpu_us > b.cpu_us; });
    for (const Thread& t : v) {
      if (t.cpu_us >= min_us) {
        out.push_back(t);
      } else {
        other.cpu_us += t.cpu_us;
        other.voluntary += t.voluntary;
        other.involuntary += t.involuntary;
      }
    }
    out.push_back(other);
    return out;
  }
  double total_cpu_us() const {
    double s = 0;
    for (const auto& kv : totals_) s += kv.second.cpu_us;
    return s;
  }

 private:
  struct Raw {
    double cpu_us = 0, vol = 0, invol = 0;
  };
  pid_t pid_;
  std::map<long, Raw> last_;
  std::map<long, Thread> totals_;
};

}  // namespace liftmpc::bench
