// Per-OCP statistics of liftmpc-service: counters and rolling windows of the
// feedback and preparation times, and the text report of the stats lines.
//
// OcpStatsRecorder is written by the thread that owns the OCP's solver (and by
// the listener for answers it gives itself) and read by statistics() from any
// thread: every member function locks its own mutex (short critical sections,
// no allocation after construction: the windows are reserved up front).
#pragma once

#include <cstddef>
#include <cstdint>
#include <mutex>
#include <string>
#include <vector>

#include "liftmpc/service/service.hpp"

namespace liftmpc::service {

/// Median of the values (0 for none); takes a copy it may reorder.
double median_of(std::vector<double> v);
/// The q-quantile (0 < q <= 1) by nearest rank: the smallest value with at
/// least q of the values at or below it (0 for none). Reorders v.
double percentile_of(std::vector<double>& v, double q);

/// A ring of the last `capacity` values (capacity reserved at construction).
class RollingWindow {
 public:
  explicit RollingWindow(std::size_t capacity);
  void add(double v);
  const std::vector<double>& values() const { return values_; }  ///< unordered
  std::size_t capacity() const { return capacity_; }

 private:
  std::size_t capacity_;
  std::size_t pos_ = 0;
  std::vector<double> values_;
};

class OcpStatsRecorder {
 public:
  static constexpr std::size_t kWindow = 1024;  ///< samples the medians and maxima cover

  OcpStatsRecorder();
  /// An estimate answered with a solver solution (any solver status);
  /// `roundtrip_us`: from its arrival at the service to its solution written.
  void solution(double feedback_us, bool in_listener, double roundtrip_us = 0);
  /// An estimate answered with an error (INVALID_INPUT, NUMERICAL_ERROR, ...).
  void error();
  /// An estimate answered NOT_READY because the OCP could not keep up
  /// (queue full or waited longer than the limit). Also counts as an error.
  void overload();
  void preparation(double us);

  /// Counters and medians; `ocp_id` / `model` are filled by the caller.
  OcpStatistics snapshot() const;

 private:
  mutable std::mutex m_;
  uint64_t samples_ = 0, errors_ = 0, overloads_ = 0, inline_ = 0;
  double busy_us_ = 0;
  RollingWindow feedback_{kWindow}, preparation_{kWindow}, roundtrip_{kWindow};
};

/// The measured load between two snapshots (admission, docs/dds.md "Overload").
struct LoadEstimate {
  /// Workers the OCPs need at the rates they are fed: the sum over the OCPs
  /// of (estimates answered per second) x (median feedback + median
  /// preparation). Above the worker count the service cannot keep up.
  double demand_workers = 0;
  uint64_t answered = 0;   ///< estimates answered in the interval (solutions + errors)
  uint64_t overloads = 0;  ///< of them: NOT_READY because an OCP could not keep up
};
/// `previous` may be null (every counter counts from 0); `interval_s` > 0.
LoadEstimate estimate_load(const std::vector<OcpStatistics>& now, const std::vector<OcpStatistics>* previous,
                           double interval_s);

/// The stats lines: one per OCP ("stats ocp 'robot' (delta_robot): samples 1200
/// (+100), errors 0, ...") and a summary line with the worker load since
/// `previous` (null: no deltas). `interval_s` is the time since `previous`
/// (0: unknown, no load printed); `workers` the number of worker threads.
std::string format_report(const std::vector<OcpStatistics>& now, const std::vector<OcpStatistics>* previous,
                          double interval_s, int workers);

}  // namespace liftmpc::service
