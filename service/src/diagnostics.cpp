#include "diagnostics.hpp"

#include <sys/resource.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cstdio>

namespace liftmpc::service {

ProcessUsage read_process_usage() {
  ProcessUsage u;
  rusage ru{};
  if (getrusage(RUSAGE_SELF, &ru) == 0)
    u.cpu_s = static_cast<double>(ru.ru_utime.tv_sec + ru.ru_stime.tv_sec) +
              1e-6 * static_cast<double>(ru.ru_utime.tv_usec + ru.ru_stime.tv_usec);
  if (std::FILE* f = std::fopen("/proc/self/statm", "r")) {
    unsigned long size = 0, resident = 0;
    if (std::fscanf(f, "%lu %lu", &size, &resident) == 2)
      u.rss_bytes = static_cast<double>(resident) * static_cast<double>(sysconf(_SC_PAGESIZE));
    std::fclose(f);
  }
  return u;
}

std::string default_service_name() {
  char host[256] = {0};
  if (gethostname(host, sizeof host - 1) != 0) host[0] = 0;
  return std::string("liftmpc-service@") + (host[0] ? host : "localhost") + ":" + std::to_string(getpid());
}

ServiceDiagnostics make_diagnostics(const std::vector<OcpStatistics>& now, const std::vector<OcpStatistics>* previous,
                                    double interval_s) {
  ServiceDiagnostics d;
  d.period_s = interval_s;
  d.ocp_count = static_cast<int32_t>(now.size());
  d.ocps.reserve(now.size());
  for (const OcpStatistics& o : now) {
    OcpDiagnostics x;
    x.ocp = o.ocp_id;
    x.model = o.model;
    x.samples = o.samples;
    x.errors = o.errors;
    x.overloads = o.overloads;
    if (previous && interval_s > 0) {
      const auto it = std::find_if(previous->begin(), previous->end(),
                                   [&](const OcpStatistics& p) { return p.ocp_id == o.ocp_id; });
      const uint64_t before = it == previous->end() ? 0 : it->samples + it->errors;
      const uint64_t answered = o.samples + o.errors;
      // A replaced OCP starts its counters again: count from zero then.
      x.rate_hz = static_cast<double>(answered >= before ? answered - before : answered) / interval_s;
    }
    x.feedback_p50_us = o.median_feedback_us;
    x.feedback_p99_us = o.p99_feedback_us;
    x.preparation_p50_us = o.median_preparation_us;
    x.preparation_p99_us = o.p99_preparation_us;
    x.roundtrip_p50_us = o.median_roundtrip_us;
    x.roundtrip_p99_us = o.p99_roundtrip_us;
    x.queue_depth = static_cast<int32_t>(std::min<uint64_t>(o.queue_depth, 0x7fffffff));
    x.step_cpu_us = o.step_cpu_us;
    x.sample_period = o.sample_period;
    d.samples += o.samples;
    d.errors += o.errors;
    d.ocps.push_back(std::move(x));
  }
  std::sort(d.ocps.begin(), d.ocps.end(), [](const OcpDiagnostics& a, const OcpDiagnostics& b) { return a.ocp < b.ocp; });
  return d;
}

void apply_load(ServiceDiagnostics& d, const LoadState& s) {
  d.capacity_workers = s.capacity_workers;
  d.demand_workers = s.measured ? s.load.demand_workers : 0;
  d.overloaded = s.measured && s.overloaded ? 1 : 0;
  for (OcpDiagnostics& o : d.ocps) {
    o.demand_workers = 0;
    o.overloaded = 0;
    if (!s.measured) continue;
    for (const OcpLoad& l : s.load.ocps)
      if (l.ocp_id == o.ocp) {
        o.demand_workers = l.demand_workers;
        o.overloaded = l.overloads > 0 ? 1 : 0;
        break;
      }
  }
}

DiagnosticsPublisher::DiagnosticsPublisher(double period_s, std::string service_name, Sources sources)
    : period_s_(period_s), name_(std::move(service_name)), sources_(std::move(sources)) {
  thread_ = std::thread([this] { run(); });
}

DiagnosticsPublisher::~DiagnosticsPublisher() { stop(); }

void DiagnosticsPublisher::stop() {
  {
    std::lock_guard<std::mutex> l(m_);
    stopping_ = true;
  }
  cv_.notify_all();
  if (thread_.joinable()) thread_.join();
}

void DiagnosticsPublisher::run() {
  using clock = std::chrono::steady_clock;
  std::vector<OcpStatistics> previous;
  bool have_previous = false;
  ProcessUsage usage_before = read_process_usage();
  auto t_before = clock::now();
  const auto period = std::chrono::duration_cast<clock::duration>(std::chrono::duration<double>(period_s_));
  auto next = t_before;  // the first sample at once
  std::unique_lock<std::mutex> l(m_);
  while (!stopping_) {
    if (cv_.wait_until(l, next, [&] { return stopping_; })) break;
    l.unlock();
    try {
      const auto t = clock::now();
      const double interval = std::chrono::duration<double>(t - t_before).count();
      std::vector<OcpStatistics> now = sources_.statistics();
      ServiceDiagnostics d = make_diagnostics(now, have_previous ? &previous : nullptr, interval);
      const ProcessUsage usage = read_process_usage();
      d.service_name = name_;
      d.stamp_ns = std::chrono::duration_cast<std::chrono::nanoseconds>(
                       std::chrono::system_clock::now().time_since_epoch()).count();
      d.cpu_percent = interval > 0 ? 100.0 * (usage.cpu_s - usage_before.cpu_s) / interval : 0;
      d.rss_mb = usage.rss_bytes / 1048576.0;
      if (sources_.service_fields) sources_.service_fields(d);
      sources_.publish(d);
      previous = std::move(now);
      have_previous = true;
      usage_before = usage;
      t_before = t;
    } catch (...) {
      // A failed sample is skipped; the next period tries again.
    }
    next += period;
    const auto now = clock::now();
    if (next < now) next = now + period;  // fell behind (suspended): no burst
    l.lock();
  }
}

}  // namespace liftmpc::service
