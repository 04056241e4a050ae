// The diagnostics topic (liftmpc/diagnostics, docs/observability.md): real
// liftmpc-service processes, received by the real liftmpc::client library.
// Domain ids 70-72.
#include <gtest/gtest.h>

#include <algorithm>
#include <atomic>
#include <ctime>

#include "dds_harness.hpp"
#include "liftmpc/client.hpp"
#include "liftmpc/json.hpp"
#include "liftmpc/problems.hpp"

using namespace liftmpc;
using liftmpc::ddstest::ServiceProcess;
using Clock = std::chrono::steady_clock;
using namespace std::chrono_literals;

namespace {

const std::string kService = LIFTMPC_SERVICE_BIN;

const OcpDiagnostics* find_ocp(const ServiceDiagnostics& d, const std::string& id) {
  for (const auto& o : d.ocps)
    if (o.ocp == id) return &o;
  return nullptr;
}

class DiagnosticsTest : public ::testing::Test {
 protected:
  void TearDown() override {
    for (ServiceProcess* s : {&a_, &b_}) {
      if (s->running()) {
        EXPECT_TRUE(s->alive()) << "liftmpc-service died";
        EXPECT_EQ(s->stop(), 0) << "liftmpc-service did not stop cleanly on SIGTERM";
      }
      if (HasFailure()) {
        std::cerr << "---- service log (" << s->log_path() << ") ----\n" << s->log() << "----\n";
        s->keep_log();
      }
    }
    if (domain_ >= 0) liftmpc::ddstest::cleanup_shm(domain_, start_time_);
  }
  std::time_t start_time_ = std::time(nullptr);
  int domain_ = -1;
  ServiceProcess a_, b_;
};

}  // namespace

// Per OCP: counters, rate, feedback / preparation / round-trip percentiles, queue
// depth; per service: name, CPU, memory, OCP count, workers.
TEST_F(DiagnosticsTest, ClientReceivesPerOcpAndServiceFigures) {
  domain_ = 70;
  a_.start(kService, domain_, {"--diagnostics-period", "0.2", "--threads", "2"});
  client::Client c(domain_);
  OcpDefinition def = problems::chain(3);
  def.id = "chain3";
  ASSERT_EQ(c.define(def, 30s).code, OcpStatusCode::ACCEPTED);

  std::mutex m;
  std::vector<ServiceDiagnostics> seen;
  auto sub = c.subscribe_diagnostics([&](const ServiceDiagnostics& d) {
    std::lock_guard<std::mutex> l(m);
    seen.push_back(d);
  });
  const std::vector<double> x0 = problems::chain_x0(3);
  constexpr int kSolves = 40;
  for (int k = 0; k < kSolves; ++k) {
    const RtiSolution s = c.solve("chain3", x0, 20s);
    ASSERT_EQ(s.status, SolveStatus::SUCCESS) << s.message;
    std::this_thread::sleep_for(10ms);  // spread over more than one diagnostics period
  }
  StateEstimate bad;
  bad.ocp_id = "chain3";
  bad.sequence = c.next_sequence("chain3");
  bad.x0 = {1.0, 2.0};  // wrong size: INVALID_INPUT, counted as an error
  EXPECT_EQ(c.solve(bad, 20s).status, SolveStatus::INVALID_INPUT);

  // Wait for a sample that has seen everything, then for the idle one after it.
  ServiceDiagnostics last;
  const auto deadline = Clock::now() + 20s;
  bool complete = false, idle = false;
  double max_rate = 0;
  while (Clock::now() < deadline && !(complete && idle)) {
    std::this_thread::sleep_for(50ms);
    std::lock_guard<std::mutex> l(m);
    for (const auto& d : seen) {
      const OcpDiagnostics* o = find_ocp(d, "chain3");
      if (!o) continue;
      max_rate = std::max(max_rate, o->rate_hz);
      if (o->samples == kSolves && o->errors == 1) {
        if (complete && o->rate_hz == 0) idle = true;
        if (!complete) last = d;
        complete = true;
      }
    }
  }
  sub.cancel();
  ASSERT_TRUE(complete) << "no diagnostics sample with " << kSolves << " samples and 1 error";
  EXPECT_TRUE(idle) << "the rate did not drop to 0 once the estimates stopped";
  EXPECT_GT(max_rate, 1.0) << "no sample showed the rate while solving";

  EXPECT_EQ(last.service_name.rfind("liftmpc-service@", 0), 0u) << last.service_name;
  EXPECT_NE(last.service_name.find(":" + std::to_string(a_.pid())), std::string::npos) << last.service_name;
  EXPECT_EQ(last.ocp_count, 1);
  EXPECT_EQ(last.threads, 2);
  EXPECT_EQ(last.samples, static_cast<uint64_t>(kSolves));
  EXPECT_EQ(last.errors, 1u);
  EXPECT_GT(last.rss_mb, 5.0);       // a Fast DDS process with a solver
  EXPECT_LT(last.rss_mb, 4096.0);
  EXPECT_GE(last.cpu_percent, 0.0);
  EXPECT_LT(last.cpu_percent, 100.0 * (std::thread::hardware_concurrency() + 1));
  EXPECT_GT(last.period_s, 0.1);
  EXPECT_GT(last.memory_budget_mb, 0.0);  // default budget: half the machine
  EXPECT_GT(last.memory_used_mb, 0.0);
  EXPECT_GT(last.stamp_ns, 0);
  const OcpDiagnostics* o = find_ocp(last, "chain3");
  ASSERT_NE(o, nullptr);
  EXPECT_EQ(o->model, "chain");
  EXPECT_EQ(o->overloads, 0u);
  EXPECT_EQ(o->queue_depth, 0);
  EXPECT_GT(o->feedback_p50_us, 0.0);
  EXPECT_GE(o->feedback_p99_us, o->feedback_p50_us);
  EXPECT_GT(o->preparation_p50_us, 0.0);
  EXPECT_GE(o->preparation_p99_us, o->preparation_p50_us);
  // Round trip in the service = queue wait + feedback + publish >= feedback, sample by sample.
  EXPECT_GE(o->roundtrip_p50_us, o->feedback_p50_us);
  EXPECT_GE(o->roundtrip_p99_us, o->roundtrip_p50_us);
  EXPECT_GE(o->roundtrip_p99_us, o->feedback_p99_us);
  // The JSON form names every field.
  const std::string json = to_json(last, -1);
  EXPECT_NE(json.find("\"roundtrip_p99_us\""), std::string::npos) << json;
}

