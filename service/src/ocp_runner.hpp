// One accepted OCP of liftmpc-service: its solver, its pending estimates, the
// buffers its feedback writes into, its statistics, its memory lease.
//
// Life of an estimate (offer()):
//   1. sizes/finiteness are checked against the OCP (validate_estimate): an
//      invalid estimate is answered INVALID_INPUT at once, never queued;
//   2. the caller allows it (the listener is not behind, the workers are not
//      saturated: service.cpp), the OCP is idle, nothing is queued and its
//      last feedback took less than inline_limit_us: the feedback runs in the
//      caller's thread (the DDS listener), the solution is published, and
//      offer() returns true (the caller schedules the runner so that a worker
//      prepares the next sample);
//   3. otherwise it is queued (bounded ring, preallocated). A full queue is
//      answered OVERLOADED at once; an estimate that waited longer than
//      max_wait_us is answered OVERLOADED ("the service is overloaded") by
//      expire() (the service's deadline thread calls it every few ms, so the
//      answer does not wait for a worker) or by the worker that reaches it
//      first. offer() returns true when the runner must be scheduled (it was
//      idle).
// Every estimate offered gets exactly one answer through the SolutionSink.
// Answers: a solver status other than SUCCESS / MAX_ITERATIONS carries no
// trajectory (u0, U, X empty: carries_trajectory()), so nobody can apply a
// stale control by ignoring the status.
//
// Threading: `busy` (under m_) marks the thread that owns the solver and the
// work buffers (est_, sol_): the listener for an inline feedback, else the
// worker running run(). run() is one turn (one solved estimate and its
// preparation); the runner stays busy between turns while work is queued. A preparation
// that throws marks the OCP FAILED (status published; later estimates answered
// NOT_READY). No allocation in offer()/run() after construction in steady state.
#pragma once

#include <atomic>
#include <cstdint>
#include <memory>
#include <mutex>
#include <string>
#include <vector>

#include "liftmpc/ocp_solver.hpp"
#include "liftmpc/types.hpp"
#include "memory_budget.hpp"
#include "statistics.hpp"
#include "worker_pool.hpp"

namespace liftmpc::service {

/// Where the answers of the runners go (the DDS endpoints; a fake in tests).
/// All members may be called from several threads at once.
class SolutionSink {
 public:
  virtual ~SolutionSink() = default;
  virtual void publish_solution(const RtiSolution& s) = 0;
  /// The same answer as publish_solution(s); the sink may borrow s's buffers
  /// for the duration of the call (the DDS endpoints swap the trajectories into
  /// their wire sample instead of copying them): s is unchanged when it returns.
  /// The runners' hot path calls this one.
  virtual void publish_solution_in_place(RtiSolution& s) { publish_solution(s); }
  /// An error answer (no trajectory).
  virtual void publish_error(const std::string& ocp_id, uint64_t sequence, int64_t stamp_ns, SolveStatus status,
                             const std::string& message) = 0;
  /// The OCP failed (status FAILED with the reason).
  virtual void publish_failure(const std::string& ocp_id, const std::string& why, const OcpDimensions& dims) = 0;
  virtual void log(const std::string& line) = 0;
};

/// True for the statuses whose solution carries u0/U/X (SUCCESS and SQP's
/// MAX_ITERATIONS); every other status is answered with empty vectors.
bool carries_trajectory(SolveStatus s);

struct RunnerOptions {
  std::size_t queue_capacity = 64;     ///< pending estimates per OCP
  double inline_limit_us = 250;        ///< inline feedback when the last one took less; 0 = never
  double max_wait_us = 2e6;            ///< queued longer: OVERLOADED; <= 0 = no limit
};

class OcpRunner : public Task, public std::enable_shared_from_this<OcpRunner> {
 public:
  OcpRunner(std::unique_ptr<OcpSolver> solver, const RunnerOptions& options, SolutionSink& sink,
            std::unique_ptr<MemoryBudget::Lease> lease = nullptr);
  ~OcpRunner() override;

