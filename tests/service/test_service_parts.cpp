// Unit tests of the parts of liftmpc-service: OcpTable, WorkerPool /
// SetupQueue, MemoryBudget, statistics, OcpRunner (with a real solver and a
// recording sink instead of DDS).
#include <gtest/gtest.h>

#include <atomic>
#include <chrono>
#include <condition_variable>
#include <map>
#include <mutex>
#include <thread>

#include "liftmpc/problems.hpp"
#include "memory_budget.hpp"
#include "ocp_runner.hpp"
#include "ocp_table.hpp"
#include "statistics.hpp"
#include "worker_pool.hpp"

using namespace liftmpc;
using namespace liftmpc::service;
using namespace std::chrono_literals;

// ------------------------------------------------------------------ OcpTable
namespace {
struct Entry {
  std::string name;
};
using Table = OcpTable<Entry>;
using D = Table::Decision;
}  // namespace

TEST(OcpTable, AcceptReplaceRejectKeepsOldAndRemoveForgetsEverything) {
  Table t;
  std::vector<D::Kind> kinds;
  auto rec = [&](const D& d) { kinds.push_back(d.kind); };
  const uint64_t g1 = t.begin_setup("a");
  EXPECT_EQ(t.why_missing("a", nullptr), Table::Missing::IN_SETUP);
  EXPECT_EQ(t.finish_setup("a", g1, std::make_shared<Entry>(Entry{"v1"}), "", rec), nullptr);
  ASSERT_TRUE(t.find("a"));
  EXPECT_EQ(t.find("a")->name, "v1");
  // Replacement returns the old entry.
  const uint64_t g2 = t.begin_setup("a");
  auto old = t.finish_setup("a", g2, std::make_shared<Entry>(Entry{"v2"}), "", rec);
  ASSERT_TRUE(old);
  EXPECT_EQ(old->name, "v1");
  EXPECT_EQ(t.find("a")->name, "v2");
  // A rejected redefinition keeps the running one.
  bool had_old = false;
  const uint64_t g3 = t.begin_setup("a");
  t.finish_setup("a", g3, nullptr, "N: bad", [&](const D& d) {
    kinds.push_back(d.kind);
    had_old = d.had_old;
  });
  EXPECT_TRUE(had_old);
  EXPECT_EQ(t.find("a")->name, "v2");
  EXPECT_EQ(t.remembered_ids(), 0u);  // not remembered as rejected: it runs
  // Removal forgets the id completely.
  t.remove("a", rec);
  EXPECT_FALSE(t.find("a"));
  EXPECT_EQ(t.why_missing("a", nullptr), Table::Missing::UNKNOWN);
  EXPECT_EQ(t.remembered_ids(), 0u);
  EXPECT_EQ(kinds, (std::vector<D::Kind>{D::ACCEPTED, D::ACCEPTED, D::REJECTED, D::REMOVED}));
}

TEST(OcpTable, LatestWinsAndStaleSetupsAreDropped) {
  Table t;
  const uint64_t g1 = t.begin_setup("a");
  const uint64_t g2 = t.begin_setup("a");  // newer definition while g1 sets up
  D::Kind k = D::ACCEPTED;
  t.finish_setup("a", g1, std::make_shared<Entry>(Entry{"old"}), "", [&](const D& d) { k = d.kind; });
  EXPECT_EQ(k, D::STALE);
  EXPECT_FALSE(t.find("a"));
  EXPECT_EQ(t.why_missing("a", nullptr), Table::Missing::IN_SETUP);
  t.finish_setup("a", g2, std::make_shared<Entry>(Entry{"new"}), "", [&](const D& d) { k = d.kind; });
  EXPECT_EQ(k, D::ACCEPTED);
  EXPECT_EQ(t.find("a")->name, "new");
  // A removal while a set-up is in flight makes it stale.
  const uint64_t g3 = t.begin_setup("b");
  t.remove("b", nullptr);
  t.finish_setup("b", g3, std::make_shared<Entry>(Entry{"b"}), "", [&](const D& d) { k = d.kind; });
  EXPECT_EQ(k, D::STALE);
  EXPECT_FALSE(t.find("b"));
  EXPECT_EQ(t.remembered_ids(), 0u);
}

