// Admission control and capacity on the wire (docs/dds.md, "Admission"), and
// every estimate answered exactly once at a rate the service can serve: real
// liftmpc-service processes driven by the real liftmpc::client library.
// Domain ids 22-29.
#include <gtest/gtest.h>

#include <algorithm>
#include <chrono>
#include <ctime>
#include <functional>
#include <future>
#include <map>
#include <mutex>
#include <thread>
#include <vector>

#include "dds_harness.hpp"
#include "service_fixture.hpp"
#include "liftmpc/client.hpp"
#include "liftmpc/problems.hpp"

using namespace liftmpc;
using Clock = std::chrono::steady_clock;
using namespace std::chrono_literals;

namespace {

// The service process and its log on failure: ddstest::ServiceFixture.
class Admission : public liftmpc::ddstest::ServiceFixture {
 protected:
  void start(int domain, std::vector<std::string> extra) { start_service(domain, std::move(extra)); }

  // Records every diagnostics sample.
  struct Seen {
    std::mutex m;
    std::vector<ServiceDiagnostics> samples;
    std::vector<ServiceDiagnostics> copy() {
      std::lock_guard<std::mutex> l(m);
      return samples;
    }
    /// Subscribes `c`'s diagnostics into this record (keep the subscription alive).
    client::Subscription record(client::Client& c) {
      return c.subscribe_diagnostics([this](const ServiceDiagnostics& d) {
        std::lock_guard<std::mutex> l(m);
        samples.push_back(d);
      });
    }
  };

  static OcpDefinition heavy_robot(const std::string& id) {
    OcpDefinition d = problems::delta_robot(IntegratorScheme::EXACT_LIFTED, 4, 1);
    d.id = id;
    d.N = 100;  // ~7 ms of preparation per estimate on this machine kind
    return d;
  }

  // 12 heavy robots at 50 Hz on the service's one worker need several times what
  // it gives. Sends for `seconds`; `during()` runs on its own thread from `at`
  // seconds of sending on (the sending goes on) and is joined at the end.
  // Returns the answers (every future is ready: the client expires what the
  // service does not answer).
  struct Flood {
    int ok = 0, overloaded = 0, not_ready = 0, other = 0, timeouts = 0;
    std::string overload_message;
  };
  Flood flood(client::Client& c, const std::vector<std::string>& ids, double seconds, double at,
              const std::function<void()>& during) {
    std::vector<std::future<RtiSolution>> futures;
    const std::vector<double> x0 = problems::delta_robot_equilibrium_state();
    const auto t0 = Clock::now();
    auto next = t0;
    std::future<void> side;
    const int rounds = static_cast<int>(seconds * 50);
    for (int i = 0; i < rounds; ++i) {
      for (const std::string& id : ids) {
        StateEstimate e;
        e.ocp_id = id;
        e.sequence = c.next_sequence(id);
        e.x0 = x0;
        e.x0[0] += 1e-3 * std::sin(0.7 * i);
        futures.push_back(c.solve_async(e, 10s));
      }
      if (!side.valid() && Clock::now() - t0 >= std::chrono::duration<double>(at))
        side = std::async(std::launch::async, during);
      next += 20ms;
      std::this_thread::sleep_until(next);
    }
    if (side.valid()) side.get();
    Flood f;
    for (auto& fu : futures) {
      try {
        const RtiSolution s = fu.get();
        if (s.status == SolveStatus::SUCCESS) {
          ++f.ok;
        } else if (s.status == SolveStatus::OVERLOADED) {
          ++f.overloaded;
          if (f.overload_message.empty()) f.overload_message = s.message;
          EXPECT_TRUE(s.u0.empty() && s.U.empty() && s.X.empty()) << "an OVERLOADED answer carries a trajectory";
        } else if (s.status == SolveStatus::NOT_READY) {
          ++f.not_ready;
        } else {
          ++f.other;
        }
      } catch (const client::TimeoutError&) {
        ++f.timeouts;
      }
    }
    std::cerr << "flood: " << futures.size() << " estimates, " << f.ok << " SUCCESS, " << f.overloaded
              << " OVERLOADED, " << f.not_ready << " NOT_READY, " << f.other << " other, " << f.timeouts
              << " timeouts\n";
    return f;
  }

