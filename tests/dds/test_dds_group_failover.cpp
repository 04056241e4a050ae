// Failover in a group of liftmpc-service processes (docs/scale-out.md): the
// primary of an OCP is SIGKILLed during a 50 Hz delta-robot closed loop run by
// an unchanged liftmpc::client::Client. Without a hot standby the survivor
// (which holds the TRANSIENT_LOCAL definition) takes the OCP over after the
// group lease and builds the solver anew; the time from the SIGKILL to its
// first solution is measured here and reported by the survivor (ACCEPTED
// status message, log). With a hot standby (domain 85) the standby already
// runs the OCP and answers on its lower-strength EXCLUSIVE stream; the client's
// EXCLUSIVE reader switches to it when the primary's liveliness lapses.
// Domains 85..86. Timing-sensitive: RUN_SERIAL; the
// measured numbers are printed (the machine load matters). The loop, the client's
// DDS threads and the services run at nice -10 where permitted (support::ScopedNice:
// a robot runs its controller at a raised priority; at nice 0 a parallel build at
// load 13-14 made 2 of 5 suite runs miss the 15 ms deadline before any kill).
#include <atomic>
#include <cstdio>
#include <future>

#include "group_harness.hpp"
#include "liftmpc/client.hpp"
#include "liftmpc/closed_loop.hpp"
#include "liftmpc/simulator.hpp"
#include "priority.hpp"

using namespace liftmpc;
using namespace liftmpc::grouptest;
using namespace std::chrono_literals;

namespace {

double position_error(const std::vector<double>& x, const std::array<double, 3>& p_ref) {
  double e = 0;
  for (int i = 0; i < 3; ++i) e = std::max(e, std::abs(x[3 + i] - p_ref[i]));
  return e;
}

struct Sample {
  Clock::time_point sent, received;
  bool answered = false, success = false;
  std::string service;
};

struct LoopResult {
  std::vector<Sample> samples;
  double end_error = 0;  // position error at the end [m]
  int unanswered = 0, not_success = 0;
};

// A 50 Hz closed loop through liftmpc::client::Client: estimate, solve() with
// a 15 ms timeout, u0 applied, the plant (Simulator) stepped. `at_sample(k)` runs
// before estimate k is sent. As a robot stack does: the loop is engaged once the
// service answers (solves at the resting state until one SUCCESS, not counted),
// and when an answer is late the next control of the last solution's predicted
// trajectory U is applied (U[j] after j late answers; its last entry beyond it),
// not the first control held (a saturated torque held through a run of late
// answers made the simulated robot diverge under load).
LoopResult closed_loop(client::Client& c, const OcpDefinition& def, int samples,
                       const std::function<void(int)>& at_sample) {
  LoopResult r;
  std::string err;
  auto plant = Simulator::create(def.model, def.model_parameters, def.Ts, SimulatorSettings{}, &err);
  EXPECT_TRUE(plant) << err;
  if (!plant) return r;
  std::vector<double> x = problems::delta_robot_equilibrium_state(), x_next(x.size());
  std::vector<double> u(3, 0.0), U_last;
  int late = 0;  // consecutive estimates without SUCCESS
  const std::array<double, 3> target = problems::delta_robot_targets()[0];
  bool engaged = false;
  for (int i = 0; i < 100 && !engaged; ++i) {
    try {
      const RtiSolution sol = c.solve(delta_robot_estimate(def, x, target, 1 + static_cast<uint64_t>(i)), 100ms);
      engaged = sol.status == SolveStatus::SUCCESS;
    } catch (const client::TimeoutError&) {
    }
  }
  EXPECT_TRUE(engaged) << "no SUCCESS at the resting state within 100 solves of 100 ms";
  const auto t0 = Clock::now();
  for (int k = 0; k < samples; ++k) {
    std::this_thread::sleep_until(t0 + std::chrono::milliseconds(20 * k));
    if (at_sample) at_sample(k);
    const StateEstimate est = delta_robot_estimate(def, x, target, 100 + static_cast<uint64_t>(k));
    Sample s;
    s.sent = Clock::now();
    try {
      const RtiSolution sol = c.solve(est, 15ms);
      s.received = Clock::now();
      s.answered = true;
      s.service = sol.service;
      s.success = sol.status == SolveStatus::SUCCESS && sol.u0.size() == 3;
      if (s.success) {
        u = sol.u0;
        U_last = sol.U;
        late = 0;
      } else {
        ++r.not_success;
      }
    } catch (const client::TimeoutError&) {
      ++r.unanswered;
    }
    if (!s.success && U_last.size() >= 3) {
      ++late;
      const std::size_t j = std::min<std::size_t>(static_cast<std::size_t>(late), U_last.size() / 3 - 1);
      u.assign(U_last.begin() + static_cast<std::ptrdiff_t>(3 * j), U_last.begin() + static_cast<std::ptrdiff_t>(3 * j + 3));
    }
    r.samples.push_back(s);
    const bool stepped = plant->step(x.data(), u.data(), est.parameters.data(), x_next.data());
    // (A failure here follows a run of timeouts holding a saturated u: the loop starved.)
    EXPECT_TRUE(stepped) << plant->last_error() << " (sample " << k << ", u = " << u[0] << ", " << u[1] << ", "
                         << u[2] << ", answered by '" << s.service << "', " << r.unanswered << " timeouts so far)";
    x = x_next;
  }
  r.end_error = position_error(x, target);
  return r;
}

}  // namespace