TEST(OcpTable, RejectionsRememberedBoundedAndForgottenOnRemoval) {
  Table t;
  for (std::size_t i = 0; i < Table::kMaxRememberedRejections + 50; ++i) {
    const std::string id = "r" + std::to_string(i);
    t.finish_setup(id, t.begin_setup(id), nullptr, "N: bad " + id, nullptr);
  }
  EXPECT_EQ(t.remembered_ids(), Table::kMaxRememberedRejections);
  std::string why;
  EXPECT_EQ(t.why_missing("r0", &why), Table::Missing::UNKNOWN);  // oldest forgotten first
  const std::string last = "r" + std::to_string(Table::kMaxRememberedRejections + 49);
  EXPECT_EQ(t.why_missing(last, &why), Table::Missing::REJECTED);
  EXPECT_EQ(why, "N: bad " + last);
  t.remove(last, nullptr);
  EXPECT_EQ(t.why_missing(last, &why), Table::Missing::UNKNOWN);
  // 2000 define/remove cycles leave nothing behind.
  Table u;
  for (int i = 0; i < 2000; ++i) {
    const std::string id = "x" + std::to_string(i);
    u.finish_setup(id, u.begin_setup(id), std::make_shared<Entry>(Entry{id}), "", nullptr);
    u.remove(id, nullptr);
  }
  EXPECT_EQ(u.size(), 0u);
  EXPECT_EQ(u.remembered_ids(), 0u);
}

// ------------------------------------------------------------------ pools
namespace {
struct CountingTask : Task {
  std::atomic<int> runs{0};
  bool run() noexcept override {
    ++runs;
    return false;
  }
};
}  // namespace

TEST(WorkerPool, RunsEveryScheduledTaskAndStops) {
  WorkerPool pool(2, 0);
  EXPECT_EQ(pool.threads(), 2);
  std::vector<std::shared_ptr<CountingTask>> tasks;
  for (int i = 0; i < 200; ++i) tasks.push_back(std::make_shared<CountingTask>());
  for (auto& t : tasks) pool.schedule(t);  // beyond the initial 64 slots: the ring grows
  const auto deadline = std::chrono::steady_clock::now() + 10s;
  auto total = [&] {
    int n = 0;
    for (auto& t : tasks) n += t->runs;
    return n;
  };
  while (total() < 200 && std::chrono::steady_clock::now() < deadline) std::this_thread::sleep_for(1ms);
  EXPECT_EQ(total(), 200);
  pool.stop();
  pool.schedule(tasks[0]);  // ignored after stop
  std::this_thread::sleep_for(10ms);
  EXPECT_EQ(total(), 200);
}

TEST(SetupQueue, FifoOnItsOwnThreadAndSurvivesThrowingJobs) {
  std::vector<std::string> logs;
  std::mutex m;
  std::condition_variable cv;
  std::vector<int> order;
  SetupQueue q([&](const std::string& l) {
    std::lock_guard<std::mutex> g(m);
    logs.push_back(l);
  });
  const auto caller = std::this_thread::get_id();
  std::atomic<bool> other_thread{true};
  for (int i = 0; i < 5; ++i) {
    q.post([&, i] {
      if (std::this_thread::get_id() == caller) other_thread = false;
      if (i == 2) throw std::runtime_error("boom");
      std::lock_guard<std::mutex> g(m);
      order.push_back(i);
      cv.notify_all();
    });
  }
  std::unique_lock<std::mutex> l(m);
  ASSERT_TRUE(cv.wait_for(l, 10s, [&] { return order.size() == 4; }));
  EXPECT_EQ(order, (std::vector<int>{0, 1, 3, 4}));
  ASSERT_EQ(logs.size(), 1u);
  EXPECT_NE(logs[0].find("boom"), std::string::npos);
  EXPECT_TRUE(other_thread);
}

