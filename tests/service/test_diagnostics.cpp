// Unit tests of the diagnostics parts of liftmpc-service (service/src/statistics,
// service/src/diagnostics): percentiles, the per-OCP rates of make_diagnostics,
// the publisher's thread and period, the process figures, the log levels of
// core lines (service/src/logging).
#include <gtest/gtest.h>

#include <atomic>
#include <chrono>
#include <mutex>
#include <thread>
#include <vector>

#include "diagnostics.hpp"
#include "logging.hpp"
#include "statistics.hpp"

using namespace liftmpc;
using namespace liftmpc::service;
using namespace std::chrono_literals;

TEST(Diagnostics, PercentilesByNearestRank) {
  std::vector<double> none;
  EXPECT_EQ(percentile_of(none, 0.99), 0.0);
  std::vector<double> v;
  for (int i = 100; i >= 1; --i) v.push_back(i);  // 1..100, reversed
  EXPECT_EQ(percentile_of(v, 0.99), 99.0);
  EXPECT_EQ(percentile_of(v, 0.5), 50.0);
  EXPECT_EQ(percentile_of(v, 1.0), 100.0);
  std::vector<double> one = {7};
  EXPECT_EQ(percentile_of(one, 0.99), 7.0);
  // A slow tail shows at p99, not at p50.
  std::vector<double> tail(1000, 10.0);
  for (int i = 0; i < 20; ++i) tail[i * 37] = 500.0;
  EXPECT_EQ(percentile_of(tail, 0.99), 500.0);
  EXPECT_EQ(percentile_of(tail, 0.5), 10.0);
}

TEST(Diagnostics, RecorderKeepsRoundTripAndP99) {
  OcpStatsRecorder r;
  for (int i = 1; i <= 100; ++i) r.solution(i, false, 2.0 * i);
  r.preparation(30);
  const OcpStatistics s = r.snapshot();
  EXPECT_EQ(s.samples, 100u);
  EXPECT_EQ(s.p99_feedback_us, 99.0);
  EXPECT_EQ(s.median_feedback_us, 50.5);
  EXPECT_EQ(s.median_roundtrip_us, 101.0);
  EXPECT_EQ(s.p99_roundtrip_us, 198.0);
  EXPECT_EQ(s.p99_preparation_us, 30.0);
}

TEST(Diagnostics, RatesFromTwoSnapshotsSortedByOcp) {
  OcpStatistics a, b;
  a.ocp_id = "b_ocp";
  a.model = "chain";
  a.samples = 100;
  a.errors = 2;
  a.median_feedback_us = 40;
  a.p99_feedback_us = 90;
  a.queue_depth = 3;
  b.ocp_id = "a_ocp";
  b.samples = 5;
  std::vector<OcpStatistics> before = {a, b};
  before[0].samples = 50;  // b_ocp: +50 samples, +0 errors over 2 s
  before[1].samples = 10;  // a_ocp: counters went back (replaced OCP): counted from 0
  const ServiceDiagnostics d = make_diagnostics({a, b}, &before, 2.0);
  ASSERT_EQ(d.ocps.size(), 2u);
  EXPECT_EQ(d.ocps[0].ocp, "a_ocp");
  EXPECT_EQ(d.ocps[1].ocp, "b_ocp");
  EXPECT_DOUBLE_EQ(d.ocps[1].rate_hz, 25.0);
  EXPECT_DOUBLE_EQ(d.ocps[0].rate_hz, 2.5);
  EXPECT_EQ(d.ocps[1].queue_depth, 3);
  EXPECT_EQ(d.ocps[1].feedback_p99_us, 90.0);
  EXPECT_EQ(d.ocps[1].model, "chain");
  EXPECT_EQ(d.ocp_count, 2);
  EXPECT_EQ(d.samples, 105u);
  EXPECT_EQ(d.errors, 2u);
  // No previous snapshot: no rates.
  EXPECT_EQ(make_diagnostics({a}, nullptr, 1.0).ocps[0].rate_hz, 0.0);
  // A new OCP (not in the previous snapshot) counts from 0.
  const std::vector<OcpStatistics> only_b = {b};
  EXPECT_DOUBLE_EQ(make_diagnostics({a}, &only_b, 4.0).ocps[0].rate_hz, 25.5);
}