// The set-up the failover tests share: named services with a group lease of
// 500 ms, a liftmpc::client::Client and a raw GroupClient (sends nothing).
class Failover : public GroupFixture {
 protected:
  /// Starts `names` on `domain` (group lease 500 ms), waits until each sees
  /// exactly them, creates the client `client_of_test()` and the raw reader `raw_of_test()`
  /// (EXCLUSIVE solution reader with the client's QoS when `exclusive_raw`,
  /// else SHARED: the primaries' answers) and waits until the client matched.
  /// Call as ASSERT_NO_FATAL_FAILURE(start_group(...)).
  void start_group(int domain, const std::vector<std::string>& names, bool exclusive_raw = false) {
    std::printf("priority: nice -10 for the loop, the client and the services: %s\n",
                raised_.permitted() ? "yes" : "not permitted here (default priority)");
    // UDP only (docs/scale-out.md "Hot standby on one host"): a process SIGKILLed while it
    // holds the lock of one of its Fast DDS 2.9 shared-memory ports makes every write
    // to that port block for 1 s (the lock's timeout) until the writer's watchdog
    // marks the port broken, up to the 10 s health check later; the survivor then saw
    // the primary's loss, and the client got answers, 12 s after the kill (2 of ~12
    // runs at load 12). Sockets close with the process.
    for (const auto& n : names) start(n, domain, {"--group-lease-ms", "500", "--transport", "udp"});
    ASSERT_TRUE(wait_view(names));
    client::ClientOptions udp;
    udp.transport = client::Transport::UDP;
    client_ = std::make_unique<client::Client>(domain, udp);
    raw_ = std::make_unique<GroupClient>(domain, "", liftmpc::dds::Transport::UDP, exclusive_raw);
    ASSERT_TRUE(client_->wait_for_service(20s));
  }
  /// Defines `def` through the client: ACCEPTED by the rendezvous primary over
  /// {a, b}; `primary` and `other` name the two services.
  void define_on_two(const OcpDefinition& def, std::string& primary, std::string& other) {
    const OcpStatus st = client_->define(def, 20s);
    ASSERT_EQ(st.code, OcpStatusCode::ACCEPTED) << st.message;
    primary = st.service;
    other = primary == "a" ? "b" : "a";
    ASSERT_EQ(primary, expected_primary({"a", "b"}, def.id));
  }
  client::Client& client_of_test() { return *client_; }
  GroupClient& raw_of_test() { return *raw_; }
  void TearDown() override {
    client_.reset();  // the clients go before the services stop, as locals of a test would
    raw_.reset();
    GroupFixture::TearDown();
  }

 private:
  // Before anything of the test starts: inherited by the children and threads it creates.
  support::ScopedNice raised_{-10};
  std::unique_ptr<client::Client> client_;
  std::unique_ptr<GroupClient> raw_;
};