// ------------------------------------------------------------------ budget
TEST(MemoryBudget, LeasesFitOrAreRefusedNamingTheBudgetAndAreGivenBack) {
  auto b = MemoryBudget::create(100.0 * 1048576);
  std::string why;
  auto l1 = b->acquire(60.0 * 1048576, &why);
  ASSERT_TRUE(l1);
  EXPECT_NEAR(b->used(), 60.0 * 1048576, 1);
  auto l2 = b->acquire(50.0 * 1048576, &why);
  EXPECT_FALSE(l2);
  EXPECT_NE(why.find("memory budget"), std::string::npos) << why;
  EXPECT_NE(why.find("50 MB"), std::string::npos) << why;
  EXPECT_NE(why.find("40 MB"), std::string::npos) << why;   // what is left
  EXPECT_NE(why.find("100 MB"), std::string::npos) << why;  // the budget
  l1.reset();
  EXPECT_EQ(b->used(), 0.0);
  EXPECT_TRUE(b->acquire(90.0 * 1048576, &why));
  auto unlimited = MemoryBudget::create(0);
  EXPECT_TRUE(unlimited->acquire(1e15, &why));
  EXPECT_GT(default_budget_bytes(), 1e8);
}

// ------------------------------------------------------------------ statistics
TEST(Statistics, MediansOverTheWindowAndReport) {
  EXPECT_EQ(median_of({}), 0.0);
  EXPECT_EQ(median_of({3, 1, 2}), 2.0);
  EXPECT_EQ(median_of({4, 1, 3, 2}), 2.5);
  RollingWindow w(3);
  for (double v : {1.0, 2.0, 3.0, 100.0}) w.add(v);  // 1 drops out
  EXPECT_EQ(median_of(w.values()), 3.0);
  OcpStatsRecorder r;
  for (int i = 1; i <= 2000; ++i) r.solution(i, i % 2 == 0);
  r.error();
  r.overload();
  r.preparation(10);
  OcpStatistics s = r.snapshot();
  EXPECT_EQ(s.samples, 2000u);
  EXPECT_EQ(s.errors, 2u);
  EXPECT_EQ(s.overloads, 1u);
  EXPECT_EQ(s.inline_feedbacks, 1000u);
  EXPECT_EQ(s.max_feedback_us, 2000.0);
  EXPECT_NEAR(s.median_feedback_us, 2000 - OcpStatsRecorder::kWindow / 2.0 + 0.5, 1.0);  // last 1024 samples
  s.ocp_id = "a";
  s.model = "m";
  OcpStatistics before = s;
  before.samples = 1500;
  before.busy_us = s.busy_us - 1e6;  // 1 s of solver time in the interval
  std::vector<OcpStatistics> prev{before};
  const std::string rep = format_report({s}, &prev, 2.0, 2);
  EXPECT_NE(rep.find("samples 2000 (+500)"), std::string::npos) << rep;
  EXPECT_NE(rep.find("overload 1"), std::string::npos) << rep;
  EXPECT_NE(rep.find("solver load 0.50 of 2 workers"), std::string::npos) << rep;
}

TEST(Statistics, EstimateLoadIsRateTimesSolverTimePerOcp) {
  OcpStatistics a, b;
  a.ocp_id = "a";
  a.samples = 300;
  a.errors = 100;
  a.overloads = 100;
  a.median_feedback_us = 500;
  a.median_preparation_us = 1500;  // 2 ms per estimate
  b.ocp_id = "b";                  // new in the interval: counts from 0
  b.samples = 100;
  b.median_feedback_us = 1000;
  b.median_preparation_us = 9000;  // 10 ms per estimate
  OcpStatistics a0 = a;
  a0.samples = 100;
  a0.errors = 0;
  a0.overloads = 0;
  std::vector<OcpStatistics> prev{a0};
  const LoadEstimate e = estimate_load({a, b}, &prev, 2.0);
  EXPECT_EQ(e.answered, 400u);   // a: 300 in the interval, b: 100
  EXPECT_EQ(e.overloads, 100u);
  // a: 150 estimates/s x 2 ms = 0.3 workers; b: 50/s x 10 ms = 0.5 workers
  EXPECT_NEAR(e.demand_workers, 0.8, 1e-9);
  ASSERT_EQ(e.ocps.size(), 2u);
  EXPECT_EQ(e.ocps[0].ocp_id, "a");
  EXPECT_NEAR(e.ocps[0].rate_hz, 150, 1e-9);
  EXPECT_NEAR(e.ocps[0].demand_workers, 0.3, 1e-9);
  EXPECT_EQ(e.ocps[0].overloads, 100u);
  EXPECT_NEAR(e.ocps[1].demand_workers, 0.5, 1e-9);
  EXPECT_EQ(e.ocps[1].overloads, 0u);
  EXPECT_NEAR(demand_workers(50, 1000, 9000), 0.5, 1e-12);
  EXPECT_EQ(estimate_load({a}, nullptr, 0).demand_workers, 0.0);
}

