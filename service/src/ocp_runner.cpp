#include "ocp_runner.hpp"

#include <pthread.h>
#include <sched.h>

#include <chrono>
#include <cstdio>
#include <cmath>
#include <exception>
#include <utility>

#include "hot_path_trace.hpp"
#include "liftmpc/expression/expression_model.hpp"
#include "liftmpc/ocp_validate.hpp"

namespace liftmpc::service {

namespace hot_trace {
thread_local Record* t_current = nullptr;
double steady_us() {
  using namespace std::chrono;
  return duration<double, std::micro>(steady_clock::now().time_since_epoch()).count();
}
}  // namespace hot_trace

namespace {
double now_us() {
  using namespace std::chrono;
  return duration<double, std::micro>(steady_clock::now().time_since_epoch()).count();
}

// Moves the calling thread to CPU `cpu` (when it is another one and the thread
// may run there), then gives it back its allowed set at once: the thread stays
// there unless the scheduler balances it away, it is not pinned.
void move_to_cpu(int cpu) {
  if (cpu < 0 || cpu >= CPU_SETSIZE || sched_getcpu() == cpu) return;
  cpu_set_t allowed, one;
  if (pthread_getaffinity_np(pthread_self(), sizeof allowed, &allowed) != 0 || !CPU_ISSET(cpu, &allowed)) return;
  CPU_ZERO(&one);
  CPU_SET(cpu, &one);
  if (pthread_setaffinity_np(pthread_self(), sizeof one, &one) == 0)
    (void)pthread_setaffinity_np(pthread_self(), sizeof allowed, &allowed);
}
// How a carried model's tapes run: "machine code" (every tape translated),
// "interpreter" (none: --native-code off, or the system refused), or the mix.
std::string model_code_of(const Model& m) {
  const auto* e = dynamic_cast<const ExpressionModel*>(&m);
  if (e == nullptr) return {};
  const auto& p = e->program();
  int tapes = 0, native = 0;
  for (const expr::Tape* t : {&p.residual, &p.outputs, &p.residual_sym.tape, &p.outputs_sym.tape}) {
    if (t->ins.empty()) continue;
    ++tapes;
    native += t->native_entry != nullptr ? 1 : 0;
  }
  if (native == 0) return "interpreter";
  if (native == tapes) return "machine code";
  return "machine code for " + std::to_string(native) + " of " + std::to_string(tapes) + " tapes, interpreter for the rest";
}
}  // namespace

bool carries_trajectory(SolveStatus s) { return s == SolveStatus::SUCCESS || s == SolveStatus::MAX_ITERATIONS; }

OcpRunner::OcpRunner(std::unique_ptr<OcpSolver> solver, const RunnerOptions& options, SolutionSink& sink,
                     std::unique_ptr<MemoryBudget::Lease> lease)
    : id_(solver->definition().id),
      model_(solver->definition().model),
      model_code_(model_code_of(solver->model())),
      dims_(solver->dims()),
      sqp_(solver->definition().options.mode == SolverMode::SQP),
      opts_(options),
      sink_(&sink),
      solver_(std::move(solver)),
      lease_(std::move(lease)) {
  ring_.resize(std::max<std::size_t>(1, opts_.queue_capacity));
  for (auto& p : ring_) reserve(p.est);
  reserve(est_);
  sol_ = solver_->make_solution();  // the solver sizes its own output
}

OcpRunner::~OcpRunner() = default;

void OcpRunner::reserve(StateEstimate& s) const {
  const std::size_t N = static_cast<std::size_t>(dims_.N);
  s.ocp_id.reserve(id_.size());
  s.x0.reserve(static_cast<std::size_t>(dims_.nx));
  s.yref.reserve(N * static_cast<std::size_t>(dims_.ny));
  s.yref_N.reserve(static_cast<std::size_t>(dims_.ny_N));
  s.parameters.reserve((N + 1) * static_cast<std::size_t>(dims_.np));
}

std::size_t OcpRunner::max_estimate_values() const {
  const std::size_t N = static_cast<std::size_t>(dims_.N);
  return static_cast<std::size_t>(dims_.nx) + N * static_cast<std::size_t>(dims_.ny) +
         static_cast<std::size_t>(dims_.ny_N) + (N + 1) * static_cast<std::size_t>(dims_.np);
}

bool OcpRunner::offer(const StateEstimate& in, double arrival_us, bool allow_inline) {
  // 1. Invalid estimates are answered here and never reach the queue.
  {
    const std::vector<ValidationError> errs = validate_estimate(in, dims_);
    if (!errs.empty()) {
      sink()->publish_error(in.ocp_id, in.sequence, in.stamp_ns, SolveStatus::INVALID_INPUT, format_errors(errs));
      stats_.error();
      return false;
    }
  }
  std::unique_lock<std::mutex> l(m_);
  if (failed_) {
    const std::string why = "ocp '" + id_ + "' failed: " + failure_;
    l.unlock();
    sink()->publish_error(in.ocp_id, in.sequence, in.stamp_ns, SolveStatus::NOT_READY, why);
    stats_.error();
    return false;
  }
  // 2. Inline feedback in the caller's thread.
  const bool inline_ok = allow_inline && !sqp_ && opts_.inline_limit_us > 0 &&
                         last_feedback_us_.load(std::memory_order_relaxed) < opts_.inline_limit_us;
  if (!busy_ && count_ == 0 && inline_ok) {
    busy_ = true;
    l.unlock();
    est_ = in;  // capacity reserved: no allocation
    est_arrival_us_ = arrival_us;
    inline_cpu_ = sched_getcpu();
    feedback(true);
    l.lock();
    need_prepare_ = true;  // still busy: the worker the caller schedules prepares
    return true;
  }
  // 3. Queue.
  if (count_ == ring_.size()) {
    l.unlock();
    sink()->publish_error(in.ocp_id, in.sequence, in.stamp_ns, SolveStatus::OVERLOADED,
                        "ocp '" + id_ + "': " + std::to_string(ring_.size()) +
                            " estimates already pending (the service is overloaded: the solver is slower than the "
                            "estimate rate)");
    stats_.overload();
    return false;
  }
  Pending& slot = ring_[(head_ + count_) % ring_.size()];
  slot.est = in;
  slot.arrival_us = arrival_us;
  ++count_;
  if (busy_) return false;
  busy_ = true;
  return true;
}

bool OcpRunner::run() noexcept {
  bool solved = false;  // this turn solved an estimate (its preparation follows)
  for (;;) {
    std::unique_lock<std::mutex> l(m_);
    if (failed_) {  // answer what is queued, then stop
      while (count_ > 0) {
        Pending& q = ring_[head_];
        const uint64_t seq = q.est.sequence;
        const int64_t stamp = q.est.stamp_ns;
        head_ = (head_ + 1) % ring_.size();
        --count_;
        l.unlock();
        try {
          sink()->publish_error(id_, seq, stamp, SolveStatus::NOT_READY, "ocp '" + id_ + "' failed: " + failure_);
        } catch (...) {
        }
        stats_.error();
        l.lock();
      }
      busy_ = false;
      return false;
    }
    if (need_prepare_) {
      need_prepare_ = false;
      l.unlock();
      prepare();
      continue;
    }
    if (count_ > 0 && solved) return true;  // still busy: the pool runs the next turn later
    if (count_ > 0) {
      Pending& q = ring_[head_];
      std::swap(est_, q.est);  // both reserved to this OCP's sizes
      const double waited = now_us() - q.arrival_us;
      est_arrival_us_ = q.arrival_us;
      head_ = (head_ + 1) % ring_.size();
      --count_;
      l.unlock();
      if (opts_.max_wait_us > 0 && waited > opts_.max_wait_us) {
        answer_overload(est_.sequence, est_.stamp_ns, waited);
        continue;  // no feedback: the next estimate (if any) is newer
      }
      feedback(false);
      solved = true;
      l.lock();
      need_prepare_ = true;
      continue;
    }
    busy_ = false;
    return false;
  }
}

void OcpRunner::answer_overload(uint64_t sequence, int64_t stamp_ns, double waited_us) noexcept {
  try {
    char buf[200];
    std::snprintf(buf, sizeof buf, "': waited %.0f ms in the queue (limit %.0f ms): the service is overloaded",
                  waited_us * 1e-3, opts_.max_wait_us * 1e-3);
    sink()->publish_error(id_, sequence, stamp_ns, SolveStatus::OVERLOADED, "ocp '" + id_ + buf);
  } catch (...) {
  }
  stats_.overload();
}

std::size_t OcpRunner::expire(double now) noexcept {
  if (opts_.max_wait_us <= 0) return 0;
  std::size_t n = 0;
  std::unique_lock<std::mutex> l(m_);
  // FIFO: the oldest is at the head; the worker pops the head under m_ too.
  while (count_ > 0 && now - ring_[head_].arrival_us > opts_.max_wait_us) {
    const Pending& q = ring_[head_];
    const uint64_t seq = q.est.sequence;
    const int64_t stamp = q.est.stamp_ns;
    const double waited = now - q.arrival_us;
    head_ = (head_ + 1) % ring_.size();
    --count_;
    l.unlock();
    answer_overload(seq, stamp, waited);
    ++n;
    l.lock();
  }
  return n;
}

void OcpRunner::feedback(bool in_listener) {
  SolveStatus st = SolveStatus::SUCCESS;
  double fb = 0, roundtrip = 0;
  bool answered = false;
  try {
    hot_trace::mark(hot_trace::FEEDBACK_START);
    const double t0 = now_us();
    st = solver_->feedback(est_, sol_);
    fb = now_us() - t0;
    hot_trace::mark(hot_trace::FEEDBACK_END);
    if (!carries_trajectory(st)) {  // keeps the capacity: no allocation
      sol_.u0.clear();
      sol_.U.clear();
      sol_.X.clear();
    }
    answered = true;
    sink()->publish_solution_in_place(sol_);  // no copy of the trajectories
    const double done = now_us();
    roundtrip = done - est_arrival_us_;
    if (st == SolveStatus::SUCCESS && first_success_us_.load(std::memory_order_relaxed) == 0)
      first_success_us_.store(done, std::memory_order_relaxed);
  } catch (const std::exception& ex) {
    if (!answered) {
      st = SolveStatus::NUMERICAL_ERROR;
      try {
        sink()->publish_error(id_, est_.sequence, est_.stamp_ns, st, std::string("internal error in feedback: ") + ex.what());
      } catch (...) {
      }
    }
  } catch (...) {
    if (!answered) {
      st = SolveStatus::NUMERICAL_ERROR;
      try {
        sink()->publish_error(id_, est_.sequence, est_.stamp_ns, st, "internal error in feedback (unknown exception)");
      } catch (...) {
      }
    }
  }
  last_feedback_us_.store(fb, std::memory_order_relaxed);
  if (st == SolveStatus::INVALID_INPUT || st == SolveStatus::NUMERICAL_ERROR)
    stats_.error();
  else
    stats_.solution(fb, in_listener, roundtrip);
}

void OcpRunner::prepare() {
  // After an inline feedback: prepare on the CPU the listener ran it on (see
  // inline_cpu_), not where the worker woke up.
  move_to_cpu(std::exchange(inline_cpu_, -1));
  try {
    const double t0 = now_us();
    solver_->prepare(true);
    stats_.preparation(now_us() - t0);
  } catch (const std::exception& ex) {
    fail(std::string("prepare: ") + ex.what());
  } catch (...) {
    fail("prepare: unknown exception");
  }
}

void OcpRunner::fail(const std::string& why) {
  {
    std::lock_guard<std::mutex> l(m_);
    failed_ = true;
    failure_ = why;
  }
  try {
    sink()->log("FAILED ocp '" + id_ + "': " + why);
    sink()->publish_failure(id_, why, dims_);
  } catch (...) {
  }
}

OcpStatistics OcpRunner::statistics() const {
  OcpStatistics s = stats_.snapshot();
  {
    std::lock_guard<std::mutex> l(m_);
    s.queue_depth = count_;
  }
  s.ocp_id = id_;
  s.model = model_;
  s.step_cpu_us = step_cpu_us_;
  s.sample_period = sample_period_;
  return s;
}

}  // namespace liftmpc::service
