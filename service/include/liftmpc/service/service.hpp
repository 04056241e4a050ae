// liftmpc-service core: serves any number of OCPs over the liftmpc DDS topics
// (docs/dds.md). The executable liftmpc-service is a thin command line around it.
//
// Behaviour
// - Each definition (topic liftmpc/ocp/definition) is validated, checked
//   against the memory budget and set up by OcpSolver::create on the set-up
//   thread (never on a solving worker: a slow set-up delays no running OCP);
//   the status (ACCEPTED with the dimensions, or REJECTED with "field: reason"
//   lines, "memory budget: ..." when it does not fit) is always published.
//   Re-publishing an id replaces that OCP once the new definition is accepted;
//   a rejected redefinition leaves the previously accepted OCP running (its
//   REJECTED status says so). A removal (topic liftmpc/ocp/removal, or
//   disposing the definition instance) frees the OCP and publishes REMOVED;
//   the service then keeps nothing of that id.
// - Every estimate gets exactly one answer: the solution, or an error solution
//   (UNKNOWN_OCP / INVALID_INPUT / NOT_READY / OVERLOADED with a message) whose
//   u0, U and X are EMPTY (only SUCCESS and SQP's MAX_ITERATIONS carry a
//   trajectory). Overload is answered: an estimate that finds its OCP's queue
//   full, or that waited longer than max_wait_ms, is answered OVERLOADED, the
//   latter by a deadline thread within about max_wait_ms + max_wait_ms / 10
//   (at most + 50 ms), whatever the workers do (docs/dds.md, "Overload").
// - Admission (docs/dds.md, "Admission"): every second the service measures
//   the workers its OCPs need at the rates they are fed (rate x median
//   feedback + preparation) against the workers that can run at once; while
//   that demand is above the capacity, or estimates were answered OVERLOADED
//   in the last second, a definition of a new id is REJECTED naming the load
//   (AdmissionMode::REJECT, the default), accepted with a warning (WARN) or
//   accepted (OFF). The diagnostics carry the demand, the capacity and the
//   overload flags; a log warning says when the service is overloaded.
// - Nothing escapes: exceptions are caught at every DDS callback and thread
//   boundary, logged and answered (error solution or FAILED status); no
//   sample of any content or size can terminate the service (the type
//   support of liftmpc/dds/safe_type_support.hpp; larger samples than the
//   topic's maximum are dropped before allocation).
//
// Parts (service/src/, each file says what it holds):
//   dds_endpoints  the participant, readers/writers, wire conversion (the only
//                  Fast DDS code); delivers samples to the core's Inbox;
//   ocp_table      id -> running OCP, generations ("latest wins"), rejections;
//   ocp_runner     one OCP: solver, estimate queue, inline/worker feedback;
//   worker_pool    solving workers + the set-up thread;
//   memory_budget  leases of estimated solver memory;
//   statistics     per-OCP counters, windows, the stats lines;
//   diagnostics    the liftmpc/diagnostics samples (process CPU / memory, per-OCP
//                  rates and percentiles) on their own thread;
//   service.cpp    the core composing them (definition/removal/estimate flow).
//
// Threading
// - One OcpSolver per OCP, used by one thread at a time (OcpRunner's busy flag).
// - Hot path: the Fast DDS listener thread that receives an estimate runs the
//   feedback itself when the OCP is idle and its previous feedback took less
//   than inline_feedback_limit_us, unless the listener is behind or every
//   worker is busy; preparation goes to a worker. Otherwise the estimate is
//   queued on the OCP and a worker runs feedback + prepare, one estimate per
//   OCP per turn (round robin over the OCPs with work).
// - Hot-path buffers are allocated when an OCP is set up; feedback/prepare/
//   publish do not allocate in steady state (beyond Fast DDS internals).
// Thread safety: create()/destructor from one thread; the rest from any.
#pragma once

#include <cstdint>
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "liftmpc/dds/participant_options.hpp"  // no Fast DDS types