TEST(Statistics, LoadMonitorMeasuresIntervalsAndFlagsOverload) {
  LoadMonitor m(2);
  EXPECT_EQ(m.capacity(), 2.0);
  EXPECT_FALSE(m.latest().measured);
  OcpStatistics a;
  a.ocp_id = "a";
  a.median_feedback_us = 1000;
  a.median_preparation_us = 9000;  // 10 ms per estimate
  EXPECT_FALSE(m.update({a}, 1e6).measured);  // the first call only starts
  a.samples = 100;                           // 100 in 1 s: 1 worker
  LoadState st = m.update({a}, 2e6);
  EXPECT_TRUE(st.measured);
  EXPECT_NEAR(st.interval_s, 1.0, 1e-12);
  EXPECT_NEAR(st.load.demand_workers, 1.0, 1e-9);
  EXPECT_FALSE(st.overloaded);
  a.samples = 400;  // 300 in 1 s: 3 workers > 2
  st = m.update({a}, 3e6);
  EXPECT_NEAR(st.load.demand_workers, 3.0, 1e-9);
  EXPECT_TRUE(st.overloaded);
  EXPECT_TRUE(m.latest().overloaded);
  a.samples = 410;  // 10 solved, 5 answered OVERLOADED: below capacity, but overloaded
  a.errors = 5;
  a.overloads = 5;
  st = m.update({a}, 4e6);
  EXPECT_LT(st.load.demand_workers, 2.0);
  EXPECT_TRUE(st.overloaded);
  EXPECT_EQ(st.load.overloads, 5u);
  const std::string text = describe_load(st);
  EXPECT_NE(text.find("its 1 OCPs need about 0.15 workers"), std::string::npos) << text;
  EXPECT_NE(text.find("can run 2 at once"), std::string::npos) << text;
  EXPECT_NE(text.find("5 of 15 estimates in the last 1.0 s were answered OVERLOADED"), std::string::npos) << text;
  st = m.update({a}, 5e6);  // idle
  EXPECT_FALSE(st.overloaded);
  EXPECT_EQ(st.load.demand_workers, 0.0);
  EXPECT_GE(capacity_workers(1), 1.0);
  EXPECT_LE(capacity_workers(1), 1.0);
  EXPECT_LE(capacity_workers(256), static_cast<double>(std::max(1u, std::thread::hardware_concurrency())));
}

TEST(Admission, ModeNames) {
  AdmissionMode m = AdmissionMode::OFF;
  EXPECT_TRUE(parse_admission("reject", &m));
  EXPECT_EQ(m, AdmissionMode::REJECT);
  EXPECT_TRUE(parse_admission("warn", &m));
  EXPECT_EQ(m, AdmissionMode::WARN);
  EXPECT_TRUE(parse_admission("off", &m));
  EXPECT_EQ(m, AdmissionMode::OFF);
  EXPECT_FALSE(parse_admission("Reject", &m));
  EXPECT_EQ(m, AdmissionMode::OFF);
  EXPECT_STREQ(to_string(AdmissionMode::REJECT), "reject");
  EXPECT_EQ(ServiceOptions{}.admission, AdmissionMode::REJECT);
  EXPECT_TRUE(ServiceOptions{}.native_code);
}

