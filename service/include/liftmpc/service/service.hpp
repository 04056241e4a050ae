// liftmpc-service core: serves any number of OCPs over the liftmpc DDS topics
// (docs/dds.md). The executable liftmpc-service is a thin command line around it.
//
// Behaviour
// - Each definition (topic liftmpc/ocp/definition) is validated and set up by
//   OcpSolver::create on a worker thread; the status (ACCEPTED with the
//   dimensions, or REJECTED with "field: reason" lines) is always published.
//   Re-publishing an id replaces that OCP once the new definition is accepted;
//   a rejected redefinition leaves the previously accepted OCP running (its
//   REJECTED status says so). A removal (topic liftmpc/ocp/removal, or disposing
//   the definition instance) frees the OCP and publishes REMOVED.
// - Each estimate runs feedback() and publishes the solution at once, then
//   prepare() for the next sample. Estimates for unknown or rejected OCPs,
//   with wrong sizes or non-finite values get an error solution
//   (UNKNOWN_OCP / INVALID_INPUT / NOT_READY with a message).
// - Nothing escapes: exceptions are caught at every DDS callback and worker
//   boundary, logged and answered (error solution or FAILED status).
//
// Threading
// - One OcpSolver per OCP, used by one thread at a time (per-OCP `busy` flag:
//   the thread that sets it owns the solver and the OCP's work buffers).
// - Hot path: the Fast DDS listener thread that receives an estimate runs the
//   feedback itself when the OCP is idle (no preparation running, nothing
//   queued) and its previous feedback took less than inline_feedback_limit_us;
//   it publishes the solution and hands prepare() to the worker pool. Otherwise
//   the estimate is queued on the OCP (bounded, preallocated) and a worker runs
//   feedback + prepare. A slow OCP therefore only occupies one worker; the
//   listener thread never waits for a preparation.
// - Definitions and removals: set-up runs on the workers (latest wins per id,
//   by a generation counter); installing replaces the map entry atomically.
// - Hot-path buffers (messages, estimates, solutions, queues) are allocated
//   when an OCP is set up; feedback/prepare/publish do not allocate in steady
//   state (beyond what Fast DDS does internally).
// Thread safety: create()/destructor from one thread; statistics() from any.
#pragma once

#include <cstdint>
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "liftmpc/dds/participant.hpp"

namespace liftmpc::service {

struct ServiceOptions {
  dds::ParticipantOptions participant;  ///< domain, transport, XML profile, depth
  int threads = 0;                      ///< worker threads; 0 = max(2, hardware threads)
  double inline_feedback_limit_us = 250;  ///< feedback runs in the listener below this; 0 = never
  int queue_capacity = 64;              ///< pending estimates per OCP; beyond: NOT_READY answers
  int worker_nice = 5;                  ///< nice value added to the worker threads (0 = unchanged)
  /// Log sink, one line per call (no trailing newline). Empty = std::cerr.
  std::function<void(const std::string&)> log;
};

struct OcpStatistics {
  std::string ocp_id;
  std::string model;
  uint64_t samples = 0;          ///< estimates answered with a solver solution
  uint64_t errors = 0;           ///< estimates answered with an error status
  uint64_t inline_feedbacks = 0; ///< of the samples: feedbacks run in the listener thread
  double median_feedback_us = 0; ///< over the last 1024 samples
  double median_preparation_us = 0;
  double max_feedback_us = 0;    ///< over the last 1024 samples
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
  /// plus a summary line; `previous` (may be null) gives the +deltas.
  std::string statistics_report(const std::vector<OcpStatistics>* previous = nullptr) const;
  std::size_t ocp_count() const;
  int threads() const;
  std::string describe() const;  ///< participant description + threads

  struct Impl;

 private:
  explicit Service(std::unique_ptr<Impl> impl);
  std::unique_ptr<Impl> impl_;
};

}  // namespace liftmpc::service
