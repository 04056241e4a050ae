// The RTI solver: multiple shooting (paper eq. 2), Gauss-Newton QP (eq. 4),
// full condensing, dense QP, lifting update (eq. 11).
//
// Condensing. With the linearized dynamics dx_{k+1} = A_k dx_k + B_k du_k + d_k
// (d_k = phi_k - x_{k+1}) the states are dx_k = dxf_k + sum_{j<k} G_{k,j} du_j,
// where dxf is the "free" trajectory (du = 0) from dx_0 = x0 - xbar_0 and
// G_{k,j} = A_{k-1} ... A_{j+1} B_j. The condensed Hessian follows from the
// cost-to-go matrices P_N = Qxx_N, P_k = Qxx_k + A_k' P_{k+1} A_k:
//   H_jj = B_j' P_{j+1} B_j + Quu_j,   H_ij = (B_i' P_{i+1} A_i + Qux_i) G_{i,j}  (i > j).
// None of this depends on x0, so it is all done in prepare(). The gradient and
// the constraint bounds depend on x0 only through dxf, which feedback()
// computes with one forward and one backward (adjoint) sweep: O(N nx^2).
#include "liftmpc/ocp_solver.hpp"

#include <Eigen/Cholesky>
#include <Eigen/Core>
#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>
#include <vector>

#include "liftmpc/integrator.hpp"
#include "liftmpc/model.hpp"
#include "liftmpc/ocp_validate.hpp"
#include "liftmpc/qp.hpp"

namespace liftmpc {

namespace {

using Eigen::MatrixXd;
using Eigen::VectorXd;
using Clock = std::chrono::steady_clock;

double elapsed_us(Clock::time_point t0) {
  return std::chrono::duration<double, std::micro>(Clock::now() - t0).count();
}

constexpr double kInf = std::numeric_limits<double>::infinity();

double clean_bound(double v) {
  if (v >= OcpLimits::kInfinity) return kInf;
  if (v <= -OcpLimits::kInfinity) return -kInf;
  return v;
}

MatrixXd to_eigen(const Matrix& m) {
  MatrixXd e(m.rows, m.cols);
  for (int r = 0; r < m.rows; ++r)
    for (int c = 0; c < m.cols; ++c) e(r, c) = m(r, c);
  return e;
}

/// One general row of the condensed QP: a bound on component `idx` of x_k, or
/// row `idx` of D at stage k.
struct ConstraintRow {
  int stage;
  int idx;
  bool general;  // D row (else state bound)
  double lower, upper;
};

template <class V>
bool all_finite(const V& v) {
  return v.allFinite();
}

}  // namespace

struct OcpSolver::Impl {
  OcpDefinition def;
  OcpDimensions dims;
  std::unique_ptr<Model> model;
  std::unique_ptr<Integrator> integrator;
  std::unique_ptr<ModelWorkspace> model_ws;
  std::vector<IntervalMemory> mems;
  std::unique_ptr<DenseQpSolver> qp;

  int nx = 0, nu = 0, N = 0, np = 0, ny = 0, nyN = 0, ny_lin = 0, nyN_lin = 0, nw = 0;
  int nqp = 0, mqp = 0;

  // Iterate and per-stage data.
  MatrixXd X, U, Pstage;  // nx x (N+1), nu x N, np x (N+1)
  MatrixXd Yref;          // ny x N
  VectorXd yrefN;         // nyN
  // Cost: y = [Vx x + Vu u ; h_sel(x,u)], terminal [VxN x ; hN_sel(x)].
  MatrixXd Vx, Vu, W, VxN, WN;
  std::vector<int> out_sel, outN_sel;
  bool nonlinear_cost = false, nonlinear_cost_N = false;
  VectorXd hbuf, yk;      // model outputs (ny_model), residual (ny)
  MatrixXd hjac;          // ny_model x nw
  MatrixXd Jk, WJ;        // ny x nw, ny x nw
  MatrixXd JN, WJN;       // nyN x nx
  VectorXd rk, rN;

  // Linearization.
  std::vector<MatrixXd> dphi;  // nx x nw per interval: [A_k B_k]
  MatrixXd phi;                // nx x N
  MatrixXd d;                  // nx x N: phi_k - x_{k+1}
  std::vector<MatrixXd> Q;     // nw x nw per stage 0..N-1
  MatrixXd q;                  // nw x N
  MatrixXd QN;                 // nx x nx
  VectorXd qN;