// The prediction of a newcomer (docs/dds.md, "Admission"): step / period workers;
// refused when the step exceeds the period or the sum exceeds the capacity; the
// committed demand per OCP is the larger of its measurement and its prediction.
TEST(Admission, PredictionNamesTheNumbers) {
  EXPECT_DOUBLE_EQ(predicted_workers(5000, 0.02), 0.25);
  EXPECT_EQ(predicted_workers(0, 0.02), 0.0);
  EXPECT_EQ(predicted_workers(5000, 0), 0.0);
  EXPECT_EQ(predicted_admission_problem("r", 5000, 0, 10, 3, 1), "");  // no declared period: not predicted
  EXPECT_EQ(predicted_admission_problem("r", 5000, 0.02, 0.5, 3, 1), "");
  const std::string slow = predicted_admission_problem("r", 23100, 0.02, 0, 0, 2);
  EXPECT_EQ(slow.rfind("ocp 'r' cannot be served at its rate: its step takes 23.1 ms (CPU time", 0), 0u) << slow;
  EXPECT_NE(slow.find("its period is 20.0 ms (sample_period): one worker cannot keep up"), std::string::npos) << slow;
  const std::string full = predicted_admission_problem("c", 5000, 0.02, 0.8, 2, 1);
  EXPECT_EQ(full.rfind("ocp 'c' does not fit: its step takes 5.0 ms", 0), 0u) << full;
  EXPECT_NE(full.find(": 0.25 workers; the 2 OCPs running need about 0.80"), std::string::npos) << full;
  EXPECT_NE(full.find("together 1.05, and this service can run 1 at once"), std::string::npos) << full;
  EXPECT_NE(predicted_admission_problem("u", 850, 1e-5, 0, 0, 1).find("takes 850 us"), std::string::npos);

  OcpStatistics fed, declared, both;
  fed.ocp_id = "fed";
  declared.ocp_id = "declared";
  declared.step_cpu_us = 4000;
  declared.sample_period = 0.02;  // 0.2 workers, not fed
  both.ocp_id = "both";
  both.step_cpu_us = 1000;
  both.sample_period = 0.02;  // predicted 0.05, measured 0.3
  LoadState st;
  st.measured = true;
  st.load.ocps = {{"fed", 50, 0.4, 0}, {"both", 50, 0.3, 0}};
  EXPECT_NEAR(committed_workers({fed, declared, both}, st), 0.4 + 0.2 + 0.3, 1e-12);
  st.measured = false;  // no measurement: the predictions only
  EXPECT_NEAR(committed_workers({fed, declared, both}, st), 0.2 + 0.05, 1e-12);
}

// ------------------------------------------------------------------ OcpRunner
namespace {
struct Answer {
  RtiSolution sol;
  bool error = false;
};
class RecordingSink : public SolutionSink {
 public:
  void publish_solution(const RtiSolution& s) override { add(s, false); }
  void publish_error(const std::string& id, uint64_t seq, int64_t stamp, SolveStatus st, const std::string& msg) override {
    RtiSolution s;
    s.ocp_id = id;
    s.sequence = seq;
    s.stamp_ns = stamp;
    s.status = st;
    s.message = msg;
    add(s, true);
  }
  void publish_failure(const std::string&, const std::string& why, const OcpDimensions&) override {
    std::lock_guard<std::mutex> l(m);
    failures.push_back(why);
  }
  void log(const std::string&) override {}
  void add(const RtiSolution& s, bool err) {
    std::lock_guard<std::mutex> l(m);
    ++count[s.sequence];
    last[s.sequence] = Answer{s, err};
    cv.notify_all();
  }
  bool wait(std::size_t n, std::chrono::milliseconds t) {
    std::unique_lock<std::mutex> l(m);
    return cv.wait_for(l, t, [&] { return count.size() >= n; });
  }
  std::mutex m;
  std::condition_variable cv;
  std::map<uint64_t, int> count;
  std::map<uint64_t, Answer> last;
  std::vector<std::string> failures;
};

std::shared_ptr<OcpRunner> robot_runner(RecordingSink& sink, RunnerOptions o) {
  OcpDefinition d = problems::delta_robot(IntegratorScheme::EXACT_LIFTED, 2, 1);
  d.id = "robot";
  std::string err;
  auto solver = OcpSolver::create(d, &err);
  EXPECT_TRUE(solver) << err;
  return std::make_shared<OcpRunner>(std::move(solver), o, sink);
}

StateEstimate robot_estimate(uint64_t seq) {
  StateEstimate e;
  e.ocp_id = "robot";
  e.sequence = seq;
  e.x0 = problems::delta_robot_equilibrium_state();
  return e;
}

double now_us() {
  using namespace std::chrono;
  return duration<double, std::micro>(steady_clock::now().time_since_epoch()).count();
}
}  // namespace