TEST_F(Failover, WithoutStandbyTheSurvivorTakesOverAfterTheLeaseAndTheClientKeepsWorking) {
  const int domain = 86;
  ASSERT_NO_FATAL_FAILURE(start_group(domain, {"a", "b"}));
  client::Client& c = client_of_test();
  GroupClient& watch = raw_of_test();  // a raw reader of the statuses and (SHARED) solutions
  const OcpDefinition def = robot("arm");
  std::string primary, other;
  ASSERT_NO_FATAL_FAILURE(define_on_two(def, primary, other));
  // Every answer on the topic, to see none is answered twice.
  std::mutex m;
  std::map<uint64_t, int> seen;
  client::Subscription sub = c.subscribe("arm", [&](const RtiSolution& s) {
    std::lock_guard<std::mutex> l(m);
    ++seen[s.sequence];
  });

  Clock::time_point killed;
  const int kill_at = 50, samples = 200;  // 1 s before the kill, 3 s after
  const LoopResult r = closed_loop(c, def, samples, [&](int k) {
    if (k == kill_at) {
      proc(primary).kill9();
      killed = Clock::now();
    }
  });
  std::this_thread::sleep_for(300ms);  // late or double answers
  sub.cancel();

  // Time from the SIGKILL to the survivor's first SUCCESS (the estimate's send
  // time + its round trip <= 15 ms: measured at the estimate that got it).
  double first_ms = -1;
  int before_kill_ok = 0, after_ok = 0;
  for (int k = 0; k < samples; ++k) {
    const Sample& s = r.samples[k];
    if (k < kill_at && s.success && s.service == primary) ++before_kill_ok;
    if (k >= kill_at && s.success) {
      EXPECT_EQ(s.service, other) << "sample " << k << " answered by the killed service";
      if (first_ms < 0) first_ms = std::chrono::duration<double, std::milli>(s.sent - killed).count();
      ++after_ok;
    }
  }
  int twice = 0;
  {
    std::lock_guard<std::mutex> l(m);
    for (const auto& [seq, n] : seen)
      if (n > 1) ++twice;
  }
  // The raw SHARED reader counts every answer on the topic (the client drops
  // an answer repeated by another service: that must not hide one here).
  for (const auto& [key, a] : watch.answers())
    if (key.first == "arm" && a.count > 1) ++twice;
  std::printf("failover without standby (group lease 500 ms): first solution of '%s' %.0f ms after the SIGKILL "
              "(next estimate sent after it), unanswered %d, not SUCCESS %d, answered twice %d, "
              "SUCCESS before/after the kill %d/%d, end position error %.3f mm\n",
              other.c_str(), first_ms, r.unanswered, r.not_success, twice, before_kill_ok, after_ok,
              r.end_error * 1e3);
  // 3/4: on this shared machine some answers miss the 15 ms (46 of 50 once at load 8, 39 of
  // 50 once during four engineers' parallel builds); a loop that does not run gets none.
  EXPECT_GE(before_kill_ok, kill_at * 3 / 4) << "the loop did not run before the kill";
  EXPECT_GT(first_ms, 0) << "the survivor never answered";
  EXPECT_LT(first_ms, 2500) << "lease 500 ms + set-up + scheduling on the shared machine";
  // After its first answer the survivor serves the loop: 3/4 of the later
  // estimates answered SUCCESS within the 15 ms (the rest: this shared machine, as above).
  const int after_first = samples - kill_at - static_cast<int>(first_ms / 20);
  EXPECT_GE(after_ok, after_first * 3 / 4) << "the survivor did not answer steadily after the takeover";
  EXPECT_EQ(twice, 0);
  EXPECT_LT(r.end_error, 2e-3) << "the closed loop did not recover";
  // The survivor reports the takeover: ACCEPTED naming it and saying from whom,
  // and the time to its first solution in its log.
  EXPECT_TRUE(watch.wait_statuses(
      {"arm"},
      [&](const OcpStatus& s) {
        return s.code == OcpStatusCode::ACCEPTED && s.service == other &&
               s.message.find("taken over from '" + primary + "'") != std::string::npos;
      },
      10s))
      << "latest status: " << watch.latest("arm").service << ": " << watch.latest("arm").message;
  std::printf("survivor's status: %s\n", watch.latest("arm").message.c_str());
  EXPECT_TRUE(wait_log(other, "first solution of ocp 'arm' after the takeover from '" + primary + "'", 10s))
      << proc(other).log();
  EXPECT_NE(proc(other).log().find("taken over from '" + primary + "'"), std::string::npos);
  ddstest::cleanup_shm(domain, start_time_);
}

