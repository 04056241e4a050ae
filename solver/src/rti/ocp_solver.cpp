// The RTI solver (paper eqs. 2, 4, 11): the phases, in terms of the parts
//   OcpLayout (sizes, constraints), StageCost (least squares), ShootingMemory
//   (iterate, lifted memories, linearization), QpPath (condensed dense or
//   Riccati interior point), PreparationPool (threads), solution_builder.
// This file only sequences them and fills the statistics.
#include "liftmpc/ocp_solver.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <vector>

#include "liftmpc/expression/expression.hpp"
#include "liftmpc/integrator.hpp"
#include "liftmpc/model.hpp"
#include "liftmpc/ocp_validate.hpp"
#include "ocp_layout.hpp"
#include "prep_pool.hpp"
#include "qp_path.hpp"
#include "shooting_memory.hpp"
#include "solution_builder.hpp"
#include "stage_cost.hpp"

namespace liftmpc {

namespace {
using Eigen::MatrixXd;
using Eigen::VectorXd;
using Clock = std::chrono::steady_clock;
double elapsed_us(Clock::time_point t0) {
  return std::chrono::duration<double, std::micro>(Clock::now() - t0).count();
}
}  // namespace

const char* to_string(QpSolverKind k) {
  switch (k) {
    case QpSolverKind::AUTO: return "AUTO";
    case QpSolverKind::DENSE: return "DENSE";
    case QpSolverKind::RICCATI: return "RICCATI";
  }
  return "UNKNOWN";
}


/// Phase timings and the last feedback's numbers.
struct PhaseStats {
  double prep_us = 0, int_us = 0, cond_us = 0;
  double prev_prep_us = 0;  ///< the preparation that preceded the current feedback
  double feedback_us = 0, qp_us = 0, kkt = 0, step_inf = 0;
  int qp_iterations = 0;
};

struct OcpSolver::Impl {
  OcpDefinition def;
  OcpDimensions dims;
  ExecutionOptions exec;
  std::unique_ptr<Model> model;
  rti::OcpLayout layout;
  rti::StageCost cost;
  rti::ShootingMemory shoot;
  std::vector<rti::LinearizationWorker> workers;  ///< one per preparation thread
  std::unique_ptr<rti::PreparationPool> pool;
  std::unique_ptr<rti::QpPath> qp;
  std::vector<int> fail_k;                        ///< per thread: first failing interval (-1 none)
  std::vector<const char*> fail_msg;

  bool prepared = false;
  bool dirty = false;  ///< references/parameters changed since the last preparation
  std::string prep_error;
  double cost_value = 0;
  PhaseStats st;