TEST(Diagnostics, LoadFieldsFromTheLatestMeasurement) {
  OcpStatistics a, b;
  a.ocp_id = "a";
  b.ocp_id = "b";
  ServiceDiagnostics d = make_diagnostics({a, b}, nullptr, 1.0);
  LoadState st;
  st.capacity_workers = 2;
  apply_load(d, st);  // not measured yet: the capacity only
  EXPECT_EQ(d.capacity_workers, 2.0);
  EXPECT_EQ(d.demand_workers, 0.0);
  EXPECT_EQ(d.overloaded, 0);
  st.measured = true;
  st.overloaded = true;
  st.load.demand_workers = 3.5;
  st.load.ocps = {{"b", 100, 3.5, 7}};  // "a" was set up after the measurement
  apply_load(d, st);
  EXPECT_EQ(d.demand_workers, 3.5);
  EXPECT_EQ(d.overloaded, 1);
  ASSERT_EQ(d.ocps.size(), 2u);
  EXPECT_EQ(d.ocps[0].ocp, "a");
  EXPECT_EQ(d.ocps[0].demand_workers, 0.0);
  EXPECT_EQ(d.ocps[0].overloaded, 0);
  EXPECT_EQ(d.ocps[1].demand_workers, 3.5);
  EXPECT_EQ(d.ocps[1].overloaded, 1);
  st.load.ocps = {{"b", 100, 1.5, 0}};
  st.load.demand_workers = 1.5;
  st.overloaded = false;
  apply_load(d, st);
  EXPECT_EQ(d.overloaded, 0);
  EXPECT_EQ(d.ocps[1].overloaded, 0);
  EXPECT_EQ(d.ocps[1].demand_workers, 1.5);
}

TEST(Diagnostics, ProcessUsageAndName) {
  const ProcessUsage u0 = read_process_usage();
  EXPECT_GT(u0.rss_bytes, 1e5);
  // Burn CPU until 50 ms of it are counted (a loaded machine gives this thread
  // only part of a core: bounded by wall time, not assumed from it).
  volatile double x = 0;
  const auto end = std::chrono::steady_clock::now() + 20s;
  ProcessUsage u1 = u0;
  while (std::chrono::steady_clock::now() < end && u1.cpu_s < u0.cpu_s + 0.05) {
    for (int i = 0; i < 100000; ++i) x = x + 1;
    u1 = read_process_usage();
  }
  EXPECT_GE(u1.cpu_s, u0.cpu_s + 0.05) << "20 s of busy loop counted less than 50 ms of CPU";
  const std::string n = default_service_name();
  EXPECT_EQ(n.rfind("liftmpc-service@", 0), 0u) << n;
  EXPECT_NE(n.find(":" + std::to_string(getpid())), std::string::npos) << n;
}

TEST(Diagnostics, PublisherFirstSampleAtOnceThenPeriodicAndStops) {
  std::mutex m;
  std::vector<ServiceDiagnostics> got;
  std::atomic<int> calls{0};
  DiagnosticsPublisher::Sources src;
  src.statistics = [&] {
    OcpStatistics s;
    s.ocp_id = "x";
    s.samples = static_cast<uint64_t>(10 * ++calls);
    return std::vector<OcpStatistics>{s};
  };
  src.service_fields = [](ServiceDiagnostics& d) { d.threads = 7; };
  src.publish = [&](const ServiceDiagnostics& d) {
    std::lock_guard<std::mutex> l(m);
    got.push_back(d);
  };
  const auto t0 = std::chrono::steady_clock::now();
  {
    DiagnosticsPublisher p(0.1, "svc", src);
    std::this_thread::sleep_for(550ms);
  }
  const double ran = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  const int n = calls.load();
  std::this_thread::sleep_for(200ms);
  EXPECT_EQ(calls.load(), n) << "published after it was destroyed";
  std::lock_guard<std::mutex> l(m);
  ASSERT_GE(got.size(), 3u);
  EXPECT_LE(got.size(), static_cast<std::size_t>(ran / 0.1) + 2);
  EXPECT_EQ(got[0].service_name, "svc");
  EXPECT_EQ(got[0].threads, 7);
  EXPECT_EQ(got[0].ocps[0].rate_hz, 0.0);  // the first one has no previous snapshot
  EXPECT_GT(got[1].ocps[0].rate_hz, 0.0);  // +10 samples over ~0.1 s
  EXPECT_GT(got[1].period_s, 0.05);
  EXPECT_GT(got[1].rss_mb, 0.1);
}

TEST(Logging, CoreLinesGetTheirLevels) {
  std::string_view text;
  EXPECT_EQ(classify("error: estimate listener: boom", &text), spdlog::level::err);
  EXPECT_EQ(text, "estimate listener: boom");
  EXPECT_EQ(classify("warning: 3 sample(s) lost", &text), spdlog::level::warn);
  EXPECT_EQ(text, "3 sample(s) lost");
  EXPECT_EQ(classify("rejected ocp 'x': N: must be in 1..2000, got 0", &text), spdlog::level::warn);
  EXPECT_EQ(text, "rejected ocp 'x': N: must be in 1..2000, got 0");
  EXPECT_EQ(classify("FAILED ocp 'x': prepare: nan", &text), spdlog::level::err);
  EXPECT_EQ(classify("accepted ocp 'x': model chain", &text), spdlog::level::info);
  EXPECT_EQ(classify("debug: queue 3", &text), spdlog::level::debug);
  spdlog::level::level_enum l = spdlog::level::info;
  EXPECT_TRUE(parse_log_level("warning", &l));
  EXPECT_EQ(l, spdlog::level::warn);
  EXPECT_TRUE(parse_log_level("off", &l));
  EXPECT_EQ(l, spdlog::level::off);
  EXPECT_FALSE(parse_log_level("loud", &l));
  EXPECT_EQ(l, spdlog::level::off);
}
