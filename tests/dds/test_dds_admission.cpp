// Admission control and capacity on the wire (docs/dds.md, "Admission"), and
// every estimate answered exactly once at a rate the service can serve: real
// liftmpc-service processes driven by the real liftmpc::client library.
// Domain ids 22-29 (22-25, 28-29 used); --native-code: 83 and 93.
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
#include "liftmpc/expression/reference_models.hpp"
#include "liftmpc/ocp_solver.hpp"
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

  // Waits until the service's log contains `text`.
  bool wait_log(const std::string& text, std::chrono::milliseconds timeout) {
    const auto deadline = Clock::now() + timeout;
    while (service_.log().find(text) == std::string::npos) {
      if (Clock::now() > deadline) return false;
      std::this_thread::sleep_for(20ms);
    }
    return true;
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

// The admission predicts a newcomer's own cost (docs/dds.md, "Admission"): a
// definition that declares its sample_period has its RTI step measured at
// set-up (CPU time); one whose step is longer than its period, or whose load
// does not fit next to the OCPs already admitted (their declared periods count
// before they are fed), is REJECTED naming the numbers; the OCPs admitted before
// keep running; once room is made the same definition is accepted. The periods
// are chosen from the step the service measured for the first OCP (its ACCEPTED
// status carries it), so the test does not depend on the machine's speed.
TEST_F(Admission, PredictsTheNewcomersStepAgainstItsPeriodAndTheRoomLeft) {
  start(28, {"--threads", "1", "--diagnostics-period", "0.25"});
  client::Client c(28);
  Seen seen;
  auto sub = seen.record(c);
  // A warm-up (the process's first solver measures slower: cold pages), then a:
  // the reference, declared at 0.1 Hz (a negligible load): its step is measured.
  OcpDefinition warm = heavy_robot("0warm");
  warm.sample_period = 10;
  ASSERT_EQ(c.define(warm, 30s).code, OcpStatusCode::ACCEPTED);
  OcpDefinition a = heavy_robot("a");
  a.sample_period = 10;
  const OcpStatus sa = c.define(a, 30s);
  ASSERT_EQ(sa.code, OcpStatusCode::ACCEPTED) << sa.message;
  const double step = sa.step_cpu_us;
  std::cerr << "step of a (CPU, measured by the service): " << step << " us\n";
  ASSERT_GT(step, 100.0) << "the ACCEPTED status carries no measured step";
  ASSERT_LT(step, 2e6);

  // b: the same OCP at a period that makes it about 0.6 of the service's one worker.
  OcpDefinition b = heavy_robot("b");
  b.sample_period = step * 1e-6 / 0.6;
  const OcpStatus sb = c.define(b, 30s);
  ASSERT_EQ(sb.code, OcpStatusCode::ACCEPTED) << sb.message;
  EXPECT_GT(sb.step_cpu_us, 0.0);

  // c: alone it would fit (about 0.7 of a worker), next to a and b it does not.
  OcpDefinition cdef = heavy_robot("c");
  cdef.sample_period = sb.step_cpu_us * 1e-6 / 0.7;
  const OcpStatus sc = c.define(cdef, 30s);
  std::cerr << "c: " << to_string(sc.code) << " " << sc.message << "\n";
  EXPECT_EQ(sc.code, OcpStatusCode::REJECTED) << sc.message;
  EXPECT_NE(sc.message.find("admission: ocp 'c' does not fit: its step takes "), std::string::npos) << sc.message;
  EXPECT_NE(sc.message.find("its period is "), std::string::npos) << sc.message;
  EXPECT_NE(sc.message.find("the 3 OCPs running need about"), std::string::npos) << sc.message;
  EXPECT_NE(sc.message.find("this service can run 1 at once"), std::string::npos) << sc.message;

  // d: its step is three times its period: no worker can keep up.
  OcpDefinition d = heavy_robot("d");
  d.sample_period = step * 1e-6 / 3;
  const OcpStatus sd = c.define(d, 30s);
  std::cerr << "d: " << to_string(sd.code) << " " << sd.message << "\n";
  EXPECT_EQ(sd.code, OcpStatusCode::REJECTED) << sd.message;
  EXPECT_NE(sd.message.find("admission: ocp 'd' cannot be served at its rate: its step takes "), std::string::npos)
      << sd.message;
  EXPECT_NE(sd.message.find("one worker cannot keep up"), std::string::npos) << sd.message;

  // The OCPs admitted before are untouched and answer.
  for (const char* id : {"0warm", "a", "b"}) {
    const RtiSolution s = c.solve(id, problems::delta_robot_equilibrium_state(), 20s);
    EXPECT_EQ(s.status, SolveStatus::SUCCESS) << id << ": " << s.message;
  }
  for (const char* id : {"c", "d"}) {
    const RtiSolution s = c.solve(id, problems::delta_robot_equilibrium_state(), 20s);
    EXPECT_EQ(s.status, SolveStatus::UNKNOWN_OCP) << id << ": " << s.message;
  }
  // The diagnostics: both rejections, and per OCP the measured step and the declared period.
  ServiceDiagnostics diag;
  ASSERT_TRUE(wait_sample(seen, 0, [](const ServiceDiagnostics& x) { return x.admission_rejections == 2; }, 10s,
                          &diag));
  ASSERT_EQ(diag.ocps.size(), 3u);  // sorted by id: 0warm, a, b
  EXPECT_EQ(diag.ocps[1].ocp, "a");
  EXPECT_EQ(diag.ocps[1].step_cpu_us, step);
  EXPECT_EQ(diag.ocps[1].sample_period, 10.0);
  EXPECT_EQ(diag.ocps[2].step_cpu_us, sb.step_cpu_us);
  EXPECT_EQ(diag.ocps[2].sample_period, b.sample_period);
  EXPECT_TRUE(wait_log("rejected ocp 'c': admission: ocp 'c' does not fit", 10s));

  // Room made (b removed): c is accepted.
  EXPECT_EQ(c.remove("b", 30s).code, OcpStatusCode::REMOVED);
  const OcpStatus sc2 = c.define(cdef, 30s);
  EXPECT_EQ(sc2.code, OcpStatusCode::ACCEPTED) << sc2.message;
  const RtiSolution s = c.solve("c", problems::delta_robot_equilibrium_state(), 20s);
  EXPECT_EQ(s.status, SolveStatus::SUCCESS) << s.message;
}

// --admission warn with a prediction: accepted, and the status says why it
// would have been refused; a definition without sample_period is not predicted
// (its load is measured once it is fed) and not measured.
TEST_F(Admission, PredictionWarnAcceptsAndSaysSoUndeclaredIsNotPredicted) {
  start(29, {"--threads", "1", "--admission", "warn"});
  client::Client c(29);
  OcpDefinition fast = heavy_robot("fast");
  fast.sample_period = 1e-5;  // 100 kHz: no delta robot step fits
  const OcpStatus st = c.define(fast, 30s);
  EXPECT_EQ(st.code, OcpStatusCode::ACCEPTED) << st.message;
  EXPECT_NE(st.message.find("accepted although ocp 'fast' cannot be served at its rate: its step takes "),
            std::string::npos)
      << st.message;
  EXPECT_NE(st.message.find("its period is 10 us"), std::string::npos) << st.message;
  EXPECT_GT(st.step_cpu_us, 0.0);
  // The log line follows the status (written after it): wait for it.
  EXPECT_TRUE(wait_log("] ocp 'fast' accepted although ocp 'fast' cannot be served", 10s)) << service_.log();
  const OcpStatus plain = c.define(heavy_robot("plain"), 30s);
  EXPECT_EQ(plain.code, OcpStatusCode::ACCEPTED) << plain.message;
  EXPECT_EQ(plain.message, "");
  EXPECT_EQ(plain.step_cpu_us, 0.0);
  const std::vector<ServiceDiagnostics> d = c.diagnostics(10s);
  ASSERT_EQ(d.size(), 1u);
  EXPECT_EQ(d[0].admission_rejections, 0u);
  const RtiSolution s = c.solve("fast", problems::delta_robot_equilibrium_state(), 20s);
  EXPECT_EQ(s.status, SolveStatus::SUCCESS) << s.message;
}

// liftmpc-service --native-code off (docs/models.md): a model carried in the
// definition runs in the interpreter (the ready line and the accepted line say
// so) and is solved, bit for bit as an in-process solver with the machine code
// computes it; the default (on, domain 93) says machine code.
TEST_F(Admission, NativeCodeOffServesCarriedModelsInTheInterpreter) {
  start(83, {"--native-code", "off"});
  ddstest::ServiceProcess on;
  on.start(LIFTMPC_SERVICE_BIN, 93, {});
  OcpDefinition d = problems::delta_robot(IntegratorScheme::EXACT_LIFTED, 4, 1);
  d.id = "carried";
  d.model = "";
  d.model_definition = delta_robot_definition();
  std::string err;
  std::unique_ptr<OcpSolver> local = OcpSolver::create(d, &err);  // machine code (the default)
  ASSERT_TRUE(local) << err;
  RtiSolution expected = local->make_solution();
  client::Client c(83);
  const OcpStatus st = c.define(d, 30s);
  ASSERT_EQ(st.code, OcpStatusCode::ACCEPTED) << st.message;
  for (int i = 0; i < 5; ++i) {
    StateEstimate e;
    e.ocp_id = d.id;
    e.sequence = c.next_sequence(d.id);
    e.x0 = problems::delta_robot_equilibrium_state();
    e.x0[0] += 1e-3 * std::sin(0.7 * i);
    const RtiSolution s = c.solve(e, 20s);
    ASSERT_EQ(s.status, SolveStatus::SUCCESS) << s.message;
    ASSERT_EQ(local->feedback(e, expected), SolveStatus::SUCCESS);
    local->prepare();
    ASSERT_EQ(s.u0.size(), expected.u0.size());
    for (std::size_t k = 0; k < s.u0.size(); ++k) EXPECT_EQ(s.u0[k], expected.u0[k]) << "sample " << i << ", u0[" << k << "]";
  }
  ASSERT_TRUE(wait_log("accepted ocp 'carried'", 10s));
  const std::string log = service_.log();
  EXPECT_NE(log.find("carried models interpreted (--native-code off)"), std::string::npos) << log;
  EXPECT_NE(log.find("accepted ocp 'carried': model , "), std::string::npos) << log;
  EXPECT_NE(log.find("tapes: interpreter"), std::string::npos) << log;
  EXPECT_EQ(log.find("machine code"), std::string::npos) << log;

  client::Client c_on(93);
  ASSERT_EQ(c_on.define(d, 30s).code, OcpStatusCode::ACCEPTED);
  EXPECT_EQ(c_on.solve(d.id, problems::delta_robot_equilibrium_state(), 20s).status, SolveStatus::SUCCESS);
  for (auto deadline = Clock::now() + 10s; on.log().find("accepted ocp 'carried'") == std::string::npos &&
                                           Clock::now() < deadline;)
    std::this_thread::sleep_for(20ms);
  const std::string log_on = on.log();
  EXPECT_NE(log_on.find("carried models as machine code"), std::string::npos) << log_on;
  EXPECT_NE(log_on.find("tapes: machine code"), std::string::npos) << log_on;
  EXPECT_EQ(on.stop(), 0);
  ddstest::cleanup_shm(93, start_time_);
}

}  // namespace