  const std::string& id() const { return id_; }
  const std::string& model() const { return model_; }
  const OcpDimensions& dims() const { return dims_; }
  bool sqp() const { return sqp_; }
  double lease_bytes() const { return lease_ ? lease_->bytes() : 0; }
  /// The admission's prediction (docs/dds.md, "Admission"): the CPU time of one
  /// RTI step measured at set-up (0 = not measured) and the definition's
  /// sample_period. Set before the runner is shared (the set-up thread).
  void set_prediction(double step_cpu_us, double sample_period) {
    step_cpu_us_ = step_cpu_us;
    sample_period_ = sample_period;
  }
  double step_cpu_us() const { return step_cpu_us_; }
  /// "machine code" or "interpreter" for a carried model (how its tapes run),
  /// "" for a compiled model.
  const std::string& model_code() const { return model_code_; }
  /// Where the answers go from now on (a hot standby answers into the
  /// standby stream, docs/scale-out.md); any thread.
  void set_sink(SolutionSink& sink) { sink_.store(&sink, std::memory_order_release); }

  /// See the header comment. `now_us`: the caller's clock (steady, us).
  /// Returns true when the caller must schedule this runner on the pool.
  bool offer(const StateEstimate& est, double now_us, bool allow_inline = true);
  /// Answers OVERLOADED every queued estimate that arrived before
  /// `now_us - max_wait_us` (none when max_wait_us <= 0); any thread but the
  /// DDS listener (it writes). Returns how many.
  std::size_t expire(double now_us) noexcept;
  /// Worker: one turn: the pending preparation, then queued estimates until
  /// one was solved (expired ones answered OVERLOADED on the way) and its
  /// preparation ran. Returns true when estimates are still queued (the pool
  /// reschedules it behind the other OCPs: round robin, so one OCP that
  /// cannot keep up does not hold a worker while others wait), false when idle.
  bool run() noexcept override;

  OcpStatistics statistics() const;
  /// When the first SUCCESS answer of this runner was published (steady clock,
  /// us, as the service's now_us); 0 before. Any thread.
  double first_success_us() const { return first_success_us_.load(std::memory_order_relaxed); }
  /// Elements a valid estimate of this OCP can hold at most (x0 + per-stage
  /// references + terminal reference + per-stage parameters).
  std::size_t max_estimate_values() const;

 private:
  struct Pending {
    StateEstimate est;
    double arrival_us = 0;
  };
  void feedback(bool in_listener);  // owner only; publishes; never throws
  void prepare();                   // owner only; never throws
  void fail(const std::string& why);
  void answer_overload(uint64_t sequence, int64_t stamp_ns, double waited_us) noexcept;
  void reserve(StateEstimate& s) const;

  const std::string id_, model_;
  const std::string model_code_;
  const OcpDimensions dims_;
  double step_cpu_us_ = 0, sample_period_ = 0;
  const bool sqp_;
  const RunnerOptions opts_;
  std::atomic<SolutionSink*> sink_;
  SolutionSink* sink() const { return sink_.load(std::memory_order_acquire); }
  std::unique_ptr<OcpSolver> solver_;
  std::unique_ptr<MemoryBudget::Lease> lease_;

  mutable std::mutex m_;  // statistics() reads the queue depth
  bool busy_ = false;
  bool need_prepare_ = false;
  bool failed_ = false;
  std::string failure_;
  std::vector<Pending> ring_;
  std::size_t head_ = 0, count_ = 0;
  std::atomic<double> last_feedback_us_{0};
  std::atomic<double> first_success_us_{0};

  // Owned by the busy thread.
  double est_arrival_us_ = 0;  // when est_ reached the service (round-trip statistics)
  // The CPU of the last inline feedback (-1: none since the last preparation).
  // The preparation writes what the next feedback reads (the condensed QP and
  // the expansion matrices, ~0.3 MB for a delta robot at N = 20); run on another
  // core, the listener's next feedback read it from that core's cache: 2x the
  // feedback time (in-process, pinned threads: 45-76 us against 18-34 us on one
  // CPU; docs/dds.md "Benchmark"). The worker that prepares moves to this CPU
  // first: the listener thread wakes on its previous CPU when that one is idle.
  int inline_cpu_ = -1;
  StateEstimate est_;
  RtiSolution sol_;

  OcpStatsRecorder stats_;
};

}  // namespace liftmpc::service