TEST(OcpRunner, ErrorAnswersCarryNoTrajectoryAndEveryEstimateIsAnsweredOnce) {
  RecordingSink sink;
  RunnerOptions o;
  o.inline_limit_us = 0;  // always through the worker
  auto r = robot_runner(sink, o);
  WorkerPool pool(1, 0);
  // A good estimate, then a wrong-size one, then a good one.
  StateEstimate good = robot_estimate(1), bad = robot_estimate(2), good2 = robot_estimate(3);
  bad.x0.resize(3);
  for (auto* e : {&good, &bad, &good2})
    if (r->offer(*e, now_us())) pool.schedule(r);
  ASSERT_TRUE(sink.wait(3, 20s));
  std::lock_guard<std::mutex> l(sink.m);
  for (auto& [seq, n] : sink.count) EXPECT_EQ(n, 1) << seq;
  EXPECT_EQ(sink.last[1].sol.status, SolveStatus::SUCCESS);
  EXPECT_EQ(sink.last[1].sol.u0.size(), 3u);
  EXPECT_EQ(sink.last[2].sol.status, SolveStatus::INVALID_INPUT);
  EXPECT_TRUE(sink.last[2].sol.u0.empty() && sink.last[2].sol.U.empty() && sink.last[2].sol.X.empty());
  EXPECT_NE(sink.last[2].sol.message.find("x0"), std::string::npos);
  EXPECT_EQ(sink.last[3].sol.status, SolveStatus::SUCCESS);
  EXPECT_EQ(sink.last[3].sol.X.size(), 21u * 18u);
  EXPECT_TRUE(carries_trajectory(SolveStatus::SUCCESS));
  EXPECT_TRUE(carries_trajectory(SolveStatus::MAX_ITERATIONS));
  for (SolveStatus s : {SolveStatus::QP_INFEASIBLE, SolveStatus::QP_MAX_ITERATIONS, SolveStatus::NUMERICAL_ERROR,
                        SolveStatus::INVALID_INPUT, SolveStatus::UNKNOWN_OCP, SolveStatus::NOT_READY,
                        SolveStatus::OVERLOADED})
    EXPECT_FALSE(carries_trajectory(s));
}

TEST(OcpRunner, OverloadIsAnsweredOverloadedFullQueueAndTooLongWait) {
  RecordingSink sink;
  RunnerOptions o;
  o.inline_limit_us = 0;
  o.queue_capacity = 4;
  o.max_wait_us = 50e3;  // 50 ms
  auto r = robot_runner(sink, o);
  // No worker yet: the queue fills, the 5th..10th are refused at once.
  const double t0 = now_us();
  int schedules = 0;
  for (uint64_t s = 1; s <= 10; ++s) schedules += r->offer(robot_estimate(s), t0) ? 1 : 0;
  EXPECT_EQ(schedules, 1);  // idle -> busy once
  ASSERT_TRUE(sink.wait(6, 5s));
  {
    std::lock_guard<std::mutex> l(sink.m);
    for (uint64_t s = 5; s <= 10; ++s) {
      EXPECT_EQ(sink.last[s].sol.status, SolveStatus::OVERLOADED) << s;
      EXPECT_NE(sink.last[s].sol.message.find("overloaded"), std::string::npos) << sink.last[s].sol.message;
    }
  }
  // The queued four waited > 50 ms before a worker came: OVERLOADED as well.
  std::this_thread::sleep_for(80ms);
  r->run();
  ASSERT_TRUE(sink.wait(10, 5s));
  std::lock_guard<std::mutex> l(sink.m);
  for (uint64_t s = 1; s <= 4; ++s) {
    EXPECT_EQ(sink.last[s].sol.status, SolveStatus::OVERLOADED) << s;
    EXPECT_NE(sink.last[s].sol.message.find("waited"), std::string::npos) << sink.last[s].sol.message;
  }
  for (auto& [seq, n] : sink.count) EXPECT_EQ(n, 1) << seq;
  const OcpStatistics st = r->statistics();
  EXPECT_EQ(st.overloads, 10u);
}