  // Condensing.
  std::vector<MatrixXd> P;     // nx x nx, stages 1..N (index k)
  std::vector<MatrixXd> M;     // nu x nx, stages 0..N-1
  MatrixXd G;                  // (N*nx) x (N*nu): rows of stage k (1..N) at (k-1)*nx
  MatrixXd PA, PB;             // nx x nx, nx x nu scratch
  MatrixXd Hc;                 // nqp x nqp
  MatrixXd Ac;                 // mqp x nqp
  std::vector<ConstraintRow> rows;
  MatrixXd Dx, Du;             // nd x nx, nd x nu
  VectorXd lbu, ubu;           // nu (inf where not bounded)

  // Feedback workspace.
  MatrixXd dxf, lam, dX;       // nx x (N+1)
  VectorXd gqp, lb, ub, lbA, ubA, dU, dw_x, dw_u;
  VectorXd tmp_nx, tmp_nw;

  // State.
  bool prepared = false;
  bool have_trajectory = false;
  bool dirty = false;          // references/parameters changed since the last preparation
  bool pending_lift = false;   // the last step's lifting update is still to be applied
  std::string prep_error;
  double cost_value = 0;
  double last_prep_us = 0, last_int_us = 0, last_cond_us = 0;
  double prev_prep_us = 0;  // the preparation that preceded the current feedback
  double last_feedback_us = 0, last_qp_us = 0, last_kkt = 0, last_step_inf = 0;
  int last_qp_iterations = 0;
  VectorXd tmp_grad, tmp_rk, tmp_rN;

  // ---------------------------------------------------------------- setup
  bool setup(const OcpDefinition& d_in, std::string* error);
  void initialize_trajectory(const double* x0);

