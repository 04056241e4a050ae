// The raw-DDS load client of `liftmpc-bench load` and `group` (bench_load.cpp,
// bench_group.cpp): K OCPs of one model defined, then fed estimates at a rate
// (staggered over the period) for T seconds; every answer counted (SUCCESS /
// not_ready = OVERLOADED or NOT_READY / other, twice, by which service), lost = sent but never answered
// within `answer_wait` after the end (2 s; `load`: 6 s). The service processes are the caller's.
#pragma once

#include <sys/types.h>
#include <unistd.h>

#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <condition_variable>
#include <cstdint>
#include <cstdlib>
#include <fstream>
#include <map>
#include <memory>
#include <mutex>
#include <sstream>
#include <string>
#include <unordered_map>
#include <vector>

#include "liftmpc/dds/convert.hpp"
#include "liftmpc/dds/participant.hpp"
#include "liftmpc/models/pendulum.hpp"
#include "liftmpc/msg/liftmpc.h"
#include "liftmpc/problems.hpp"
#include "dds_client.hpp"
#include "machine.hpp"

namespace liftmpc::bench::load {

namespace fdds = eprosima::fastdds::dds;
namespace ldds = liftmpc::dds;

struct ModelCase {
  std::string name;
  liftmpc::OcpDefinition def;
  std::vector<double> x0;
};

inline ModelCase pendulum_case() {
  ModelCase c;
  c.name = "pendulum";
  liftmpc::OcpDefinition& d = c.def;
  d.model = "pendulum";
  d.N = 20;
  d.Ts = 0.05;
  d.integrator.scheme = liftmpc::IntegratorScheme::EXACT_LIFTED;
  d.integrator.stages = 2;
  d.integrator.steps = 1;
  d.cost.outputs = {"px", "py", "F"};
  d.cost.W = liftmpc::Matrix::diagonal({10.0, 10.0, 0.01});
  d.cost.yref = {0.0, -1.0, 0.0};
  d.cost.outputs_N = {"px", "py"};
  d.cost.W_N = liftmpc::Matrix::diagonal({10.0, 10.0});
  d.cost.yref_N = {0.0, -1.0};
  d.constraints.u.idx = {0};
  d.constraints.u.lower = {-20.0};
  d.constraints.u.upper = {20.0};
  std::array<double, 4> x{};
  double z = 0;
  liftmpc::pendulum_consistent_state(0.3, 0.0, 0.0, {}, x, z);
  c.x0.assign(x.begin(), x.end());
  return c;
}

/// The delta robot, exact lifted collocation S = 4 (the issue #13 / docs/dds.md load case).
inline ModelCase robot_case() {
  ModelCase c;
  c.name = "delta_robot";
  c.def = liftmpc::problems::delta_robot(liftmpc::IntegratorScheme::EXACT_LIFTED, 4, 1);
  c.x0 = liftmpc::problems::delta_robot_equilibrium_state();
  return c;
}

/// CPU seconds (user + system) of a process (0 when it is gone).
inline double cpu_seconds(pid_t pid) {
  std::ifstream f("/proc/" + std::to_string(pid) + "/stat");
  std::string s((std::istreambuf_iterator<char>(f)), std::istreambuf_iterator<char>());
  const auto p = s.rfind(')');
  if (p == std::string::npos) return 0;
  std::istringstream in(s.substr(p + 2));
  std::string tok;
  double ut = 0, st = 0;
  for (int i = 3; i <= 15 && in >> tok; ++i) {
    if (i == 14) ut = std::atof(tok.c_str());
    if (i == 15) st = std::atof(tok.c_str());
  }
  return (ut + st) / static_cast<double>(sysconf(_SC_CLK_TCK));
}

/// The client: a definition and an estimate writer, a (SHARED: the primaries'
/// answers only) solution reader and a status reader.
struct LoadClient : fdds::DataReaderListener {
  std::unique_ptr<ldds::Participant> p;
  fdds::DataWriter* def_w = nullptr;
  fdds::DataWriter* est_w = nullptr;
  fdds::DataReader* sol_r = nullptr;
  fdds::DataReader* status_r = nullptr;
  liftmpc::msg::RtiSolution sol;
  liftmpc::msg::OcpStatus status;
  std::mutex m;
  std::condition_variable cv;
  // (ocp index, sequence) -> send time; answers
  std::unordered_map<uint64_t, double> sent_at;
  std::unordered_map<uint64_t, int> answers;
  std::vector<double> latencies;
  uint64_t ok = 0, not_ready = 0, other = 0, twice = 0;
  std::map<std::string, int> accepted;             // latest status code per id
  std::map<std::string, std::string> accepted_by;  // the service of the latest status per id
  std::map<std::string, uint64_t> by_service;      // first answers per answering service
  std::unordered_map<std::string, int> index_of;