// Two services on one domain are listed apart; a stopped one is dropped.
TEST_F(DiagnosticsTest, ListsEveryServiceAndDropsAStoppedOne) {
  domain_ = 71;
  a_.start(kService, domain_, {"--diagnostics-period", "0.3"});
  b_.start(kService, domain_, {"--diagnostics-period", "0.3"});
  client::Client c(domain_);
  std::vector<ServiceDiagnostics> all;
  const auto deadline = Clock::now() + 30s;
  while (Clock::now() < deadline) {
    all = c.diagnostics(5s, 300ms);
    if (all.size() >= 2) break;
  }
  ASSERT_EQ(all.size(), 2u);
  EXPECT_NE(all[0].service_name, all[1].service_name);
  EXPECT_LT(all[0].service_name, all[1].service_name);  // sorted
  for (const auto& d : all) EXPECT_EQ(d.ocp_count, 0);

  ASSERT_EQ(b_.stop(), 0);
  bool dropped = false;
  const auto deadline2 = Clock::now() + 20s;
  while (Clock::now() < deadline2 && !dropped) {
    all = c.diagnostics(100ms, 0ms);
    dropped = all.size() == 1;
    std::this_thread::sleep_for(100ms);
  }
  EXPECT_TRUE(dropped) << all.size() << " services listed after one stopped";
  ASSERT_FALSE(all.empty());
  EXPECT_NE(all[0].service_name.find(":" + std::to_string(a_.pid())), std::string::npos) << all[0].service_name;
}

// --diagnostics-period 0: no diagnostics, solving unaffected.
TEST_F(DiagnosticsTest, PeriodZeroPublishesNothing) {
  domain_ = 72;
  a_.start(kService, domain_, {"--diagnostics-period", "0"});
  client::Client c(domain_);
  OcpDefinition def = problems::chain(3);
  def.id = "quiet";
  ASSERT_EQ(c.define(def, 30s).code, OcpStatusCode::ACCEPTED);
  EXPECT_EQ(c.solve("quiet", problems::chain_x0(3), 20s).status, SolveStatus::SUCCESS);
  EXPECT_TRUE(c.diagnostics(1500ms).empty());
}