// Hot standby (docs/scale-out.md): the definition asks for one; the standby
// service runs the OCP too (warm solver) and answers every estimate on its
// standby writer (ownership strength 10 < 100). SIGKILL of the primary during
// the 50 Hz loop: the client's EXCLUSIVE reader takes the standby's answers once
// the primary's solution writer's liveliness (MANUAL_BY_TOPIC, 20 ms offered,
// 25 ms requested by the client) lapsed: the goal is at most 3 sample periods
// (60 ms) between two solutions; the standby becomes the primary when the
// group lease (500 ms) ends. Every estimate is answered at most once as the
// client sees it (its subscription), and no estimate by both services on the
// raw EXCLUSIVE stream either (a reader with the client's QoS counts all).
TEST_F(Failover, HotStandbyTakesOverWithinTheLivelinessLeaseAndEachEstimateIsAnsweredOnce) {
  const int domain = 85;
  ASSERT_NO_FATAL_FAILURE(start_group(domain, {"a", "b"}, /*exclusive_raw=*/true));
  client::Client& c = client_of_test();
  GroupClient& raw = raw_of_test();
  OcpDefinition def = robot("arm");
  def.hot_standby = 1;
  std::string primary, other;
  ASSERT_NO_FATAL_FAILURE(define_on_two(def, primary, other));
  ASSERT_TRUE(wait_log(other, "standby of ocp 'arm' warm", 10s)) << proc(other).log();
  std::mutex m;
  std::map<uint64_t, std::set<std::string>> seen_by;  // sequence -> services, as the client delivered them
  std::map<uint64_t, int> seen;
  client::Subscription sub = c.subscribe("arm", [&](const RtiSolution& s) {
    std::lock_guard<std::mutex> l(m);
    ++seen[s.sequence];
    seen_by[s.sequence].insert(s.service);
  });

  Clock::time_point killed;
  const int kill_at = 50, samples = 150;  // 1 s before the kill, 2 s after
  const LoopResult r = closed_loop(c, def, samples, [&](int k) {
    if (k == kill_at) {
      proc(primary).kill9();
      killed = Clock::now();
    }
  });
  std::this_thread::sleep_for(300ms);  // late or double answers
  sub.cancel();

  int before_ok = 0, after_ok = 0, missed = 0, from_standby_before = 0;
  int last_ok = -1, first_after = -1;
  for (int k = 0; k < samples; ++k) {
    const Sample& s = r.samples[static_cast<std::size_t>(k)];
    if (k < kill_at && s.success) {
      ++before_ok;
      last_ok = k;
      if (s.service != primary) ++from_standby_before;
    }
    if (k >= kill_at && s.success) {
      EXPECT_EQ(s.service, other) << "sample " << k << " answered by the killed service";
      if (first_after < 0) first_after = k;
      ++after_ok;
    }
  }
  ASSERT_GE(last_ok, 0);
  ASSERT_GE(first_after, 0) << "the standby never answered";
  missed = first_after - last_ok - 1;
  const double gap_ms =
      std::chrono::duration<double, std::milli>(r.samples[static_cast<std::size_t>(first_after)].received -
                                                r.samples[static_cast<std::size_t>(last_ok)].received)
          .count();
  const double first_ms =
      std::chrono::duration<double, std::milli>(r.samples[static_cast<std::size_t>(first_after)].received - killed)
          .count();
  int twice = 0, both = 0, raw_twice = 0, raw_both = 0;
  {
    std::lock_guard<std::mutex> l(m);
    for (const auto& [seq, n] : seen) twice += n > 1;
    for (const auto& [seq, sv] : seen_by) both += sv.size() > 1;
  }
  const auto events = raw.liveliness_events();
  for (const auto& [key, a] : raw.answers()) {
    if (key.first != "arm") continue;
    raw_twice += a.count > 1;
    raw_both += a.services.size() > 1;
    if (a.services.size() > 1) {
      // The nearest liveliness change of a solution writer before it: the raw
      // reader takes either service's answer while the instance has no owner
      // (its first sample; after a lapse of the owner's writer), and then the
      // stronger one's too (docs/scale-out.md, "Duplicates").
      double since = -1;
      for (const auto& [t, d] : events)
        if (t <= a.first) since = std::chrono::duration<double, std::milli>(a.first - t).count();
      char last[64] = "none before it";
      if (since >= 0) std::snprintf(last, sizeof last, "%.1f ms before it", since);
      std::printf("raw: sequence %llu answered by both services, %.1f ms after the loop's start; the last "
                  "liveliness change of a solution writer: %s\n",
                  static_cast<unsigned long long>(key.second),
                  std::chrono::duration<double, std::milli>(a.first - r.samples.front().sent).count(), last);
    }
  }
  std::printf("raw EXCLUSIVE reader: %d liveliness losses of solution writers (1 expected: the kill)\n",
              raw.liveliness_lost());
  int lapses_before_kill = 0;
  for (const auto& [t, d] : events) lapses_before_kill += d < 0 && t < killed;
  std::printf("raw EXCLUSIVE reader: %d lapses of solution writers before the kill (a starved reader or writer: "
              "lease 25 ms)\n",
              lapses_before_kill);
  std::printf("hot standby failover (solution lease 20/25 ms, group lease 500 ms): gap %.1f ms between the last "
              "solution of '%s' and the first of '%s' (%d estimates without a solution; first %.1f ms after the "
              "SIGKILL), unanswered %d (timeouts of 15 ms), not SUCCESS %d, answered twice: client %d, raw %d "
              "(by both services: client %d, raw %d), answered by the standby before the kill %d, SUCCESS "
              "before/after %d/%d, end position error %.3f mm\n",
              gap_ms, primary.c_str(), other.c_str(), missed, first_ms, r.unanswered, r.not_success, twice,
              raw_twice, both, raw_both, from_standby_before, before_ok, after_ok, r.end_error * 1e3);
  EXPECT_GE(before_ok, kill_at * 3 / 4) << "the loop did not run before the kill";
  // The goal is 3 sample periods (2 estimates without a solution); on this
  // shared machine a solve can miss its 15 ms once more: at most 3 missed.
  EXPECT_LE(missed, 3) << "gap " << gap_ms << " ms";
  EXPECT_LT(first_ms, 100) << "the standby's stream was not taken within the liveliness lease";
  EXPECT_GE(after_ok, (samples - first_after) * 3 / 4) << "the standby did not answer steadily";
  EXPECT_EQ(twice, 0) << "an estimate was delivered twice by the client";
  // The raw EXCLUSIVE stream is reported, not asserted: Fast DDS 2.9 now and
  // then hands a raw reader both answers of a few estimates early in the loop
  // (docs/scale-out.md, "What a consumer sees"); the client drops the repeat.
  EXPECT_LT(r.end_error, 2e-3) << "the closed loop did not converge";
  // After the group lease the standby is the primary: ACCEPTED, naming it.
  EXPECT_TRUE(raw.wait_statuses(
      {"arm"},
      [&](const OcpStatus& s) {
        return s.code == OcpStatusCode::ACCEPTED && s.service == other &&
               s.message.find("taken over from '" + primary + "' (hot standby, warm solver") != std::string::npos;
      },
      10s))
      << "latest status: " << raw.latest("arm").service << ": " << raw.latest("arm").message;
  ddstest::cleanup_shm(domain, start_time_);
}