  static uint64_t key(int ocp, uint64_t seq) { return (static_cast<uint64_t>(ocp) << 40) | seq; }

  /// `estimate_heartbeat_ms` > 0: the estimate writer's heartbeat period (Fast
  /// DDS's default is 3 s): a sample lost on the way (a full shared-memory port
  /// of a starved reader) is repaired after the next heartbeat, and until then
  /// the reader holds back every later sample of the writer (all OCPs).
  bool init(int domain, int depth, const char* name = "liftmpc-bench-load", double estimate_heartbeat_ms = 0) {
    ldds::ParticipantOptions o;
    o.domain_id = domain;
    o.name = name;
    o.history_depth = depth;
    p = liftmpc::bench::bench_participant(o, "load client");
    if (!p) return false;
    def_w = p->create_writer(ldds::TopicId::DEFINITION);
    if (estimate_heartbeat_ms > 0) {
      fdds::DataWriterQos q = p->writer_qos(ldds::TopicId::ESTIMATE);
      q.reliable_writer_qos().times.heartbeatPeriod = eprosima::fastrtps::Duration_t(estimate_heartbeat_ms * 1e-3);
      est_w = p->publisher()->create_datawriter(p->topic(ldds::TopicId::ESTIMATE), q, nullptr,
                                                fdds::StatusMask::none());
    } else {
      est_w = p->create_writer(ldds::TopicId::ESTIMATE);
    }
    sol_r = p->create_reader(ldds::TopicId::SOLUTION, this);
    status_r = p->create_reader(ldds::TopicId::STATUS, this);
    return def_w && est_w && sol_r && status_r;
  }
  ~LoadClient() override { p.reset(); }

  void on_data_available(fdds::DataReader* r) override {
    fdds::SampleInfo info;
    if (r == sol_r) {
      while (ldds::ok(r->take_next_sample(&sol, &info))) {
        if (!info.valid_data) continue;
        const double t = now_us();
        std::lock_guard<std::mutex> l(m);
        auto idx = index_of.find(sol.ocp_id());
        if (idx == index_of.end()) continue;  // pings
        const uint64_t k = key(idx->second, sol.sequence());
        auto s = sent_at.find(k);
        if (s == sent_at.end()) continue;
        if (++answers[k] > 1) {
          ++twice;
          continue;
        }
        ++by_service[sol.service()];
        if (sol.status() == static_cast<int32_t>(liftmpc::SolveStatus::SUCCESS)) {
          ++ok;
          latencies.push_back(t - s->second);
        } else if (sol.status() == static_cast<int32_t>(liftmpc::SolveStatus::OVERLOADED) ||
                   sol.status() == static_cast<int32_t>(liftmpc::SolveStatus::NOT_READY)) {
          ++not_ready;
        } else {
          ++other;
        }
      }
    } else {
      while (ldds::ok(r->take_next_sample(&status, &info))) {
        if (!info.valid_data) continue;
        std::lock_guard<std::mutex> l(m);
        accepted[status.ocp_id()] = status.code();
        accepted_by[status.ocp_id()] = status.service();
      }
    }
    cv.notify_all();
  }