  std::vector<std::string> define_heavy(client::Client& c, int k) {
    std::vector<std::string> ids;
    for (int i = 0; i < k; ++i) {
      ids.push_back("heavy" + std::to_string(i));
      const OcpStatus st = c.define(heavy_robot(ids.back()), 30s);
      EXPECT_EQ(st.code, OcpStatusCode::ACCEPTED) << st.message;
    }
    return ids;
  }

  // The first diagnostics sample (after `since`) for which `pred` holds, within `timeout`.
  static bool wait_sample(Seen& seen, std::size_t since, const std::function<bool(const ServiceDiagnostics&)>& pred,
                          std::chrono::milliseconds timeout, ServiceDiagnostics* out) {
    const auto deadline = Clock::now() + timeout;
    while (Clock::now() < deadline) {
      {
        std::lock_guard<std::mutex> l(seen.m);
        for (std::size_t i = since; i < seen.samples.size(); ++i)
          if (pred(seen.samples[i])) {
            if (out) *out = seen.samples[i];
            return true;
          }
      }
      std::this_thread::sleep_for(20ms);
    }
    return false;
  }

};

// The default (--admission reject): a definition of a new id while the measured
// load exceeds the capacity is REJECTED naming the load; the overloaded OCPs'
// answers are OVERLOADED (not NOT_READY); the diagnostics carry the demand, the
// capacity and the flags; once the load is gone the same definition is accepted.
TEST_F(Admission, NewDefinitionRejectedWhileOverloadedThenAcceptedOnceTheLoadIsGone) {
  start(22, {"--threads", "1", "--max-wait-ms", "300", "--queue", "8", "--diagnostics-period", "0.25"});
  client::Client c(22);
  Seen seen;
  auto sub = seen.record(c);
  const std::vector<std::string> ids = define_heavy(c, 12);
  ServiceDiagnostics idle;
  ASSERT_TRUE(wait_sample(seen, 0, [](const ServiceDiagnostics& d) { return d.ocp_count == 12; }, 10s, &idle));
  EXPECT_EQ(idle.capacity_workers, 1.0);  // --threads 1
  EXPECT_EQ(idle.admission, "reject");
  EXPECT_EQ(idle.overloaded, 0);

  OcpStatus rejected;
  std::size_t samples_before_define = 0;
  const Flood f = flood(c, ids, 3.0, 2.0, [&] {
    samples_before_define = seen.copy().size();
    rejected = c.define(heavy_robot("late"), 30s);
  });
  std::cerr << "status of the late definition: " << to_string(rejected.code) << " " << rejected.message << "\n";
  EXPECT_EQ(rejected.code, OcpStatusCode::REJECTED) << rejected.message;
  EXPECT_NE(rejected.message.find("admission: the service is overloaded"), std::string::npos) << rejected.message;
  EXPECT_NE(rejected.message.find("can run 1 at once"), std::string::npos) << rejected.message;
  EXPECT_NE(rejected.message.find("--admission"), std::string::npos) << rejected.message;
  EXPECT_GT(f.overloaded, 0) << "not overloaded: make the OCPs longer";
  EXPECT_GT(f.ok, 0);
  EXPECT_EQ(f.not_ready, 0) << "overload answers must be OVERLOADED";
  EXPECT_EQ(f.other, 0);
  EXPECT_EQ(f.timeouts, 0);
  EXPECT_NE(f.overload_message.find("overloaded"), std::string::npos) << f.overload_message;

  // A sample taken while overloaded: the demand above the capacity, the flag, the
  // rejection counted, and per OCP the demand and the overload flag. (The flag
  // alone can also come from OVERLOADED answers in a second whose demand is
  // lower: the first or last second of the flood.)
  ServiceDiagnostics over;
  ASSERT_TRUE(wait_sample(seen, samples_before_define,
                          [](const ServiceDiagnostics& d) {
                            return d.overloaded == 1 && d.demand_workers > d.capacity_workers &&
                                   d.admission_rejections >= 1;
                          },
                          5s, &over))
      << "no diagnostics sample with the overload, a demand above the capacity and the rejection";
  EXPECT_EQ(over.capacity_workers, 1.0);
  EXPECT_EQ(over.admission_rejections, 1u);
  double sum = 0;
  int ocps_overloaded = 0;
  for (const OcpDiagnostics& o : over.ocps) {
    sum += o.demand_workers;
    ocps_overloaded += o.overloaded;
    EXPECT_GE(o.demand_workers, 0.0) << o.ocp;
  }
  EXPECT_NEAR(sum, over.demand_workers, 1e-6 * over.demand_workers);
  EXPECT_GT(ocps_overloaded, 0);
  EXPECT_NE(service_.log().find("] overloaded: its 12 OCPs need about"), std::string::npos);
  EXPECT_NE(service_.log().find("rejected ocp 'late': admission: the service is overloaded"), std::string::npos);

  // The load is gone: a sample says so, and the definition is accepted and served.
  const std::size_t n = seen.copy().size();
  ServiceDiagnostics calm;
  ASSERT_TRUE(wait_sample(seen, n, [](const ServiceDiagnostics& d) { return d.overloaded == 0; }, 10s, &calm));
  EXPECT_LT(calm.demand_workers, 1.0);
  const OcpStatus accepted = c.define(heavy_robot("late"), 30s);
  EXPECT_EQ(accepted.code, OcpStatusCode::ACCEPTED) << accepted.message;
  EXPECT_EQ(accepted.message.find("overloaded"), std::string::npos) << accepted.message;
  const RtiSolution s = c.solve("late", problems::delta_robot_equilibrium_state(), 20s);
  EXPECT_EQ(s.status, SolveStatus::SUCCESS) << s.message;
}

// --admission warn: accepted, and the ACCEPTED status and the log say that the
// service is overloaded. --admission off (next test): accepted, nothing said;
// the diagnostics report the overload in every mode.
TEST_F(Admission, WarnAcceptsAndSaysSo) {
  start(23, {"--threads", "1", "--max-wait-ms", "300", "--queue", "8", "--admission", "warn"});
  client::Client c(23);
  const std::vector<std::string> ids = define_heavy(c, 12);
  OcpStatus st;
  const Flood f = flood(c, ids, 2.5, 1.5, [&] { st = c.define(heavy_robot("late"), 30s); });
  EXPECT_GT(f.overloaded, 0);
  EXPECT_EQ(f.timeouts, 0);
  EXPECT_EQ(st.code, OcpStatusCode::ACCEPTED) << st.message;
  EXPECT_NE(st.message.find("accepted while the service is overloaded"), std::string::npos) << st.message;
  EXPECT_NE(service_.log().find("] ocp 'late' accepted while the service is overloaded"), std::string::npos);
  const std::vector<ServiceDiagnostics> d = c.diagnostics(10s);
  ASSERT_EQ(d.size(), 1u);
  EXPECT_EQ(d[0].admission, "warn");
  EXPECT_EQ(d[0].admission_rejections, 0u);
}

TEST_F(Admission, OffAcceptsQuietlyAndTheDiagnosticsStillTell) {
  start(24, {"--threads", "1", "--max-wait-ms", "300", "--queue", "8", "--admission", "off", "--diagnostics-period",
             "0.25"});
  client::Client c(24);
  Seen seen;
  auto sub = seen.record(c);
  const std::vector<std::string> ids = define_heavy(c, 12);
  OcpStatus st;
  const Flood f = flood(c, ids, 2.5, 1.5, [&] { st = c.define(heavy_robot("late"), 30s); });
  EXPECT_GT(f.overloaded, 0);
  EXPECT_EQ(f.timeouts, 0);
  EXPECT_EQ(st.code, OcpStatusCode::ACCEPTED) << st.message;
  EXPECT_EQ(st.message.find("overloaded"), std::string::npos) << st.message;
  ServiceDiagnostics over;
  EXPECT_TRUE(wait_sample(
      seen, 0, [](const ServiceDiagnostics& d) { return d.overloaded == 1 && d.demand_workers > d.capacity_workers; },
      5s, &over));
  EXPECT_EQ(over.admission, "off");
}

// issue 10, "lost = 0": four OCPs (two delta robots, two chains) at 50 Hz, a
// rate the service serves with room to spare (about 0.3 of its 2 workers), for
// 4 s through the client library: every estimate is answered exactly once.
// SUCCESS is expected; an OVERLOADED answer (the machine starved the service for
// --max-wait-ms) is still an answer and is counted, not hidden.
TEST_F(Admission, FourOcpsAt50HzEveryEstimateAnsweredExactlyOnce) {
  start(25, {});
  client::Client c(25);
  struct Ocp {
    std::string id;
    std::vector<double> x0;
  };
  std::vector<Ocp> ocps;
  for (int k = 0; k < 2; ++k) {
    OcpDefinition d = problems::delta_robot(IntegratorScheme::EXACT_LIFTED, 4, 1);
    d.id = "robot" + std::to_string(k);
    ASSERT_EQ(c.define(d, 30s).code, OcpStatusCode::ACCEPTED);
    ocps.push_back({d.id, problems::delta_robot_equilibrium_state()});
    OcpDefinition ch = problems::chain(3);
    ch.id = "chain" + std::to_string(k);
    ASSERT_EQ(c.define(ch, 30s).code, OcpStatusCode::ACCEPTED);
    ocps.push_back({ch.id, problems::chain_x0(3)});
  }
  std::mutex m;
  std::map<std::pair<std::string, uint64_t>, int> delivered;  // every solution the client's reader delivers
  auto sub = c.subscribe("", [&](const RtiSolution& s) {
    std::lock_guard<std::mutex> l(m);
    ++delivered[{s.ocp_id, s.sequence}];
  });
  constexpr int kRounds = 200;  // 4 s at 50 Hz
  std::vector<std::pair<std::pair<std::string, uint64_t>, std::future<RtiSolution>>> sent;
  auto next = Clock::now();
  for (int i = 0; i < kRounds; ++i) {
    for (std::size_t k = 0; k < ocps.size(); ++k) {
      std::this_thread::sleep_until(next + k * 5ms);  // staggered over the period
      StateEstimate e;
      e.ocp_id = ocps[k].id;
      e.sequence = c.next_sequence(e.ocp_id);
      e.x0 = ocps[k].x0;
      e.x0[0] += 1e-3 * std::sin(0.1 * i);
      sent.emplace_back(std::make_pair(e.ocp_id, e.sequence), c.solve_async(e, 10s));
    }
    next += 20ms;
  }
  int ok = 0, overloaded = 0, other = 0, lost = 0;
  for (auto& [key, fu] : sent) {
    try {
      const RtiSolution s = fu.get();
      EXPECT_EQ(s.ocp_id, key.first);
      EXPECT_EQ(s.sequence, key.second);
      if (s.status == SolveStatus::SUCCESS)
        ++ok;
      else if (s.status == SolveStatus::OVERLOADED)
        ++overloaded;
      else
        ++other;
    } catch (const client::TimeoutError&) {
      ++lost;
    }
  }
  std::this_thread::sleep_for(300ms);  // a second answer, if any, arrives too
  int twice = 0, unasked = 0;
  {
    std::lock_guard<std::mutex> l(m);
    for (const auto& [key, n] : delivered) {
      if (key.first.rfind("liftmpc/probe/", 0) == 0) continue;
      twice += n > 1;
      const bool asked = std::any_of(sent.begin(), sent.end(), [&](const auto& s) { return s.first == key; });
      unasked += !asked;
    }
  }
  std::cerr << "load: " << sent.size() << " sent, " << ok << " SUCCESS, " << overloaded << " OVERLOADED, " << other
            << " other, " << lost << " lost, " << twice << " twice\n";
  EXPECT_EQ(lost, 0);
  EXPECT_EQ(twice, 0);
  EXPECT_EQ(unasked, 0);
  EXPECT_EQ(other, 0);
  EXPECT_GT(ok, static_cast<int>(sent.size()) / 2);
  EXPECT_EQ(service_.log().find("sample(s) lost"), std::string::npos);
}

}  // namespace
