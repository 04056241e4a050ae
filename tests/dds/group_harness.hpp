// Harness of the group tests (tests/dds/test_dds_group*.cpp): a raw-DDS client
// that records EVERY answer (how often each (ocp id, sequence) was answered,
// by which service, when), statuses per id with the serving service, and
// removes OCPs as a real client does (removal + disposing the definition).
#pragma once

#include <gtest/gtest.h>

#include <atomic>
#include <cmath>
#include <ctime>
#include <functional>
#include <map>
#include <set>

#include "dds_harness.hpp"
#include "group.hpp"
#include "liftmpc/problems.hpp"

namespace liftmpc::grouptest {

using namespace std::chrono_literals;
using ddstest::Clock;
namespace fdds = eprosima::fastdds::dds;

inline const std::string kService = LIFTMPC_SERVICE_BIN;

inline OcpDefinition robot(const std::string& id) {
  OcpDefinition d = problems::delta_robot(IntegratorScheme::EXACT_LIFTED, 4, 1);
  d.id = id;
  return d;
}

struct Answer {
  int count = 0;
  std::string service;  // of the first answer
  SolveStatus status = SolveStatus::SUCCESS;
  Clock::time_point first;
  std::set<std::string> services;  // every service that answered
};

class GroupClient : public ddstest::RawClient {
 public:
  /// `exclusive`: the solution reader asks for EXCLUSIVE ownership and a
  /// MANUAL_BY_TOPIC lease of `lease_ms`, as liftmpc::client does (it then
  /// matches the services' EXCLUSIVE writers and sees one stream per OCP);
  /// else the default QoS (SHARED: the primaries' answers only).
  explicit GroupClient(int domain, const std::string& profile = "",
                       dds::Transport transport = dds::Transport::BOTH, bool exclusive = false,
                       double lease_ms = 25)
      : RawClient("liftmpc-group-test-client", domain, transport, profile, exclusive ? lease_ms : 0) {}
  ~GroupClient() override { close(); }

  /// Removal as liftmpc::client does it: the removal sample, then the
  /// definition instance disposed (a service started later does not get it).
  void remove(const std::string& id) {
    write_removal(id);
    msg::OcpDefinition k;
    k.id(id);
    def_w_->dispose(&k, eprosima::fastrtps::rtps::InstanceHandle_t());
  }

  /// Waits until the latest status of each id satisfies `pred`.
  bool wait_statuses(const std::vector<std::string>& ids, const std::function<bool(const OcpStatus&)>& pred,
                     std::chrono::milliseconds timeout) {
    std::unique_lock<std::mutex> l(m_);
    return cv_.wait_for(l, timeout, [&] {
      for (const auto& id : ids) {
        auto it = latest_.find(id);
        if (it == latest_.end() || !pred(it->second)) return false;
      }
      return true;
    });
  }
  OcpStatus latest(const std::string& id) {
    std::lock_guard<std::mutex> l(m_);
    return latest_[id];
  }

  /// Sends the estimates until each gets an answer (a ping: repeated every
  /// 200 ms). For the path check before a round.
  bool ping(const std::string& id, std::chrono::milliseconds timeout = 20s) {
    const auto deadline = Clock::now() + timeout;
    while (Clock::now() < deadline) {
      const uint64_t seq = ++ping_seq_;
      StateEstimate e;
      e.ocp_id = id;
      e.sequence = seq;
      e.x0 = {0.0};
      send(e);
      std::unique_lock<std::mutex> l(m_);
      if (cv_.wait_for(l, 200ms, [&] { return answers_.count({id, seq}) > 0; })) return true;
    }
    return false;
  }

  bool wait_answers(const std::vector<std::pair<std::string, uint64_t>>& keys, std::chrono::milliseconds timeout) {
    std::unique_lock<std::mutex> l(m_);
    return cv_.wait_for(l, timeout, [&] {
      for (const auto& k : keys)
        if (answers_.count(k) == 0) return false;
      return true;
    });
  }
  std::map<std::pair<std::string, uint64_t>, Answer> answers() {
    std::lock_guard<std::mutex> l(m_);
    return answers_;
  }
  /// Arrival times of SUCCESS solutions of `id` (in order).
  std::vector<std::pair<Clock::time_point, std::string>> arrivals(const std::string& id) {
    std::lock_guard<std::mutex> l(m_);
    return arrivals_[id];
  }

  /// Liveliness losses of solution writers seen by an `exclusive` reader
  /// (a writer alive before, not alive after: a killed service, or a
  /// starved one whose assertion came late).
  int liveliness_lost() const { return lost_.load(); }
  /// Every liveliness change the reader reported: when, and +1 (a writer
  /// became alive) or -1 (one lapsed) per writer.
  std::vector<std::pair<Clock::time_point, int>> liveliness_events() {
    std::lock_guard<std::mutex> l(m_);
    return liveliness_events_;
  }
  void on_liveliness_changed(fdds::DataReader*, const fdds::LivelinessChangedStatus& st) override {
    if (st.not_alive_count_change > 0) lost_ += st.not_alive_count_change;
    const auto now = Clock::now();
    std::lock_guard<std::mutex> l(m_);
    for (int i = 0; i < st.alive_count_change; ++i) liveliness_events_.push_back({now, +1});
    for (int i = 0; i < st.not_alive_count_change; ++i) liveliness_events_.push_back({now, -1});
  }