  bool wait_matched(std::chrono::milliseconds timeout) {
    return liftmpc::bench::wait_matched({est_w, def_w}, {sol_r, status_r}, timeout);
  }
};

/// One configuration's result.
struct Row {
  std::string model;
  int services = 1;
  int ocps = 0;
  double rate = 0, seconds = 0;
  uint64_t sent = 0, ok = 0, not_ready = 0, other = 0, lost = 0, twice = 0;
  Summary lat;
  double cpu_cores = 0;  // of all service processes together
  std::map<std::string, uint64_t> by_service;
  bool saturated = false;
  std::string error;
};

/// Defines `ids` (model `mc`) and waits until each one's latest status is
/// ACCEPTED; "" or the reason.
inline std::string define_all(LoadClient& c, const ModelCase& mc, const std::vector<std::string>& ids,
                              std::chrono::seconds timeout = std::chrono::seconds(120)) {
  const int K = static_cast<int>(ids.size());
  for (int k = 0; k < K; ++k) {
    std::lock_guard<std::mutex> l(c.m);
    c.index_of[ids[static_cast<std::size_t>(k)]] = k;
  }
  for (const std::string& id : ids) {
    liftmpc::OcpDefinition d = mc.def;
    d.id = id;
    liftmpc::msg::OcpDefinition m;
    ldds::to_msg(d, m);
    c.p->write(c.def_w, &m);
  }
  std::unique_lock<std::mutex> l(c.m);
  int acc = 0;
  const auto all_accepted = [&] {
    acc = 0;
    for (const std::string& id : ids) {
      auto it = c.accepted.find(id);
      acc += it != c.accepted.end() && it->second == static_cast<int>(liftmpc::OcpStatusCode::ACCEPTED);
    }
    return acc == K;
  };
  if (!c.cv.wait_for(l, timeout, all_accepted))
    return "only " + std::to_string(acc) + " of " + std::to_string(K) + " OCPs accepted";
  return {};
}

/// Feeds the defined `ids` at `rate` Hz each for `seconds` (OCP k offset by k/K
/// of the period), waits up to `answer_wait` for the last answers, and fills the counts,
/// the SUCCESS latencies and the CPU use of `pids` (cores, summed).
inline Row drive(LoadClient& c, const ModelCase& mc, const std::vector<std::string>& ids, double rate,
                 double seconds, const std::vector<pid_t>& pids,
                 std::chrono::milliseconds answer_wait = std::chrono::seconds(2)) {
  Row row;
  row.model = mc.name;
  row.ocps = static_cast<int>(ids.size());
  row.rate = rate;
  row.seconds = seconds;
  const int K = row.ocps;
  const double period_us = 1e6 / rate;
  const uint64_t per_ocp = static_cast<uint64_t>(std::llround(seconds * rate));
  std::vector<liftmpc::msg::StateEstimate> msgs(static_cast<std::size_t>(K));
  for (int k = 0; k < K; ++k) {
    liftmpc::StateEstimate e;
    e.ocp_id = ids[static_cast<std::size_t>(k)];
    e.x0 = mc.x0;
    ldds::to_msg(e, msgs[static_cast<std::size_t>(k)]);
  }
  const auto cpu = [&] {
    double s = 0;
    for (pid_t pid : pids) s += cpu_seconds(pid);
    return s;
  };
  const double cpu0 = cpu();
  const double t_start = now_us() + 10000;
  for (uint64_t i = 0; i < per_ocp; ++i) {
    for (int k = 0; k < K; ++k) {
      const double t = t_start + static_cast<double>(i) * period_us + period_us * k / K;
      sleep_until_us(t);
      liftmpc::msg::StateEstimate& m = msgs[static_cast<std::size_t>(k)];
      m.sequence(i + 1);
      for (std::size_t j = 0; j < m.x0().size(); ++j)
        m.x0()[j] = mc.x0[j] + 1e-3 * std::sin(0.05 * static_cast<double>(i) + static_cast<double>(j));
      {
        std::lock_guard<std::mutex> l(c.m);
        c.sent_at[LoadClient::key(k, i + 1)] = now_us();
      }
      c.p->write(c.est_w, &m);
      ++row.sent;
    }
  }
  const double t_end = now_us();
  {
    std::unique_lock<std::mutex> l(c.m);
    c.cv.wait_for(l, answer_wait, [&] { return c.ok + c.not_ready + c.other >= row.sent; });
  }
  row.cpu_cores = (cpu() - cpu0) / ((t_end - t_start) * 1e-6 + 1e-9);
  {
    std::lock_guard<std::mutex> l(c.m);
    row.ok = c.ok;
    row.not_ready = c.not_ready;
    row.other = c.other;
    row.twice = c.twice;
    row.lost = row.sent - std::min<uint64_t>(row.sent, c.ok + c.not_ready + c.other);
    row.lat = summarize(c.latencies);
    row.by_service = c.by_service;
  }
  row.saturated = row.not_ready > 0 || row.lost > 0 || row.lat.p99 > period_us;
  return row;
}

}  // namespace liftmpc::bench::load
