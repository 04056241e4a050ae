#include "statistics.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <sstream>
#include <thread>

#include <sched.h>

namespace liftmpc::service {

double median_of(std::vector<double> v) {
  if (v.empty()) return 0;
  std::sort(v.begin(), v.end());
  const std::size_t n = v.size();
  return n % 2 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]);
}

double percentile_of(std::vector<double>& v, double q) {
  if (v.empty()) return 0;
  const double n = static_cast<double>(v.size());
  std::size_t rank = static_cast<std::size_t>(std::ceil(q * n));  // 1-based
  rank = std::clamp<std::size_t>(rank, 1, v.size());
  std::nth_element(v.begin(), v.begin() + static_cast<std::ptrdiff_t>(rank - 1), v.end());
  return v[rank - 1];
}

RollingWindow::RollingWindow(std::size_t capacity) : capacity_(std::max<std::size_t>(1, capacity)) {
  values_.reserve(capacity_);
}

void RollingWindow::add(double v) {
  if (values_.size() < capacity_) {
    values_.push_back(v);  // within the reserved capacity
    return;
  }
  values_[pos_] = v;
  pos_ = (pos_ + 1) % capacity_;
}

OcpStatsRecorder::OcpStatsRecorder() = default;

void OcpStatsRecorder::solution(double feedback_us, bool in_listener, double roundtrip_us) {
  std::lock_guard<std::mutex> l(m_);
  ++samples_;
  if (in_listener) ++inline_;
  busy_us_ += feedback_us;
  feedback_.add(feedback_us);
  roundtrip_.add(roundtrip_us);
}

void OcpStatsRecorder::error() {
  std::lock_guard<std::mutex> l(m_);
  ++errors_;
}

void OcpStatsRecorder::overload() {
  std::lock_guard<std::mutex> l(m_);
  ++errors_;
  ++overloads_;
}

void OcpStatsRecorder::preparation(double us) {
  std::lock_guard<std::mutex> l(m_);
  busy_us_ += us;
  preparation_.add(us);
}

OcpStatistics OcpStatsRecorder::snapshot() const {
  OcpStatistics s;
  std::vector<double> fb, prep, rt;
  {
    std::lock_guard<std::mutex> l(m_);
    s.samples = samples_;
    s.errors = errors_;
    s.overloads = overloads_;
    s.inline_feedbacks = inline_;
    s.busy_us = busy_us_;
    fb = feedback_.values();
    prep = preparation_.values();
    rt = roundtrip_.values();
  }
  s.max_feedback_us = fb.empty() ? 0 : *std::max_element(fb.begin(), fb.end());
  s.p99_feedback_us = percentile_of(fb, 0.99);
  s.p99_preparation_us = percentile_of(prep, 0.99);
  s.p99_roundtrip_us = percentile_of(rt, 0.99);
  s.median_feedback_us = median_of(std::move(fb));
  s.median_preparation_us = median_of(std::move(prep));
  s.median_roundtrip_us = median_of(std::move(rt));
  return s;
}

double demand_workers(double rate_hz, double median_feedback_us, double median_preparation_us) {
  return rate_hz * (median_feedback_us + median_preparation_us) * 1e-6;
}

LoadEstimate estimate_load(const std::vector<OcpStatistics>& now, const std::vector<OcpStatistics>* previous,
                           double interval_s) {
  LoadEstimate e;
  if (!(interval_s > 0)) return e;
  e.ocps.reserve(now.size());
  for (const auto& o : now) {
    const OcpStatistics* before = nullptr;
    if (previous) {
      for (const auto& p : *previous)
        if (p.ocp_id == o.ocp_id) before = &p;
    }
    // A replaced OCP starts its counters again: count from zero then.
    const uint64_t answered = o.samples + o.errors;
    const uint64_t answered_before = before ? before->samples + before->errors : 0;
    const uint64_t d = answered >= answered_before ? answered - answered_before : answered;
    const uint64_t over_before = before ? before->overloads : 0;
    OcpLoad l;
    l.ocp_id = o.ocp_id;
    l.rate_hz = static_cast<double>(d) / interval_s;
    l.demand_workers = demand_workers(l.rate_hz, o.median_feedback_us, o.median_preparation_us);
    l.overloads = o.overloads >= over_before ? o.overloads - over_before : o.overloads;
    e.answered += d;
    e.overloads += l.overloads;
    e.demand_workers += l.demand_workers;
    e.ocps.push_back(std::move(l));
  }
  return e;
}

std::string describe_load(const LoadState& s) {
  char buf[400];
  const double cap = s.capacity_workers;
  std::snprintf(buf, sizeof buf,
                "its %zu OCPs need about %.2f workers at the rates they are fed (estimates per second x median "
                "feedback + preparation), this service can run %.*f at once; %llu of %llu estimates in the last "
                "%.1f s were answered OVERLOADED",
                s.load.ocps.size(), s.load.demand_workers, cap == std::floor(cap) ? 0 : 2, cap,
                static_cast<unsigned long long>(s.load.overloads), static_cast<unsigned long long>(s.load.answered),
                s.interval_s);
  return buf;
}

double predicted_workers(double step_cpu_us, double sample_period_s) {
  if (!(step_cpu_us > 0) || !(sample_period_s > 0)) return 0;
  return step_cpu_us * 1e-6 / sample_period_s;
}

double committed_workers(const std::vector<OcpStatistics>& ocps, const LoadState& measured) {
  double sum = 0;
  for (const OcpStatistics& o : ocps) {
    double m = 0;
    if (measured.measured)
      for (const OcpLoad& l : measured.load.ocps)
        if (l.ocp_id == o.ocp_id) m = l.demand_workers;
    sum += std::max(m, predicted_workers(o.step_cpu_us, o.sample_period));
  }
  return sum;
}