  // ---------------------------------------------------------------- phases
  void prepare(bool shift);
  void shift_horizon();
  void apply_pending_lift();
  bool linearize();       // integrate + cost derivatives
  void evaluate_cost(bool derivatives);
  void condense();
  SolveStatus feedback_x0(const double* x0, bool apply);
  void fill_solution(RtiSolution& out) const;
};

bool OcpSolver::Impl::setup(const OcpDefinition& d_in, std::string* error) {
  OcpCheck check = check_ocp(d_in);
  if (!check.ok()) {
    if (error) *error = check.errors.empty() ? "model: could not be created" : format_errors(check.errors);
    return false;
  }
  def = d_in;
  dims = check.dims;
  model = std::move(check.model);
  std::string ierr;
  integrator = Integrator::create(*model, def.integrator, def.Ts, &ierr);
  if (!integrator) {
    if (error) *error = ierr;
    return false;
  }
  model_ws = model->make_workspace();
  nx = model->nx();
  nu = model->nu();
  np = model->np();
  nw = nx + nu;
  N = def.N;
  const ModelInfo& info = model->info();

  // Cost.
  const CostDefinition& c = def.cost;
  ny_lin = c.Vx.empty() ? (c.Vu.empty() ? 0 : c.Vu.rows) : c.Vx.rows;
  Vx = c.Vx.empty() ? MatrixXd::Zero(ny_lin, nx) : to_eigen(c.Vx);
  Vu = c.Vu.empty() ? MatrixXd::Zero(ny_lin, nu) : to_eigen(c.Vu);
  for (const auto& name : c.outputs) out_sel.push_back(info.output_index(name));
  ny = ny_lin + static_cast<int>(out_sel.size());
  nonlinear_cost = !out_sel.empty();
  W = to_eigen(c.W);
  nyN_lin = c.Vx_N.empty() ? 0 : c.Vx_N.rows;
  VxN = c.Vx_N.empty() ? MatrixXd::Zero(0, nx) : to_eigen(c.Vx_N);
  for (const auto& name : c.outputs_N) outN_sel.push_back(info.output_index(name));
  nyN = nyN_lin + static_cast<int>(outN_sel.size());
  nonlinear_cost_N = !outN_sel.empty();
  WN = c.W_N.empty() ? MatrixXd::Zero(nyN, nyN) : to_eigen(c.W_N);
  hbuf.setZero(std::max(1, model->ny()));
  hjac.setZero(std::max(1, model->ny()), nw);
  yk.setZero(ny);
  Jk.setZero(ny, nw);
  Jk.leftCols(nx).topRows(ny_lin) = Vx;
  Jk.rightCols(nu).topRows(ny_lin) = Vu;
  WJ.setZero(ny, nw);
  JN.setZero(nyN, nx);
  JN.topRows(nyN_lin) = VxN;
  WJN.setZero(nyN, nx);
  rk.setZero(ny);
  rN.setZero(nyN);

  Yref.setZero(ny, N);
  if (static_cast<int>(c.yref.size()) == ny) {
    for (int k = 0; k < N; ++k)
      for (int i = 0; i < ny; ++i) Yref(i, k) = c.yref[i];
  } else if (static_cast<int>(c.yref.size()) == N * ny) {
    for (int k = 0; k < N; ++k)
      for (int i = 0; i < ny; ++i) Yref(i, k) = c.yref[k * ny + i];
  }
  yrefN.setZero(nyN);
  if (static_cast<int>(c.yref_N.size()) == nyN)
    for (int i = 0; i < nyN; ++i) yrefN(i) = c.yref_N[i];

  // Parameters per stage.
  Pstage.resize(np, N + 1);
  const std::vector<double>& p0 = model->parameters();
  for (int k = 0; k <= N; ++k)
    for (int i = 0; i < np; ++i) Pstage(i, k) = p0[i];

  // Iterate.
  X.setZero(nx, N + 1);
  U.setZero(nu, N);
  if (!def.u_init.empty())
    for (int k = 0; k < N; ++k)
      for (int i = 0; i < nu; ++i) U(i, k) = def.u_init[i];
  if (!def.x_init.empty()) {
    for (int k = 0; k <= N; ++k)
      for (int i = 0; i < nx; ++i) X(i, k) = def.x_init[i];
    have_trajectory = true;
  }

  // Linearization storage.
  mems.reserve(N);
  for (int k = 0; k < N; ++k) mems.push_back(integrator->make_memory());
  dphi.assign(N, MatrixXd::Zero(nx, nw));
  phi.setZero(nx, N);
  d.setZero(nx, N);
  Q.assign(N, MatrixXd::Zero(nw, nw));
  q.setZero(nw, N);
  QN.setZero(nx, nx);
  qN.setZero(nx);
  if (!nonlinear_cost) {
    MatrixXd Ql = Jk.transpose() * W * Jk;
    for (int k = 0; k < N; ++k) Q[k] = Ql;
  }
  if (!nonlinear_cost_N) QN = JN.transpose() * WN * JN;

  // Constraints.
  const ConstraintsDefinition& cons = def.constraints;
  lbu.setConstant(nu, -kInf);
  ubu.setConstant(nu, kInf);
  for (std::size_t j = 0; j < cons.u.idx.size(); ++j) {
    lbu(cons.u.idx[j]) = clean_bound(cons.u.lower[j]);
    ubu(cons.u.idx[j]) = clean_bound(cons.u.upper[j]);
  }
  const int nd = cons.D.empty() ? 0 : cons.D.rows;
  Dx.setZero(nd, nx);
  Du.setZero(nd, nu);
  if (nd > 0) {
    MatrixXd D = to_eigen(cons.D);
    Dx = D.leftCols(nx);
    Du = D.rightCols(nu);
  }
  for (int k = 0; k < N; ++k) {
    if (k >= 1)
      for (std::size_t j = 0; j < cons.x.idx.size(); ++j)
        rows.push_back({k, cons.x.idx[j], false, clean_bound(cons.x.lower[j]), clean_bound(cons.x.upper[j])});
    for (int r = 0; r < nd; ++r)
      rows.push_back({k, r, true, clean_bound(cons.lower_D[r]), clean_bound(cons.upper_D[r])});
  }
  for (std::size_t j = 0; j < cons.x_N.idx.size(); ++j)
    rows.push_back({N, cons.x_N.idx[j], false, clean_bound(cons.x_N.lower[j]), clean_bound(cons.x_N.upper[j])});

  nqp = N * nu;
  mqp = static_cast<int>(rows.size());
  P.assign(N + 1, MatrixXd::Zero(nx, nx));
  M.assign(N, MatrixXd::Zero(nu, nx));
  G.setZero(N * nx, nqp);
  PA.setZero(nx, nx);
  PB.setZero(nx, nu);
  Hc.setZero(nqp, nqp);
  Ac.setZero(mqp, nqp);
  QpOptions qo;
  qo.max_iterations = def.options.max_qp_iterations;
  // Follow the previous sample's active set (factorized in the preparation
  // phase): the feedback solve then needs ~2 active-set changes instead of ~12
  // (docs/qp.md).
  qo.warm_start = true;
  qp = std::make_unique<DenseQpSolver>(nqp, mqp, qo);

  dxf.setZero(nx, N + 1);
  lam.setZero(nx, N + 1);
  dX.setZero(nx, N + 1);
  gqp.setZero(nqp);
  lb.setZero(nqp);
  ub.setZero(nqp);
  lbA.setZero(mqp);
  ubA.setZero(mqp);
  dU.setZero(nqp);
  dw_x.setZero(nx);
  dw_u.setZero(nu);
  tmp_nx.setZero(nx);
  tmp_nw.setZero(nw);
  tmp_grad.setZero(nqp);
  tmp_rk.setZero(ny);
  tmp_rN.setZero(nyN);
  return true;
}

void OcpSolver::Impl::initialize_trajectory(const double* x0) {
  for (int k = 0; k <= N; ++k) X.col(k) = Eigen::Map<const VectorXd>(x0, nx);
  for (auto& m : mems) m.initialized = false;
  pending_lift = false;
  have_trajectory = true;
}

void OcpSolver::Impl::shift_horizon() {
  for (int k = 0; k < N; ++k) X.col(k) = X.col(k + 1);
  for (int k = 0; k + 1 < N; ++k) U.col(k) = U.col(k + 1);
  // Rotate the lifted memories (swaps: no allocation); the last interval
  // keeps a copy of its previous memory as the guess for the new one.
  for (int k = 0; k + 1 < N; ++k) std::swap(mems[k], mems[k + 1]);
  if (N >= 2) {
    mems[N - 1].K = mems[N - 2].K;
    mems[N - 1].Kw = mems[N - 2].Kw;
    mems[N - 1].initialized = mems[N - 2].initialized;
  }
}

bool OcpSolver::Impl::linearize() {
  const auto t0 = Clock::now();
  // Integrate every interval.
  for (int k = 0; k < N; ++k) {
    IntegratorResult r = integrator->integrate(X.col(k).data(), U.col(k).data(), Pstage.col(k).data(), mems[k],
                                               phi.col(k).data(), dphi[k].data());
    if (!r.ok()) {
      prep_error = std::string("interval ") + std::to_string(k) + ": " + r.message;
      return false;
    }
  }
  last_int_us = elapsed_us(t0);
  d = phi - X.rightCols(N);
  evaluate_cost(true);
  return true;
}

void OcpSolver::Impl::evaluate_cost(bool derivatives) {
  // Cost: residuals, gradients and (for nonlinear costs) Gauss-Newton Hessians.
  cost_value = 0;
  for (int k = 0; k < N; ++k) {
    yk.head(ny_lin).noalias() = Vx * X.col(k);
    yk.head(ny_lin).noalias() += Vu * U.col(k);
    if (nonlinear_cost) {
      model->outputs_jacobian(X.col(k).data(), U.col(k).data(), Pstage.col(k).data(), hbuf.data(), hjac.data(),
                              *model_ws);
      for (std::size_t j = 0; j < out_sel.size(); ++j) {
        yk(ny_lin + j) = hbuf(out_sel[j]);
        Jk.row(ny_lin + j) = hjac.row(out_sel[j]);
      }
    }
    rk = yk - Yref.col(k);
    tmp_rk.noalias() = W * rk;
    cost_value += 0.5 * rk.dot(tmp_rk);
    if (!derivatives) continue;
    q.col(k).noalias() = Jk.transpose() * tmp_rk;
    if (nonlinear_cost) {
      WJ.noalias() = W * Jk;
      Q[k].noalias() = Jk.transpose() * WJ;
    }
  }
  {
    rN.head(nyN_lin).noalias() = VxN * X.col(N);
    if (nonlinear_cost_N) {
      model->outputs_jacobian(X.col(N).data(), U.col(N - 1).data(), Pstage.col(N).data(), hbuf.data(), hjac.data(),
                              *model_ws);
      for (std::size_t j = 0; j < outN_sel.size(); ++j) {
        rN(nyN_lin + j) = hbuf(outN_sel[j]);
        JN.row(nyN_lin + j) = hjac.row(outN_sel[j]).head(nx);
      }
    }
    rN -= yrefN;
    tmp_rN.noalias() = WN * rN;
    cost_value += 0.5 * rN.dot(tmp_rN);
    if (derivatives) {
      WJN.noalias() = WN * JN;
      qN.noalias() = WJN.transpose() * rN;
      if (nonlinear_cost_N) QN.noalias() = JN.transpose() * WJN;
    }
  }
}

void OcpSolver::Impl::condense() {
  // Cost-to-go P_k and M_k = B_k' P_{k+1} A_k + Qux_k.
  P[N] = QN;
  for (int k = N - 1; k >= 0; --k) {
    const auto A = dphi[k].leftCols(nx);
    const auto B = dphi[k].rightCols(nu);
    PA.noalias() = P[k + 1] * A;
    PB.noalias() = P[k + 1] * B;
    M[k].noalias() = B.transpose() * PA;
    M[k] += Q[k].bottomLeftCorner(nu, nx);
    Hc.block(k * nu, k * nu, nu, nu).noalias() = B.transpose() * PB;
    Hc.block(k * nu, k * nu, nu, nu) += Q[k].bottomRightCorner(nu, nu);
    if (k >= 1) {
      P[k].noalias() = A.transpose() * PA;
      P[k] += Q[k].topLeftCorner(nx, nx);
    }
  }
  // G_{k,j}: rows of stage k at (k-1)*nx; G_{j+1,j} = B_j, G_{k+1,j} = A_k G_{k,j}.
  // One product per stage over all earlier columns: G_{k+1,0:k} = A_k G_{k,0:k}.
  for (int k = 0; k < N; ++k) {
    if (k >= 1)
      G.block(k * nx, 0, nx, k * nu).noalias() = dphi[k].leftCols(nx) * G.block((k - 1) * nx, 0, nx, k * nu);
    G.block(k * nx, k * nu, nx, nu) = dphi[k].rightCols(nu);
  }
  // Off-diagonal Hessian blocks H_ij = M_i G_{i,j}, i > j (G_{i,j} at row block i-1).
  for (int i = 1; i < N; ++i) {
    Hc.block(i * nu, 0, nu, i * nu).noalias() = M[i] * G.block((i - 1) * nx, 0, nx, i * nu);
    Hc.block(0, i * nu, i * nu, nu) = Hc.block(i * nu, 0, nu, i * nu).transpose();
  }
  Hc.diagonal().array() += def.options.hessian_regularization;

  // Constraint rows.
  for (int r = 0; r < mqp; ++r) {
    const ConstraintRow& c = rows[r];
    auto row = Ac.row(r);
    row.setZero();
    if (!c.general) {
      row.head(c.stage * nu) = G.row((c.stage - 1) * nx + c.idx).head(c.stage * nu);
    } else {
      if (c.stage >= 1)
        row.head(c.stage * nu).noalias() = Dx.row(c.idx) * G.block((c.stage - 1) * nx, 0, nx, c.stage * nu);
      row.segment(c.stage * nu, nu) = Du.row(c.idx);
    }
  }
}

void OcpSolver::Impl::apply_pending_lift() {
  if (!pending_lift) return;
  for (int k = 0; k < N; ++k) integrator->lift(mems[k], dX.col(k).data(), dU.data() + k * nu);
  pending_lift = false;
}

void OcpSolver::Impl::prepare(bool shift) {
  const auto t0 = Clock::now();
  apply_pending_lift();
  if (shift) shift_horizon();
  prepared = false;
  if (!have_trajectory) {
    prep_error = "no trajectory yet (x_init empty): preparing at the first estimate";
    last_prep_us = elapsed_us(t0);
    return;
  }
  if (!linearize()) {
    last_prep_us = elapsed_us(t0);
    last_cond_us = 0;
    return;
  }
  const auto tc = Clock::now();
  condense();
  const QpStatus hs = qp->set_hessian(Hc);
  qp->set_constraints(Ac);
  last_cond_us = elapsed_us(tc);
  if (hs != QpStatus::OPTIMAL) {
    prep_error = std::string("condensed Hessian: ") + to_string(hs);
  } else {
    prepared = true;
  }
  dirty = false;
  last_prep_us = elapsed_us(t0);
}

SolveStatus OcpSolver::Impl::feedback_x0(const double* x0p, bool apply) {
  const auto t0 = Clock::now();
  Eigen::Map<const VectorXd> x0(x0p, nx);
  // Free trajectory: dx_0 = x0 - xbar_0, dx_{k+1} = A_k dx_k + d_k.
  dxf.col(0) = x0 - X.col(0);
  for (int k = 0; k < N; ++k) {
    dxf.col(k + 1).noalias() = dphi[k].leftCols(nx) * dxf.col(k);
    dxf.col(k + 1) += d.col(k);
  }
  // Adjoint sweep for the condensed gradient at du = 0.
  lam.col(N).noalias() = QN * dxf.col(N);
  lam.col(N) += qN;
  for (int k = N - 1; k >= 0; --k) {
    tmp_nx.noalias() = dphi[k].leftCols(nx).transpose() * lam.col(k + 1);
    gqp.segment(k * nu, nu).noalias() = dphi[k].rightCols(nu).transpose() * lam.col(k + 1);
    gqp.segment(k * nu, nu).noalias() += Q[k].bottomLeftCorner(nu, nx) * dxf.col(k);
    gqp.segment(k * nu, nu) += q.col(k).tail(nu);
    if (k >= 1) {
      lam.col(k).noalias() = Q[k].topLeftCorner(nx, nx) * dxf.col(k);
      lam.col(k) += q.col(k).head(nx);
      lam.col(k) += tmp_nx;
    }
  }
  // Bounds.
  for (int k = 0; k < N; ++k) {
    lb.segment(k * nu, nu) = lbu - U.col(k);
    ub.segment(k * nu, nu) = ubu - U.col(k);
  }
  for (int r = 0; r < mqp; ++r) {
    const ConstraintRow& c = rows[r];
    double off;
    if (!c.general) {
      off = X(c.idx, c.stage) + dxf(c.idx, c.stage);
    } else {
      off = Dx.row(c.idx).dot(X.col(c.stage) + dxf.col(c.stage)) + Du.row(c.idx).dot(U.col(c.stage));
    }
    lbA(r) = c.lower - off;
    ubA(r) = c.upper - off;
  }
  const auto tq = Clock::now();
  QpInfo info;
  const QpStatus qs = qp->solve(gqp, lb, ub, lbA, ubA, &info);
  const double qp_us = elapsed_us(tq);

  SolveStatus status = SolveStatus::SUCCESS;
  if (qs == QpStatus::INFEASIBLE) status = SolveStatus::QP_INFEASIBLE;
  else if (qs == QpStatus::MAX_ITERATIONS) status = SolveStatus::QP_MAX_ITERATIONS;
  else if (qs != QpStatus::OPTIMAL) status = SolveStatus::NUMERICAL_ERROR;

  // KKT residual at the linearization point: stationarity of the condensed
  // problem at du = 0 with the QP's multipliers, the continuity defects, and
  // the initial-value mismatch.
  double kkt = d.cwiseAbs().maxCoeff();
  if (status == SolveStatus::SUCCESS) {
    tmp_grad = gqp + qp->y_bounds();
    tmp_grad.noalias() += Ac.transpose() * qp->y_A();
    kkt = std::max(kkt, tmp_grad.cwiseAbs().maxCoeff());
  }
  kkt = std::max(kkt, dxf.col(0).cwiseAbs().maxCoeff());
  last_kkt = kkt;
  last_qp_iterations = info.iterations;
  last_qp_us = qp_us;

  last_step_inf = 0;
  if (status == SolveStatus::SUCCESS) {
    dU = qp->z();
    // Expand the state step: dx_{k+1} = A_k dx_k + B_k du_k + d_k.
    dX.col(0) = dxf.col(0);
    for (int k = 0; k < N; ++k) {
      tmp_nw.head(nx) = dX.col(k);
      tmp_nw.tail(nu) = dU.segment(k * nu, nu);
      dX.col(k + 1).noalias() = dphi[k] * tmp_nw;
      dX.col(k + 1) += d.col(k);
    }
    if (!dX.allFinite() || !dU.allFinite()) {
      status = SolveStatus::NUMERICAL_ERROR;
    } else if (apply) {
      for (int k = 0; k < N; ++k) U.col(k) += dU.segment(k * nu, nu);
      X += dX;
      // The lifting update (eq. 11) is not needed for u0: it runs at the start
      // of the next preparation.
      pending_lift = true;
      last_step_inf = std::max(dX.cwiseAbs().maxCoeff(), dU.cwiseAbs().maxCoeff());
    }
  }
  last_feedback_us = elapsed_us(t0);
  return status;
}

void OcpSolver::Impl::fill_solution(RtiSolution& out) const {
  out.u0.resize(nu);
  out.U.resize(static_cast<std::size_t>(N) * nu);
  out.X.resize(static_cast<std::size_t>(N + 1) * nx);
  for (int i = 0; i < nu; ++i) out.u0[i] = U(i, 0);
  std::copy(U.data(), U.data() + U.size(), out.U.begin());
  std::copy(X.data(), X.data() + X.size(), out.X.begin());
}

// ----------------------------------------------------------------- public API

OcpSolver::OcpSolver(std::unique_ptr<Impl> impl) : impl_(std::move(impl)) {}
OcpSolver::~OcpSolver() = default;

std::unique_ptr<OcpSolver> OcpSolver::create(const OcpDefinition& def, std::string* error) {
  auto impl = std::make_unique<Impl>();
  try {
    if (!impl->setup(def, error)) return nullptr;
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
const Eigen::MatrixXd& OcpSolver::X() const { return impl_->X; }
const Eigen::MatrixXd& OcpSolver::U() const { return impl_->U; }
double OcpSolver::cost() const { return impl_->cost_value; }

OcpSolver::StageTerms OcpSolver::stage_terms(int k) const {
  const Impl& m = *impl_;
  StageTerms t;
  if (k < 0 || k > m.N) return t;
  auto ws = m.model->make_workspace();
  VectorXd h(std::max(1, m.model->ny()));
  MatrixXd hj(std::max(1, m.model->ny()), m.nw);
  const bool terminal = k == m.N;
  const VectorXd uk = terminal ? VectorXd(m.U.col(m.N - 1)) : VectorXd(m.U.col(k));
  const auto& sel = terminal ? m.outN_sel : m.out_sel;
  if (!sel.empty())
    m.model->outputs_jacobian(m.X.col(k).data(), uk.data(), m.Pstage.col(k).data(), h.data(), hj.data(), *ws);
  if (!terminal) {
    t.r.resize(m.ny);
    t.J.setZero(m.ny, m.nw);
    t.r.head(m.ny_lin) = m.Vx * m.X.col(k) + m.Vu * uk;
    t.J.topLeftCorner(m.ny_lin, m.nx) = m.Vx;
    t.J.topRightCorner(m.ny_lin, m.nu) = m.Vu;
    for (std::size_t j = 0; j < sel.size(); ++j) {
      t.r(m.ny_lin + j) = h(sel[j]);
      t.J.row(m.ny_lin + j) = hj.row(sel[j]);
    }
    t.r -= m.Yref.col(k);
    t.W = m.W;
    t.Q = m.Q[k];
    t.q = m.q.col(k);
  } else {
    t.r.resize(m.nyN);
    t.J.setZero(m.nyN, m.nx);
    t.r.head(m.nyN_lin) = m.VxN * m.X.col(k);
    t.J.topRows(m.nyN_lin) = m.VxN;
    for (std::size_t j = 0; j < sel.size(); ++j) {
      t.r(m.nyN_lin + j) = h(sel[j]);
      t.J.row(m.nyN_lin + j) = hj.row(sel[j]).head(m.nx);
    }
    t.r -= m.yrefN;
    t.W = m.WN;
    t.Q = m.QN;
    t.q = m.qN;
  }
  return t;
}

Eigen::VectorXd OcpSolver::stage_parameters(int k) const {
  const Impl& m = *impl_;
  if (k < 0 || k > m.N) return {};
  return m.Pstage.col(k);
}

void OcpSolver::set_iterate(const Eigen::Ref<const Eigen::MatrixXd>& X, const Eigen::Ref<const Eigen::MatrixXd>& U) {
  impl_->X = X;
  impl_->U = U;
  for (auto& m : impl_->mems) m.initialized = false;
  impl_->pending_lift = false;
  impl_->have_trajectory = true;
  impl_->prepare(false);
}

void OcpSolver::prepare(bool shift) {
  if (impl_->def.options.mode == SolverMode::SQP) {
    impl_->apply_pending_lift();
    if (shift) impl_->shift_horizon();
    return;  // SQP mode prepares inside each iteration
  }
  impl_->prepare(shift);
  impl_->prev_prep_us = impl_->last_prep_us;
}

namespace {
void set_error(RtiSolution& out, SolveStatus s, const std::string& msg) {
  out.status = s;
  out.message = msg;
}
}  // namespace

SolveStatus OcpSolver::feedback(const StateEstimate& est, RtiSolution& out) {
  Impl& m = *impl_;
  out.ocp_id = est.ocp_id;
  out.sequence = est.sequence;
  out.stamp_ns = est.stamp_ns;
  const std::vector<ValidationError> errs = validate_estimate(est, m.dims);
  if (!errs.empty()) {
    set_error(out, SolveStatus::INVALID_INPUT, format_errors(errs));
    return out.status;
  }
  // Per-sample data: references and parameters (a change re-prepares).
  if (!est.yref.empty()) {
    const bool per_stage = static_cast<int>(est.yref.size()) == m.N * m.ny;
    for (int k = 0; k < m.N; ++k)
      for (int i = 0; i < m.ny; ++i) {
        const double v = per_stage ? est.yref[k * m.ny + i] : est.yref[i];
        if (m.Yref(i, k) != v) { m.Yref(i, k) = v; m.dirty = true; }
      }
  }
  if (!est.yref_N.empty())
    for (int i = 0; i < m.nyN; ++i)
      if (m.yrefN(i) != est.yref_N[i]) { m.yrefN(i) = est.yref_N[i]; m.dirty = true; }
  if (!est.parameters.empty()) {
    const bool per_stage = static_cast<int>(est.parameters.size()) == (m.N + 1) * m.np;
    for (int k = 0; k <= m.N; ++k)
      for (int i = 0; i < m.np; ++i) {
        const double v = per_stage ? est.parameters[k * m.np + i] : est.parameters[i];
        if (m.Pstage(i, k) != v) { m.Pstage(i, k) = v; m.dirty = true; }
      }
  }
  return feedback(Eigen::Map<const Eigen::VectorXd>(est.x0.data(), m.nx), out);
}

SolveStatus OcpSolver::feedback(const Eigen::Ref<const Eigen::VectorXd>& x0, RtiSolution& out) {
  Impl& m = *impl_;
  if (x0.size() != m.nx || !x0.allFinite()) {
    set_error(out, SolveStatus::INVALID_INPUT,
              x0.size() != m.nx ? "x0: wrong size" : "x0: non-finite value");
    return out.status;
  }
  if (m.def.options.mode == SolverMode::SQP) return solve_sqp(x0, out);

  double extra_prep_us = 0;
  if (!m.have_trajectory) m.initialize_trajectory(x0.data());
  if (m.dirty || !m.prepared) {
    m.prepare(false);
    extra_prep_us = m.last_prep_us;
  }
  out.stats = SolveStatistics{};
  if (!m.prepared) {
    // Recover for the next sample: restart from x0 with fresh lifted variables.
    set_error(out, SolveStatus::NUMERICAL_ERROR, "preparation failed: " + m.prep_error);
    m.initialize_trajectory(x0.data());
    m.fill_solution(out);
    return out.status;
  }
  const SolveStatus s = m.feedback_x0(x0.data(), true);
  m.fill_solution(out);
  out.status = s;
  out.message.clear();
  if (s != SolveStatus::SUCCESS) out.message = std::string("qp: ") + to_string(s);
  SolveStatistics& st = out.stats;
  st.feedback_us = m.last_feedback_us;
  st.preparation_us = m.prev_prep_us + extra_prep_us;
  st.integration_us = m.last_int_us;
  st.condensing_us = m.last_cond_us;
  st.qp_us = m.last_qp_us;
  st.total_us = st.feedback_us + st.preparation_us;
  m.prev_prep_us = 0;
  st.qp_iterations = m.last_qp_iterations;
  st.sqp_iterations = 1;
  st.kkt_residual = m.last_kkt;
  st.cost = m.cost_value;
  return s;
}

SolveStatus OcpSolver::solve_sqp(const Eigen::Ref<const Eigen::VectorXd>& x0, RtiSolution& out, int max_iterations) {
  Impl& m = *impl_;
  if (x0.size() != m.nx || !x0.allFinite()) {
    set_error(out, SolveStatus::INVALID_INPUT, x0.size() != m.nx ? "x0: wrong size" : "x0: non-finite value");
    return out.status;
  }
  if (!m.have_trajectory) m.initialize_trajectory(x0.data());
  const int max_it = max_iterations > 0 ? max_iterations : m.def.options.max_sqp_iterations;
  SolveStatistics st;
  SolveStatus s = SolveStatus::MAX_ITERATIONS;
  for (int it = 0; it < max_it; ++it) {
    m.prepare(false);
    st.preparation_us += m.last_prep_us;
    st.integration_us += m.last_int_us;
    st.condensing_us += m.last_cond_us;
    if (!m.prepared) {
      set_error(out, SolveStatus::NUMERICAL_ERROR, "preparation failed: " + m.prep_error);
      m.fill_solution(out);
      out.stats = st;
      return out.status;
    }
    const SolveStatus fs = m.feedback_x0(x0.data(), true);
    st.feedback_us += m.last_feedback_us;
    st.qp_us += m.last_qp_us;
    st.qp_iterations += m.last_qp_iterations;
    st.sqp_iterations = it + 1;
    st.kkt_residual = m.last_kkt;
    st.cost = m.cost_value;
    if (fs != SolveStatus::SUCCESS) {
      s = fs;
      break;
    }
    if (m.last_step_inf < m.def.options.sqp_tolerance) {
      s = SolveStatus::SUCCESS;
      break;
    }
  }
  // Cost at the final iterate (no integrator call: that would iterate the
  // lifted variables once more). The next prepare() linearizes here.
  if (s == SolveStatus::SUCCESS || s == SolveStatus::MAX_ITERATIONS) {
    m.evaluate_cost(false);
    st.cost = m.cost_value;
    m.prepared = false;
  }
  st.total_us = st.preparation_us + st.feedback_us;
  m.fill_solution(out);
  out.status = s;
  out.message = s == SolveStatus::SUCCESS ? "" : std::string("sqp: ") + to_string(s);
  out.stats = st;
  return s;
}

}  // namespace liftmpc
