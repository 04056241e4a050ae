// The raw-DDS clients of `liftmpc-bench dds` and `load` (bench_dds.cpp, bench_load.cpp):
// the participant, the matching wait and the pacing they share.
#pragma once

#include <chrono>
#include <cstdio>
#include <memory>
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

}  // namespace liftmpc::bench