TEST(OcpRunner, ExpireAnswersTheQueuedEstimatesPastTheWaitLimitOnceWithoutAWorker) {
  RecordingSink sink;
  RunnerOptions o;
  o.inline_limit_us = 0;
  o.queue_capacity = 8;
  o.max_wait_us = 50e3;
  auto r = robot_runner(sink, o);
  const double t0 = now_us();
  EXPECT_TRUE(r->offer(robot_estimate(1), t0 - 200e3));  // waited 200 ms already
  EXPECT_FALSE(r->offer(robot_estimate(2), t0 - 100e3));
  EXPECT_FALSE(r->offer(robot_estimate(3), t0));          // not yet
  EXPECT_EQ(r->expire(t0), 2u);                           // the deadline thread, no worker
  {
    std::lock_guard<std::mutex> l(sink.m);
    ASSERT_EQ(sink.count.size(), 2u);
    for (uint64_t s = 1; s <= 2; ++s) {
      EXPECT_EQ(sink.last[s].sol.status, SolveStatus::OVERLOADED) << s;
      EXPECT_NE(sink.last[s].sol.message.find("waited"), std::string::npos) << sink.last[s].sol.message;
    }
  }
  EXPECT_EQ(r->expire(t0 + 10e3), 0u);
  EXPECT_FALSE(r->run());  // solves #3 (in time), idle afterwards
  ASSERT_TRUE(sink.wait(3, 5s));
  std::lock_guard<std::mutex> l(sink.m);
  EXPECT_EQ(sink.last[3].sol.status, SolveStatus::SUCCESS);
  for (auto& [seq, n] : sink.count) EXPECT_EQ(n, 1) << seq;
}

TEST(OcpRunner, ATurnSolvesOneEstimateAndYieldsWhileMoreAreQueued) {
  RecordingSink sink;
  RunnerOptions o;
  o.inline_limit_us = 0;
  o.max_wait_us = 0;
  auto r = robot_runner(sink, o);
  const double t0 = now_us();
  EXPECT_TRUE(r->offer(robot_estimate(1), t0));
  EXPECT_FALSE(r->offer(robot_estimate(2), t0));
  EXPECT_TRUE(r->run());   // #1 solved and prepared; #2 waits for the next turn
  EXPECT_FALSE(r->run());  // #2, then idle
  ASSERT_TRUE(sink.wait(2, 5s));
  EXPECT_EQ(r->statistics().samples, 2u);
}

TEST(OcpRunner, InlineFeedbackThenWorkerPreparesAndMaxEstimateValues) {
  RecordingSink sink;
  RunnerOptions o;
  o.inline_limit_us = 1e9;  // always inline when idle
  auto r = robot_runner(sink, o);
  EXPECT_TRUE(r->offer(robot_estimate(1), now_us()));  // ran inline; caller schedules the preparation
  {
    std::lock_guard<std::mutex> l(sink.m);
    ASSERT_EQ(sink.count.size(), 1u);  // answered before offer() returned
    EXPECT_EQ(sink.last[1].sol.status, SolveStatus::SUCCESS);
  }
  // While busy (preparation pending), the next estimate is queued.
  EXPECT_FALSE(r->offer(robot_estimate(2), now_us()));
  r->run();  // prepares, then drains #2
  ASSERT_TRUE(sink.wait(2, 5s));
  EXPECT_EQ(r->statistics().inline_feedbacks, 1u);
  const OcpDimensions& d = r->dims();
  EXPECT_EQ(r->max_estimate_values(),
            static_cast<std::size_t>(d.nx + d.N * d.ny + d.ny_N + (d.N + 1) * d.np));
}
