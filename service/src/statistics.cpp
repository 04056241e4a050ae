#include "statistics.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <sstream>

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

LoadEstimate estimate_load(const std::vector<OcpStatistics>& now, const std::vector<OcpStatistics>* previous,
                           double interval_s) {
  LoadEstimate e;
  if (!(interval_s > 0)) return e;
  for (const auto& o : now) {
    const OcpStatistics* before = nullptr;
    if (previous) {
      for (const auto& p : *previous)
        if (p.ocp_id == o.ocp_id) before = &p;
    }
    const uint64_t answered = o.samples + o.errors;
    const uint64_t answered_before = before ? before->samples + before->errors : 0;
    const uint64_t d = answered >= answered_before ? answered - answered_before : answered;
    const uint64_t over_before = before ? before->overloads : 0;
    e.answered += d;
    e.overloads += o.overloads >= over_before ? o.overloads - over_before : o.overloads;
    e.demand_workers += static_cast<double>(d) / interval_s * (o.median_feedback_us + o.median_preparation_us) * 1e-6;
  }
  return e;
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
    // need more than the workers have (answers become NOT_READY).
    char buf[128];
    std::snprintf(buf, sizeof buf, ", solver load %.2f of %d workers, demand %.2f workers",
                  busy_delta * 1e-6 / interval_s, workers, estimate_load(now, previous, interval_s).demand_workers);
    s << buf;
  }
  return s.str();
}

}  // namespace liftmpc::service