namespace liftmpc::service {

/// What a definition of a new id gets while the service is overloaded
/// (docs/dds.md, "Admission").
enum class AdmissionMode { OFF, WARN, REJECT };
/// "off", "warn", "reject".
const char* to_string(AdmissionMode m);
/// false for anything but those three names.
bool parse_admission(const std::string& s, AdmissionMode* m);

struct ServiceOptions {
  dds::ParticipantOptions participant;  ///< domain, transport, XML profile, depth
  int threads = 0;                      ///< worker threads; 0 = max(2, hardware threads)
  double inline_feedback_limit_us = 250;  ///< feedback runs in the listener below this; 0 = never
  int queue_capacity = 64;              ///< pending estimates per OCP; beyond: OVERLOADED answers
  int worker_nice = 5;                  ///< nice value added to the worker threads (0 = unchanged)
  /// Queued estimates older than this are answered OVERLOADED; <= 0 = no limit.
  double max_wait_ms = 2000;
  /// A definition of a new id while the measured load exceeds the capacity:
  /// REJECTED (REJECT), accepted with a warning (WARN), accepted (OFF). The same for
  /// a new id that declares a sample_period whose predicted load (its step measured
  /// at set-up / its period) does not fit next to the OCPs running.
  AdmissionMode admission = AdmissionMode::REJECT;
  /// Carried models' tapes as machine code (ExpressionLimits::native_code); false =
  /// the interpreter (docs/models.md). Compiled models are not affected.
  bool native_code = true;
  /// The DDS writer instances (solution, status) of an id without an OCP are
  /// unregistered this long after its REMOVED status, a REJECTED status after
  /// which no OCP of the id runs, or an UNKNOWN_OCP answer
  /// (Fast DDS keeps per-instance state until then; docs/dds.md "Removed ids").
  double retire_after_ms = 10000;
  /// Ids (DDS instances) each of the service's readers (estimate, definition,
  /// removal) keeps at once for live remote writers; 0 = unlimited. Fast DDS
  /// holds ~0.3 KB per id and reader while a writer keeps the id registered;
  /// at the limit, samples of new ids are dropped (logged) until writers
  /// unregister ids or leave (docs/dds.md "Removed ids").
  int max_ids = 4096;
  /// Total estimated solver memory of all OCPs (bytes); < 0 = default_memory_budget()
  /// (half the machine's or cgroup's memory); 0 = unlimited.
  double memory_budget_bytes = -1;
  /// Seconds between ServiceDiagnostics samples on liftmpc/diagnostics (0 = none).
  double diagnostics_period_s = 1.0;
  /// The key of this service's diagnostics; empty = "liftmpc-service@HOST:PID".
  std::string service_name;
  /// This service's name in its group (docs/scale-out.md): every service of a
  /// domain joins the group; names must be unique. Empty = "<host>-<pid>".
  std::string name;
  /// Liveliness lease of the group announcement (ms): a killed service's OCPs
  /// are taken over this long after its last assertion.
  double group_lease_ms = 1000;
  /// Liveliness lease (MANUAL_BY_TOPIC) of the EXCLUSIVE solution writers:
  /// readers with EXCLUSIVE ownership (liftmpc::client) switch to a hot
  /// standby's answers this long after the primary's last assertion; they
  /// must request a lease at least this long (docs/scale-out.md).
  double solution_lease_ms = 20;
  /// The most OCPs this service serves as primary (0 = no limit), announced to
  /// the group: a definition goes to the best-scoring service with capacity
  /// left (docs/scale-out.md, "Capacity").
  int capacity = 0;
  /// After start, the service only listens this long (ms) before it serves,
  /// so that it knows the group first (no OCP served twice at start).
  double group_settle_ms = 500;
  /// Log sink, one line per call (no trailing newline). Empty = std::cerr.
  /// Called from any thread (serialize inside if needed).
  std::function<void(const std::string&)> log;
};

struct OcpStatistics {
  std::string ocp_id;
  std::string model;
  uint64_t samples = 0;          ///< estimates answered with a solver solution
  uint64_t errors = 0;           ///< estimates answered with an error status
  uint64_t overloads = 0;        ///< of the errors: OVERLOADED (the OCP could not keep up)
  double busy_us = 0;            ///< total solver time (feedback + preparation)
  uint64_t inline_feedbacks = 0; ///< of the samples: feedbacks run in the listener thread
  double median_feedback_us = 0; ///< over the last 1024 samples
  double median_preparation_us = 0;
  double max_feedback_us = 0;    ///< over the last 1024 samples
  double p99_feedback_us = 0;    ///< 99th percentile over the last 1024 samples (nearest rank)
  double p99_preparation_us = 0;
  /// Estimate received by the service -> its solution written (queue wait +
  /// feedback + publish), median and 99th percentile over the last 1024 samples.
  double median_roundtrip_us = 0;
  double p99_roundtrip_us = 0;
  uint64_t queue_depth = 0;      ///< estimates waiting for this OCP now
  /// CPU time of one RTI step (preparation + feedback) measured at set-up (the
  /// admission's prediction; 0 = not measured) and the definition's sample_period
  /// (0 = not declared): docs/dds.md, "Admission".
  double step_cpu_us = 0;
  double sample_period = 0;
};

class Service {
 public:
  /// Creates the participant and the endpoints and starts the workers.
  /// nullptr + *error on failure.
  static std::unique_ptr<Service> create(const ServiceOptions& options, std::string* error);
  /// Stops: detaches the listeners, finishes the job in progress, joins the workers.
  ~Service();
  Service(const Service&) = delete;
  Service& operator=(const Service&) = delete;

  std::vector<OcpStatistics> statistics() const;
  /// One line per OCP: "stats ocp 'robot' (delta_robot): samples 1200 (+100), errors 0, ..."
  /// plus a summary line; `previous` (may be null) gives the +deltas, and with
  /// `interval_s` > 0 (the time since `previous`) the solver load per worker.
  std::string statistics_report(const std::vector<OcpStatistics>* previous = nullptr, double interval_s = 0) const;
  /// The memory budget (bytes; 0 = unlimited) and what the OCPs hold of it.
  double memory_budget() const;
  double memory_used() const;
  std::size_t ocp_count() const;
  int threads() const;
  std::string describe() const;  ///< participant description + threads
  const std::string& name() const;  ///< this service's group name
  /// The live services of the group (sorted names, this one included).
  std::vector<std::string> group_members() const;

  struct Impl;

 private:
  explicit Service(std::unique_ptr<Impl> impl);
  std::unique_ptr<Impl> impl_;
};

}  // namespace liftmpc::service