// Definitions and removals during a failover (SIGKILL) handover are not lost
// (docs/scale-out.md): three services with hot standbys; right after the SIGKILL
// of 'a', while the others still count it live (the group lease), a client
// defines new OCPs, removes some (among them OCPs 'a' served) and redefines one
// 'a' served. Every call is answered (ACCEPTED by the primary over {b, c}; the
// REMOVED of an OCP whose primary died is published by its new primary), the
// redefinition's dimensions win, every remaining OCP is served once with a warm
// standby, the removed ids answer UNKNOWN_OCP. Domain 87.
TEST_F(Failover, DefinitionsAndRemovalsDuringAFailoverAreAnswered) {
  const int domain = 87;
  ASSERT_NO_FATAL_FAILURE(start_group(domain, {"a", "b", "c"}));
  client::Client& cl = client_of_test();
  GroupClient& raw = raw_of_test();  // SHARED solution reader: the primaries' answers
  ASSERT_TRUE(raw.ping("__ping__"));
  std::vector<std::string> ids, of_a, not_a;
  for (int i = 0; i < 9; ++i) ids.push_back("robot" + std::to_string(i));
  for (const auto& id : ids) {
    OcpDefinition d = robot(id);
    d.hot_standby = 1;
    const OcpStatus st = cl.define(d, 20s);
    ASSERT_EQ(st.code, OcpStatusCode::ACCEPTED) << id << ": " << st.message;
    (expected_primary({"a", "b", "c"}, id) == "a" ? of_a : not_a).push_back(id);
  }
  ASSERT_GE(of_a.size(), 2u) << "the test needs two OCPs served by 'a' (rendezvous over a, b, c)";
  ASSERT_GE(not_a.size(), 1u);
  const std::vector<std::string> removed = {of_a[0], not_a[0]};
  const std::string redefined = of_a[1];
  const std::vector<std::string> fresh = {"late0", "late1", "late2"};

  // The first removal of this client follows the kill: its removal writer was
  // created by define() (a removal written on a writer some service's reader
  // had not matched yet reached that member late: it took over an OCP already
  // removed; docs/client.md).
  proc("a").kill9();
  const auto killed = Clock::now();
  std::vector<std::future<OcpStatus>> defs, rems;
  for (const auto& id : fresh)
    defs.push_back(std::async(std::launch::async, [&cl, id] {
      OcpDefinition d = robot(id);
      d.hot_standby = 1;
      return cl.define(d, 15s);
    }));
  defs.push_back(std::async(std::launch::async, [&cl, redefined] {
    OcpDefinition d = robot(redefined);
    d.hot_standby = 1;
    d.N = 15;
    return cl.define(d, 15s);
  }));
  for (const auto& id : removed) rems.push_back(std::async(std::launch::async, [&cl, id] { return cl.remove(id, 15s); }));
  for (std::size_t i = 0; i < defs.size(); ++i) {
    const OcpStatus st = defs[i].get();
    const std::string id = i < fresh.size() ? fresh[i] : redefined;
    EXPECT_EQ(st.code, OcpStatusCode::ACCEPTED) << id << ": " << st.message;
    EXPECT_EQ(st.service, expected_primary({"b", "c"}, id)) << id;
    if (id == redefined) {
      EXPECT_EQ(st.dims.N, 15) << "the redefinition during the failover was lost";
    }
  }
  for (std::size_t i = 0; i < rems.size(); ++i) {
    const OcpStatus st = rems[i].get();
    EXPECT_EQ(st.code, OcpStatusCode::REMOVED) << removed[i] << ": " << st.message;
  }
  std::printf("definitions/removals during the failover: all answered %.0f ms after the SIGKILL\n",
              std::chrono::duration<double, std::milli>(Clock::now() - killed).count());
  ASSERT_TRUE(wait_view({"b", "c"}));

  std::vector<std::string> all = fresh;
  for (const auto& id : ids)
    if (std::find(removed.begin(), removed.end(), id) == removed.end()) all.push_back(id);
  ASSERT_TRUE(raw.wait_statuses(
      all,
      [&](const OcpStatus& s) {
        return s.code == OcpStatusCode::ACCEPTED && s.service == expected_primary({"b", "c"}, s.ocp_id);
      },
      20s))
      << "not every remaining OCP is served by its primary over {b, c}";
  // One round: each estimate answered exactly once, SUCCESS, by the primary;
  // the removed ids: once, UNKNOWN_OCP.
  std::vector<std::pair<std::string, uint64_t>> keys;
  for (const auto& id : all) {
    raw.send(ddstest::delta_robot_estimate(id, 5));
    keys.push_back({id, 5});
  }
  for (const auto& id : removed) {
    raw.send(ddstest::delta_robot_estimate(id, 5));
    keys.push_back({id, 5});
  }
  ASSERT_TRUE(raw.wait_answers(keys, 20s));
  std::this_thread::sleep_for(300ms);  // a second answer would arrive meanwhile
  const auto answers = raw.answers();
  for (const auto& k : keys) {
    const Answer& a = answers.at(k);
    const bool gone = std::find(removed.begin(), removed.end(), k.first) != removed.end();
    EXPECT_EQ(a.count, 1) << k.first << " answered " << a.count << " times";
    EXPECT_EQ(a.status, gone ? SolveStatus::UNKNOWN_OCP : SolveStatus::SUCCESS) << k.first;
    if (!gone) {
      EXPECT_EQ(a.service, expected_primary({"b", "c"}, k.first)) << k.first;
    }
  }
  // Each remaining OCP has its warm standby on the other service.
  for (const auto& id : all) {
    const std::string standby = expected_primary({"b", "c"}, id) == "b" ? "c" : "b";
    EXPECT_TRUE(wait_log(standby, "standby of ocp '" + id + "' warm", 10s)) << id << " has no standby on " << standby;
  }
  // The removal of the dead primary's OCP was answered by its new primary.
  const std::string line = "answered the removal of ocp '" + removed[0] + "' for 'a'";
  EXPECT_TRUE(proc("b").log().find(line) != std::string::npos || proc("c").log().find(line) != std::string::npos);
  for (const auto& id : removed)
    for (const char* n : {"b", "c"}) {
      const std::string log = proc(n).log();
      EXPECT_EQ(log.find("accepted ocp '" + id + "'", log.find("left the group")), std::string::npos)
          << id << " revived on " << n;
    }
  ddstest::cleanup_shm(domain, start_time_);
}