namespace {
// "23.1 ms", "850 us", "1.20 s"
std::string duration_text(double us) {
  char b[48];
  if (us >= 1e6)
    std::snprintf(b, sizeof b, "%.2f s", us * 1e-6);
  else if (us >= 1e3)
    std::snprintf(b, sizeof b, "%.*f ms", us >= 1e5 ? 0 : 1, us * 1e-3);
  else
    std::snprintf(b, sizeof b, "%.0f us", us);
  return b;
}
std::string capacity_text(double cap) {
  char b[32];
  std::snprintf(b, sizeof b, "%.*f", cap == std::floor(cap) ? 0 : 2, cap);
  return b;
}
}  // namespace

std::string predicted_admission_problem(const std::string& id, double step_cpu_us, double sample_period_s,
                                        double committed, std::size_t running, double capacity) {
  if (!(step_cpu_us > 0) || !(sample_period_s > 0)) return {};
  const double period_us = sample_period_s * 1e6;
  const std::string step = "its step takes " + duration_text(step_cpu_us) +
                           " (CPU time of one preparation + feedback, measured at set-up), its period is " +
                           duration_text(period_us) + " (sample_period)";
  const char* advice = " (a shorter horizon, a cheaper integrator, a longer sample_period, or another service; "
                       "option --admission; docs/dds.md, \"Admission\")";
  if (step_cpu_us > period_us)
    return "ocp '" + id + "' cannot be served at its rate: " + step + ": one worker cannot keep up" + advice;
  const double mine = predicted_workers(step_cpu_us, sample_period_s);
  if (committed + mine > capacity) {
    char b[320];
    std::snprintf(b, sizeof b,
                  ": %.2f workers; the %zu OCPs running need about %.2f (measured rate x median solver time, or "
                  "their declared period), together %.2f, and this service can run %s at once",
                  mine, running, committed, committed + mine, capacity_text(capacity).c_str());
    return "ocp '" + id + "' does not fit: " + step + b + advice;
  }
  return {};
}

LoadMonitor::LoadMonitor(double capacity_workers) : capacity_(capacity_workers) {
  state_.capacity_workers = capacity_;
}

LoadState LoadMonitor::update(std::vector<OcpStatistics> now, double now_us) {
  std::lock_guard<std::mutex> l(m_);
  if (started_ && now_us > previous_us_) {
    LoadState s;
    s.measured = true;
    s.at_us = now_us;
    s.interval_s = (now_us - previous_us_) * 1e-6;
    s.capacity_workers = capacity_;
    s.load = estimate_load(now, &previous_, s.interval_s);
    s.overloaded = s.load.overloads > 0 || s.load.demand_workers > capacity_;
    state_ = std::move(s);
  }
  started_ = true;
  previous_ = std::move(now);
  previous_us_ = now_us;
  return state_;
}

LoadState LoadMonitor::latest() const {
  std::lock_guard<std::mutex> l(m_);
  return state_;
}

double capacity_workers(int threads) {
  int cpus = 0;
  cpu_set_t set;
  CPU_ZERO(&set);
  if (sched_getaffinity(0, sizeof set, &set) == 0) cpus = CPU_COUNT(&set);
  if (cpus <= 0) cpus = static_cast<int>(std::thread::hardware_concurrency());
  if (cpus <= 0) cpus = threads;
  return static_cast<double>(std::max(1, std::min(threads, cpus)));
}

std::string format_report(const std::vector<OcpStatistics>& now, const std::vector<OcpStatistics>* previous,
                          double interval_s, int workers) {
  std::ostringstream s;
  uint64_t total = 0, total_err = 0, total_over = 0;
  double busy_delta = 0;
  for (const auto& o : now) {
    const OcpStatistics* before = nullptr;
    if (previous) {
      for (const auto& p : *previous)
        if (p.ocp_id == o.ocp_id) before = &p;
    }
    const uint64_t before_samples = before ? before->samples : 0;
    busy_delta += o.busy_us - (before && before->busy_us <= o.busy_us ? before->busy_us : 0);
    total += o.samples;
    total_err += o.errors;
    total_over += o.overloads;
    char buf[512];
    std::snprintf(buf, sizeof buf,
                  "stats ocp '%s' (%s): samples %llu (+%llu), errors %llu (overload %llu), median feedback %.1f us "
                  "(max %.1f), median preparation %.1f us, inline %llu\n",
                  o.ocp_id.c_str(), o.model.c_str(), static_cast<unsigned long long>(o.samples),
                  static_cast<unsigned long long>(o.samples >= before_samples ? o.samples - before_samples : o.samples),
                  static_cast<unsigned long long>(o.errors), static_cast<unsigned long long>(o.overloads),
                  o.median_feedback_us, o.max_feedback_us, o.median_preparation_us,
                  static_cast<unsigned long long>(o.inline_feedbacks));
    s << buf;
  }
  s << "stats: " << now.size() << " OCPs, " << total << " samples, " << total_err << " errors (" << total_over
    << " overload)";
  if (interval_s > 0 && workers > 0) {
    // Solver time per second of wall time and per worker: > 1 means the OCPs
    // need more than the workers have (answers become OVERLOADED).
    char buf[128];
    std::snprintf(buf, sizeof buf, ", solver load %.2f of %d workers, demand %.2f workers",
                  busy_delta * 1e-6 / interval_s, workers, estimate_load(now, previous, interval_s).demand_workers);
    s << buf;
  }
  return s.str();
}

}  // namespace liftmpc::service