 protected:
  void on_solution(RtiSolution&& s) override {
    const auto now = Clock::now();
    std::lock_guard<std::mutex> l(m_);
    Answer& a = answers_[{s.ocp_id, s.sequence}];
    if (a.count++ == 0) {
      a.service = s.service;
      a.status = s.status;
      a.first = now;
    }
    a.services.insert(s.service);
    if (s.status == SolveStatus::SUCCESS) arrivals_[s.ocp_id].push_back({now, s.service});
  }
  void on_status(OcpStatus&& s) override {
    std::lock_guard<std::mutex> l(m_);
    latest_[s.ocp_id] = std::move(s);
  }

 private:
  std::map<std::string, OcpStatus> latest_;
  std::map<std::pair<std::string, uint64_t>, Answer> answers_;
  std::map<std::string, std::vector<std::pair<Clock::time_point, std::string>>> arrivals_;
  uint64_t ping_seq_ = 1000000;
  std::atomic<int> lost_{0};
  std::vector<std::pair<Clock::time_point, int>> liveliness_events_;
};

/// The expected primary of `id` over the live service names.
inline std::string expected_primary(std::vector<std::string> members, const std::string& id) {
  std::sort(members.begin(), members.end());
  const service::Placement p = service::place(members, id, {}, false);
  return p.primary ? *p.primary : std::string();
}

struct Round {
  bool answered = false;                   // every estimate answered within the timeout
  std::map<std::string, int> per_service;  // answers per service
};

/// One estimate `seq` per id; each must be answered exactly once, with `status`, by
/// the service `by(id)` (`note` is added to a wrong status's message). After the
/// answers, waits `settle` for a second answer of any of them.
inline Round answer_round(GroupClient& c, const std::vector<std::string>& ids, uint64_t seq, SolveStatus status,
                          const std::function<std::string(const std::string&)>& by,
                          std::chrono::milliseconds timeout, const std::string& note = "",
                          std::chrono::milliseconds settle = std::chrono::milliseconds(300)) {
  std::vector<std::pair<std::string, uint64_t>> keys;
  for (const auto& id : ids) {
    c.send(ddstest::delta_robot_estimate(id, seq));
    keys.push_back({id, seq});
  }
  Round r;
  r.answered = c.wait_answers(keys, timeout);
  std::this_thread::sleep_for(settle);
  const auto answers = c.answers();
  for (const auto& k : keys) {
    auto it = answers.find(k);
    if (it == answers.end()) {
      ADD_FAILURE() << k.first << " #" << seq << " unanswered";
      continue;
    }
    EXPECT_EQ(it->second.count, 1) << k.first << " #" << seq << " answered " << it->second.count << " times";
    EXPECT_EQ(it->second.status, status) << k.first << " #" << seq << note;
    EXPECT_EQ(it->second.service, by(k.first)) << k.first << " #" << seq;
    ++r.per_service[it->second.service];
  }
  return r;
}

/// Service processes named by the test; logs printed when the test failed.
class GroupFixture : public ::testing::Test {
 protected:
  ddstest::ServiceProcess& start(const std::string& name, int domain, std::vector<std::string> extra = {}) {
    domain_ = domain;
    auto& p = procs_[name];
    if (!p) p = std::make_unique<ddstest::ServiceProcess>();
    std::vector<std::string> args = {"--name", name, "--threads", "1"};
    args.insert(args.end(), extra.begin(), extra.end());
    p->start(kService, domain, args);
    return *p;
  }
  ddstest::ServiceProcess& proc(const std::string& name) { return *procs_.at(name); }
  /// Waits until the named process logged `text`.
  bool wait_log(const std::string& name, const std::string& text, std::chrono::milliseconds timeout = 30s) {
    const auto deadline = Clock::now() + timeout;
    while (proc(name).log().find(text) == std::string::npos) {
      if (Clock::now() > deadline) return false;
      std::this_thread::sleep_for(50ms);
    }
    return true;
  }
  /// Waits until every named process logged that its live group is exactly
  /// `members` ("group: N live service(s): a, b").
  bool wait_view(const std::vector<std::string>& members, std::chrono::milliseconds timeout = 30s) {
    std::string line = "group: " + std::to_string(members.size()) + " live service(s): ";
    for (std::size_t i = 0; i < members.size(); ++i) line += (i ? ", " : "") + members[i];
    const auto deadline = Clock::now() + timeout;
    for (;;) {
      bool all = true;
      for (const auto& m : members) {
        const std::string log = proc(m).log();
        // the latest view line must be this one
        const auto pos = log.rfind("live service(s): ");
        const auto ls = log.rfind("group: ", pos);
        if (pos == std::string::npos || log.compare(ls, line.size(), line) != 0) all = false;
      }
      if (all) return true;
      if (Clock::now() > deadline) return false;
      std::this_thread::sleep_for(50ms);
    }
  }
  void TearDown() override {
    for (auto& [n, p] : procs_)
      if (p->running()) {
        EXPECT_TRUE(p->alive()) << "service " << n << " died";
        EXPECT_EQ(p->stop(), 0) << "service " << n << " did not stop cleanly";
      }
    if (HasFailure())
      for (auto& [n, p] : procs_) {
        std::cerr << "---- service " << n << " log ----\n" << p->log() << "----\n";
        p->keep_log();
      }
    if (domain_ >= 0) ddstest::cleanup_shm(domain_, start_time_);
  }
  std::time_t start_time_ = std::time(nullptr);
  int domain_ = -1;
  std::map<std::string, std::unique_ptr<ddstest::ServiceProcess>> procs_;
};

}  // namespace liftmpc::grouptest