  bool setup(const OcpDefinition& d_in, const ExecutionOptions& e, std::string* error);
  Integrator& integrator() { return *workers[0].integrator; }
  void prepare(bool shift);
  bool linearize();
  SolveStatus feedback_x0(const double* x0, bool apply);
  void fill(RtiSolution& out) const { rti::fill_trajectory(shoot.X, shoot.U, out); }
};

bool OcpSolver::Impl::setup(const OcpDefinition& d_in, const ExecutionOptions& e, std::string* error) {
  ExpressionLimits limits;
  limits.native_code = e.native_code;
  OcpCheck check = check_ocp(d_in, limits);
  if (!check.ok()) {
    if (error) *error = check.errors.empty() ? "model: could not be created" : format_errors(check.errors);
    return false;
  }
  if (e.threads < 1 || e.threads > 64) {
    if (error) *error = "threads: must be in 1..64 (got " + std::to_string(e.threads) + ")";
    return false;
  }
  def = d_in;
  dims = check.dims;
  exec = e;
  model = std::move(check.model);
  std::string ierr;
  auto integ = Integrator::create(*model, def.integrator, def.Ts, &ierr);
  if (!integ) {
    if (error) *error = ierr;
    return false;
  }
  layout.setup(def, model->nx(), model->nu(), model->np());
  cost.setup(def.cost, *model, def.N);
  shoot.setup(def, layout, *model, *integ, cost);
  const int T = std::min(exec.threads, def.N + 1);
  exec.threads = T;
  workers.reserve(static_cast<std::size_t>(T));
  workers.push_back(shoot.make_worker(*integ, cost));
  for (int t = 1; t < T; ++t) workers.push_back(shoot.make_worker(*integ, cost));
  fail_k.assign(static_cast<std::size_t>(T), -1);
  fail_msg.assign(static_cast<std::size_t>(T), "");
  if (T > 1) pool = std::make_unique<rti::PreparationPool>(T);

  if (exec.qp_solver == QpSolverKind::AUTO)
    exec.qp_solver = def.N >= riccati_crossover_N(layout.nx, layout.nu) ? QpSolverKind::RICCATI : QpSolverKind::DENSE;
  qp = exec.qp_solver == QpSolverKind::RICCATI ? rti::make_riccati_path(layout) : rti::make_condensed_path(layout);
  return true;
}

bool OcpSolver::Impl::linearize() {
  const auto t0 = Clock::now();
  const int T = static_cast<int>(workers.size());
  const int stages = def.N + 1;  // N intervals + the terminal cost
  for (int t = 0; t < T; ++t) fail_k[t] = -1;
  // One item per stage, handed out by the pool as threads come (prep_pool.hpp); each
  // thread keeps its first (smallest) failing interval.
  auto item = [](void* c, int t, int k) {
    Impl& s = *static_cast<Impl*>(c);
    const char* msg = "";
    const int f = s.shoot.linearize(k, k + 1, s.cost, s.workers[t], &msg);
    if (f >= 0 && (s.fail_k[t] < 0 || f < s.fail_k[t])) s.fail_k[t] = f, s.fail_msg[t] = msg;
  };
  if (pool)
    pool->run(stages, item, this);
  else
    fail_k[0] = shoot.linearize(0, stages, cost, workers[0], &fail_msg[0]);
  shoot.end_deferred_lift();  // every interval was lifted (linearize() lifts a failed range's rest too)
  st.int_us = elapsed_us(t0);
  int first = -1;  // the first failing interval over all threads
  for (int t = 0; t < T; ++t)
    if (fail_k[t] >= 0 && (first < 0 || fail_k[t] < fail_k[first])) first = t;
  if (first >= 0) {
    prep_error = std::string("interval ") + std::to_string(fail_k[first]) + ": " + fail_msg[first];
    return false;
  }
  cost_value = shoot.finish_linearization();
  return true;
}

void OcpSolver::Impl::prepare(bool shift) {
  const auto t0 = Clock::now();
  // The lifting update runs inside linearize(), interval by interval (shooting_memory.hpp).
  shoot.shift_and_defer_lift(shift);
  prepared = false;
  if (!shoot.have_trajectory) {
    shoot.apply_deferred_lift(integrator());
    prep_error = "no trajectory yet (x_init empty): preparing at the first estimate";
    st.prep_us = elapsed_us(t0);
    return;
  }
  if (!linearize()) {
    st.prep_us = elapsed_us(t0);
    st.cond_us = 0;
    return;
  }
  const auto tc = Clock::now();
  const char* qerr = "";
  const bool ok = qp->prepare(shoot, &qerr);
  st.cond_us = elapsed_us(tc);
  if (!ok)
    prep_error = qerr;
  else
    prepared = true;
  dirty = false;
  st.prep_us = elapsed_us(t0);
}

SolveStatus OcpSolver::Impl::feedback_x0(const double* x0, bool apply) {
  const auto t0 = Clock::now();
  const rti::QpPathResult r = qp->solve(x0, shoot);
  SolveStatus status = SolveStatus::SUCCESS;
  if (r.status == QpStatus::INFEASIBLE) status = SolveStatus::QP_INFEASIBLE;
  else if (r.status == QpStatus::MAX_ITERATIONS) status = SolveStatus::QP_MAX_ITERATIONS;
  else if (r.status != QpStatus::OPTIMAL) status = SolveStatus::NUMERICAL_ERROR;

  // KKT residual at the linearization point: stationarity of the condensed
  // problem at du = 0 with the QP's multipliers, the continuity defects, and
  // the initial-value mismatch.
  double kkt = shoot.d.size() ? shoot.d.cwiseAbs().maxCoeff() : 0.0;
  if (status == SolveStatus::SUCCESS) kkt = std::max(kkt, r.stationarity);
  for (int i = 0; i < layout.nx; ++i) kkt = std::max(kkt, std::abs(x0[i] - shoot.X(i, 0)));
  st.kkt = kkt;
  st.qp_iterations = r.iterations;
  st.qp_us = r.qp_us;
  st.step_inf = 0;
  if (status == SolveStatus::SUCCESS) {
    if (!shoot.dX.allFinite() || !shoot.dU.allFinite()) {
      status = SolveStatus::NUMERICAL_ERROR;
    } else if (apply) {
      shoot.U += shoot.dU;
      shoot.X += shoot.dX;
      // The lifting update (eq. 11) is not needed for u0: it runs at the start
      // of the next preparation.
      shoot.pending_lift = true;
      st.step_inf = std::max(shoot.dX.cwiseAbs().maxCoeff(), shoot.dU.cwiseAbs().maxCoeff());
    }
  }
  st.feedback_us = elapsed_us(t0);
  return status;
}

// ----------------------------------------------------------------- public API

OcpSolver::OcpSolver(std::unique_ptr<Impl> impl) : impl_(std::move(impl)) {}
OcpSolver::~OcpSolver() = default;

std::unique_ptr<OcpSolver> OcpSolver::create(const OcpDefinition& def, std::string* error) {
  return create(def, ExecutionOptions{}, error);
}

std::unique_ptr<OcpSolver> OcpSolver::create(const OcpDefinition& def, const ExecutionOptions& exec,
                                             std::string* error) {
  auto impl = std::make_unique<Impl>();
  try {
    if (!impl->setup(def, exec, error)) return nullptr;
  } catch (const std::exception& e) {
    if (error) *error = std::string("setup: ") + e.what();
    return nullptr;
  }
  auto s = std::unique_ptr<OcpSolver>(new OcpSolver(std::move(impl)));
  s->prepare(false);
  return s;
}

const OcpDefinition& OcpSolver::definition() const { return impl_->def; }
const OcpDimensions& OcpSolver::dims() const { return impl_->dims; }
const Model& OcpSolver::model() const { return *impl_->model; }
QpSolverKind OcpSolver::qp_solver() const { return impl_->exec.qp_solver; }
int OcpSolver::threads() const { return impl_->exec.threads; }
const Eigen::MatrixXd& OcpSolver::X() const { return impl_->shoot.X; }
const Eigen::MatrixXd& OcpSolver::U() const { return impl_->shoot.U; }
double OcpSolver::cost() const { return impl_->cost_value; }

RtiSolution OcpSolver::make_solution() const {
  return rti::make_solution(impl_->def.id, impl_->layout.N, impl_->layout.nx, impl_->layout.nu);
}

OcpSolver::StageTerms OcpSolver::stage_terms(int k) const {
  const Impl& m = *impl_;
  StageTerms t;
  const int N = m.layout.N, nx = m.layout.nx;
  if (k < 0 || k > N) return t;
  const bool terminal = k == N;
  rti::StageCost::Scratch s = m.cost.make_scratch(terminal);
  const int nq = terminal ? nx : m.layout.nw;
  MatrixXd Qtmp(nq, nq);
  VectorXd qtmp(nq);
  const int ku = terminal ? N - 1 : k;
  m.cost.evaluate(k, m.shoot.X.col(k).data(), m.shoot.U.col(ku).data(), m.shoot.Pstage.col(k).data(), false, false,
                  s, Qtmp, qtmp);
  t.r = s.r;
  t.J = s.J;
  t.W = m.cost.W(terminal);
  t.Q = terminal ? m.shoot.QN : m.shoot.Q[k];
  t.q = terminal ? VectorXd(m.shoot.qN) : VectorXd(m.shoot.q.col(k));
  return t;
}

Eigen::VectorXd OcpSolver::stage_parameters(int k) const {
  const Impl& m = *impl_;
  if (k < 0 || k > m.layout.N) return {};
  return m.shoot.Pstage.col(k);
}

void OcpSolver::set_iterate(const Eigen::Ref<const Eigen::MatrixXd>& X, const Eigen::Ref<const Eigen::MatrixXd>& U) {
  auto& sh = impl_->shoot;
  sh.X = X;
  sh.U = U;
  for (auto& m : sh.mems) m.initialized = false;
  sh.pending_lift = false;
  sh.have_trajectory = true;
  impl_->prepare(false);
}

void OcpSolver::prepare(bool shift) {
  Impl& m = *impl_;
  if (m.def.options.mode == SolverMode::SQP) {
    m.shoot.apply_pending_lift(m.integrator());
    if (shift) m.shoot.shift();
    return;  // SQP mode prepares inside each iteration
  }
  m.prepare(shift);
  m.st.prev_prep_us = m.st.prep_us;
}

SolveStatus OcpSolver::feedback(const StateEstimate& est, RtiSolution& out) {
  Impl& m = *impl_;
  out.ocp_id = est.ocp_id;
  out.sequence = est.sequence;
  out.stamp_ns = est.stamp_ns;
  const std::vector<ValidationError> errs = validate_estimate(est, m.dims);
  if (!errs.empty()) {
    rti::set_status(out, SolveStatus::INVALID_INPUT, "", format_errors(errs));
    return out.status;
  }
  const int N = m.layout.N, np = m.layout.np, ny = m.cost.ny(), nyN = m.cost.ny_N();
  Eigen::MatrixXd& Yref = m.cost.Yref();
  Eigen::VectorXd& yrefN = m.cost.yrefN();
  // Per-sample data: references and parameters (a change re-prepares).
  if (!est.yref.empty()) {
    const bool per_stage = static_cast<int>(est.yref.size()) == N * ny;
    for (int k = 0; k < N; ++k)
      for (int i = 0; i < ny; ++i) {
        const double v = per_stage ? est.yref[k * ny + i] : est.yref[i];
        if (Yref(i, k) != v) { Yref(i, k) = v; m.dirty = true; }
      }
  }
  if (!est.yref_N.empty())
    for (int i = 0; i < nyN; ++i)
      if (yrefN(i) != est.yref_N[i]) { yrefN(i) = est.yref_N[i]; m.dirty = true; }
  if (!est.parameters.empty()) {
    const bool per_stage = static_cast<int>(est.parameters.size()) == (N + 1) * np;
    for (int k = 0; k <= N; ++k)
      for (int i = 0; i < np; ++i) {
        const double v = per_stage ? est.parameters[k * np + i] : est.parameters[i];
        if (m.shoot.Pstage(i, k) != v) { m.shoot.Pstage(i, k) = v; m.dirty = true; }
      }
  }
  return feedback(Eigen::Map<const Eigen::VectorXd>(est.x0.data(), m.layout.nx), out);
}

SolveStatus OcpSolver::feedback(const Eigen::Ref<const Eigen::VectorXd>& x0, RtiSolution& out) {
  Impl& m = *impl_;
  if (x0.size() != m.layout.nx || !x0.allFinite()) {
    rti::set_status(out, SolveStatus::INVALID_INPUT, "", x0.size() != m.layout.nx ? "x0: wrong size" : "x0: non-finite value");
    return out.status;
  }
  if (m.def.options.mode == SolverMode::SQP) return solve_sqp(x0, out);

  double extra_prep_us = 0;
  if (!m.shoot.have_trajectory) m.shoot.initialize(x0.data());
  if (m.dirty || !m.prepared) {
    m.prepare(false);
    extra_prep_us = m.st.prep_us;
  }
  out.stats = SolveStatistics{};
  if (!m.prepared) {
    // Recover for the next sample: restart from x0 with fresh lifted variables.
    rti::set_status(out, SolveStatus::NUMERICAL_ERROR, "preparation failed: ", m.prep_error);
    m.shoot.initialize(x0.data());
    m.fill(out);
    return out.status;
  }
  const SolveStatus s = m.feedback_x0(x0.data(), true);
  m.fill(out);
  out.status = s;
  out.message.clear();
  if (s != SolveStatus::SUCCESS) {
    out.message += "qp: ";
    out.message += to_string(s);
  }
  SolveStatistics& st = out.stats;
  st.feedback_us = m.st.feedback_us;
  st.preparation_us = m.st.prev_prep_us + extra_prep_us;
  st.integration_us = m.st.int_us;
  st.condensing_us = m.st.cond_us;
  st.qp_us = m.st.qp_us;
  st.total_us = st.feedback_us + st.preparation_us;
  m.st.prev_prep_us = 0;
  st.qp_iterations = m.st.qp_iterations;
  st.sqp_iterations = 1;
  st.kkt_residual = m.st.kkt;
  st.cost = m.cost_value;
  return s;
}

SolveStatus OcpSolver::solve_sqp(const Eigen::Ref<const Eigen::VectorXd>& x0, RtiSolution& out, int max_iterations) {
  Impl& m = *impl_;
  if (x0.size() != m.layout.nx || !x0.allFinite()) {
    rti::set_status(out, SolveStatus::INVALID_INPUT, "", x0.size() != m.layout.nx ? "x0: wrong size" : "x0: non-finite value");
    return out.status;
  }
  if (!m.shoot.have_trajectory) m.shoot.initialize(x0.data());
  const int max_it = max_iterations > 0 ? max_iterations : m.def.options.max_sqp_iterations;
  SolveStatistics st;
  SolveStatus s = SolveStatus::MAX_ITERATIONS;
  for (int it = 0; it < max_it; ++it) {
    m.prepare(false);
    st.preparation_us += m.st.prep_us;
    st.integration_us += m.st.int_us;
    st.condensing_us += m.st.cond_us;
    if (!m.prepared) {
      rti::set_status(out, SolveStatus::NUMERICAL_ERROR, "preparation failed: ", m.prep_error);
      m.fill(out);
      out.stats = st;
      return out.status;
    }
    const SolveStatus fs = m.feedback_x0(x0.data(), true);
    st.feedback_us += m.st.feedback_us;
    st.qp_us += m.st.qp_us;
    st.qp_iterations += m.st.qp_iterations;
    st.sqp_iterations = it + 1;
    st.kkt_residual = m.st.kkt;
    st.cost = m.cost_value;
    if (fs != SolveStatus::SUCCESS) {
      s = fs;
      break;
    }
    if (m.st.step_inf < m.def.options.sqp_tolerance) {
      s = SolveStatus::SUCCESS;
      break;
    }
  }
  // Cost at the final iterate (no integrator call: that would iterate the
  // lifted variables once more). The next prepare() linearizes here.
  if (s == SolveStatus::SUCCESS || s == SolveStatus::MAX_ITERATIONS) {
    m.cost_value = m.shoot.evaluate_cost(m.cost, m.workers[0]);
    st.cost = m.cost_value;
    m.prepared = false;
  }
  st.total_us = st.preparation_us + st.feedback_us;
  m.fill(out);
  out.status = s;
  out.message.clear();
  if (s != SolveStatus::SUCCESS) {
    out.message += "sqp: ";
    out.message += to_string(s);
  }
  out.stats = st;
  return s;
}

}  // namespace liftmpc
