// The diagnostics of liftmpc-service (topic liftmpc/diagnostics, docs/observability.md):
// one ServiceDiagnostics sample per --diagnostics-period with the process's CPU and
// memory, the OCP count and, per OCP, its rate, feedback / preparation / round-trip
// p50 and p99, errors and queue depth.
//
// make_diagnostics() is a pure function of two statistics snapshots (unit-tested);
// DiagnosticsPublisher runs it on its own thread (never on a solving worker or a
// DDS listener) and hands the sample to a publish function.
// Thread safety: DiagnosticsPublisher's constructor starts the thread, its
// destructor (or stop()) joins it; the callbacks run on that thread only.
#pragma once

#include <condition_variable>
#include <functional>
#include <mutex>
#include <string>
#include <thread>
#include <vector>

#include "liftmpc/service/service.hpp"
#include "liftmpc/types.hpp"
#include "statistics.hpp"

namespace liftmpc::service {

/// CPU time (user + system, all threads) and resident memory of this process.
struct ProcessUsage {
  double cpu_s = 0;
  double rss_bytes = 0;
};
ProcessUsage read_process_usage();

/// "liftmpc-service@HOST:PID".
std::string default_service_name();

/// The sample for the statistics `now`; `previous` (may be null: no rates) is the
/// snapshot `interval_s` seconds earlier. The service-wide fields other than
/// ocp_count / samples / errors / period_s are left for the caller.
ServiceDiagnostics make_diagnostics(const std::vector<OcpStatistics>& now, const std::vector<OcpStatistics>* previous,
                                    double interval_s);

/// The load fields of `d` from the latest measurement (docs/dds.md,
/// "Admission"): demand_workers, capacity_workers, overloaded, and per OCP
/// (matched by id) demand_workers and overloaded; OCPs the measurement does
/// not know (set up since) get 0. Before the first measurement: the capacity only.
void apply_load(ServiceDiagnostics& d, const LoadState& s);

class DiagnosticsPublisher {
 public:
  struct Sources {
    std::function<std::vector<OcpStatistics>()> statistics;
    /// Fills the service-wide fields the publisher does not know (budget, threads).
    std::function<void(ServiceDiagnostics&)> service_fields;
    std::function<void(const ServiceDiagnostics&)> publish;
  };
  /// Publishes a first sample at once, then every `period_s` seconds (> 0).
  DiagnosticsPublisher(double period_s, std::string service_name, Sources sources);
  ~DiagnosticsPublisher();
  DiagnosticsPublisher(const DiagnosticsPublisher&) = delete;
  DiagnosticsPublisher& operator=(const DiagnosticsPublisher&) = delete;
  void stop();

 private:
  void run();
  const double period_s_;
  const std::string name_;
  Sources sources_;
  std::mutex m_;
  std::condition_variable cv_;
  bool stopping_ = false;
  std::thread thread_;
};

}  // namespace liftmpc::service
