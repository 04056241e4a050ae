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
  /// An estimate answered OVERLOADED because the OCP could not keep up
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

/// Workers one OCP needs at the rate it is fed: estimates per second x (median
/// feedback + median preparation) (docs/dds.md, "Admission").
double demand_workers(double rate_hz, double median_feedback_us, double median_preparation_us);

/// One OCP's measured load over an interval.
struct OcpLoad {
  std::string ocp_id;
  double rate_hz = 0;         ///< estimates answered per second (solutions + errors)
  double demand_workers = 0;  ///< demand_workers(rate_hz, medians)
  uint64_t overloads = 0;     ///< of them answered OVERLOADED in the interval
};

/// The measured load between two snapshots (admission, docs/dds.md "Admission").
struct LoadEstimate {
  /// Workers the OCPs need at the rates they are fed: the sum of the OCPs'
  /// demand_workers. Above the capacity the service cannot keep up.
  double demand_workers = 0;
  uint64_t answered = 0;   ///< estimates answered in the interval (solutions + errors)
  uint64_t overloads = 0;  ///< of them: OVERLOADED because an OCP could not keep up
  std::vector<OcpLoad> ocps;  ///< in the order of `now`
};
/// `previous` may be null (every counter counts from 0); `interval_s` > 0.
LoadEstimate estimate_load(const std::vector<OcpStatistics>& now, const std::vector<OcpStatistics>* previous,
                           double interval_s);

/// The service's load as last measured (LoadMonitor).
struct LoadState {
  bool measured = false;        ///< false until a full interval was measured
  double at_us = 0;             ///< steady clock (us) of the measurement
  double interval_s = 0;        ///< the interval it covers
  double capacity_workers = 0;  ///< workers that can solve at once
  bool overloaded = false;      ///< demand above capacity, or OVERLOADED answers in the interval
  LoadEstimate load;
};
/// "its 12 OCPs need about 4.21 workers at the rates they are fed (estimates
/// per second x median feedback + preparation), this service can run 1 at
/// once; 310 of 600 estimates in the last 1.0 s were answered OVERLOADED".
std::string describe_load(const LoadState& s);

/// The measured load, renewed by update() (the service's deadline thread,
/// every second) and read by the admission (set-up thread), the diagnostics
/// and the log. Thread safety: every member locks.
class LoadMonitor {
 public:
  explicit LoadMonitor(double capacity_workers);
  /// A measurement from the snapshot `now` taken at `now_us` (steady, us)
  /// over the time since the previous call (the first call only starts).
  LoadState update(std::vector<OcpStatistics> now, double now_us);
  LoadState latest() const;
  double capacity() const { return capacity_; }

 private:
  const double capacity_;
  mutable std::mutex m_;
  std::vector<OcpStatistics> previous_;
  double previous_us_ = 0;
  bool started_ = false;
  LoadState state_;
};

/// Workers one OCP is predicted to need: its step's CPU time (measured at set-up)
/// every sample period; 0 when either is unknown (0).
double predicted_workers(double step_cpu_us, double sample_period_s);

/// The workers the running OCPs are committed to: per OCP the larger of its
/// measured demand (`measured`, when it is a measurement) and its prediction
/// (predicted_workers of its step and declared period): an OCP defined but not
/// fed yet counts with what it declared.
double committed_workers(const std::vector<OcpStatistics>& ocps, const LoadState& measured);

/// The admission of a new OCP that declared its sample period (docs/dds.md,
/// "Admission"): "" when its predicted load fits next to `committed` workers of
/// `running` OCPs in `capacity`, else why not, naming the numbers ("ocp 'r': its
/// step takes 23.1 ms (...), its period is 20 ms: ...").
std::string predicted_admission_problem(const std::string& id, double step_cpu_us, double sample_period_s,
                                        double committed, std::size_t running, double capacity);

/// Workers that can run at once: min(threads, CPUs this process may run on).
double capacity_workers(int threads);

/// The stats lines: one per OCP ("stats ocp 'robot' (delta_robot): samples 1200
/// (+100), errors 0, ...") and a summary line with the worker load since
/// `previous` (null: no deltas). `interval_s` is the time since `previous`
/// (0: unknown, no load printed); `workers` the number of worker threads.
std::string format_report(const std::vector<OcpStatistics>& now, const std::vector<OcpStatistics>* previous,
                          double interval_s, int workers);

}  // namespace liftmpc::service
