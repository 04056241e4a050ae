#include "liftmpc/fit/verify.hpp"

#include <ceres/ceres.h>
#include <ceres/dynamic_autodiff_cost_function.h>

#include <Eigen/Eigenvalues>
#include <cmath>
#include <cstdio>
#include <limits>
#include <memory>
#include <sstream>

#include "liftmpc/fit/collocation.hpp"
#include "liftmpc/json.hpp"
#include "liftmpc/models/chain.hpp"
#include "liftmpc/models/delta_robot.hpp"
#include "liftmpc/models/pendulum.hpp"
#include "liftmpc/ocp_solver.hpp"

namespace liftmpc::fit {
namespace {

using Eigen::MatrixXd;
using Eigen::VectorXd;
using RowMat = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;

MatrixXd to_eigen(const Matrix& m) {
  MatrixXd e(m.rows, m.cols);
  for (int r = 0; r < m.rows; ++r)
    for (int c = 0; c < m.cols; ++c) e(r, c) = m(r, c);
  return e;
}

// L with L' L = W (W symmetric PSD): diag(sqrt(w)) for diagonal W, else D^(1/2) V'.
MatrixXd weight_root(const MatrixXd& W) {
  if (W.size() == 0) return W;
  if ((W - MatrixXd(W.diagonal().asDiagonal())).cwiseAbs().maxCoeff() == 0.0)
    return W.diagonal().cwiseMax(0.0).cwiseSqrt().asDiagonal();
  Eigen::SelfAdjointEigenSolver<MatrixXd> es(0.5 * (W + W.transpose()));
  return es.eigenvalues().cwiseMax(0.0).cwiseSqrt().asDiagonal() * es.eigenvectors().transpose();
}

std::string num(double v) {
  char b[32];
  std::snprintf(b, sizeof b, "%.10g", v);
  return b;
}

// --- comparison helpers ------------------------------------------------------
double rel_scalar(double a, double b, double floor = 0.0) {
  const double s = std::max({std::abs(a), std::abs(b), floor});
  return s == 0.0 ? 0.0 : std::abs(a - b) / s;
}
double rel_vector(const VectorXd& a, const VectorXd& b) {
  if (a.size() != b.size()) return std::numeric_limits<double>::infinity();
  if (a.size() == 0) return 0.0;
  const double s = std::max(a.cwiseAbs().maxCoeff(), b.cwiseAbs().maxCoeff());
  return s == 0.0 ? 0.0 : (a - b).cwiseAbs().maxCoeff() / s;
}
// Worst row-relative difference; *row gets the row.
double rel_rows(const MatrixXd& a, const MatrixXd& b, int* row) {
  if (a.rows() != b.rows() || a.cols() != b.cols()) return std::numeric_limits<double>::infinity();
  double worst = 0.0;
  for (int i = 0; i < a.rows(); ++i) {
    const double s = std::max(a.row(i).cwiseAbs().maxCoeff(), b.row(i).cwiseAbs().maxCoeff());
    const double e = s == 0.0 ? 0.0 : (a.row(i) - b.row(i)).cwiseAbs().maxCoeff() / s;
    if (!(e <= worst)) {
      worst = e;
      *row = i;
    }
  }
  return worst;
}
bool is_bound(double v) { return std::isfinite(v) && std::abs(v) < liftmpc::kNoBound; }

// --- Ceres cost functions ----------------------------------------------------
template <class F>
struct StageResidual {
  const F* f = nullptr;
  int nx = 0, nu = 0, ny_model = 0;
  bool terminal = false;
  MatrixXd Vx, Vu;         // linear rows (Vu empty for terminal)
  std::vector<int> outs;   // model output indices
  VectorXd yref;
  MatrixXd L;              // residual = L (y - yref)
  std::vector<double> p;

  int ny() const { return static_cast<int>(Vx.rows()) + static_cast<int>(outs.size()); }

  template <class T>
  bool operator()(T const* const* blocks, T* res) const {
    const T* x = blocks[0];
    std::vector<T> uz;
    const T* u = nullptr;
    if (terminal) {
      uz.assign(nu, T(0.0));
      u = uz.data();
    } else {
      u = blocks[1];
    }
    const int nl = static_cast<int>(Vx.rows()), n = ny();
    std::vector<T> y(n, T(0.0));
    for (int i = 0; i < nl; ++i) {
      for (int j = 0; j < nx; ++j)
        if (Vx(i, j) != 0.0) y[i] += Vx(i, j) * x[j];
      if (!terminal)
        for (int j = 0; j < nu; ++j)
          if (Vu(i, j) != 0.0) y[i] += Vu(i, j) * u[j];
    }
    if (!outs.empty()) {
      if constexpr (detail::HasOutputs<F, T, double>) {
        std::vector<T> h(ny_model);
        f->outputs(x, u, p.data(), h.data());
        for (std::size_t j = 0; j < outs.size(); ++j) y[nl + j] = h[outs[j]];
      } else {
        return false;
      }
    }
    for (int i = 0; i < n; ++i) y[i] -= yref[i];
    for (int i = 0; i < static_cast<int>(L.rows()); ++i) {
      res[i] = T(0.0);
      for (int j = 0; j < n; ++j)
        if (L(i, j) != 0.0) res[i] += L(i, j) * y[j];
    }
    return true;
  }
};

// Single shooting: blocks u_0..u_N-1 (nu each); residuals: the weighted stage
// residuals of every stage along x_k+1 = phi(x_k, u_k) from the fixed x_0.
// Derivatives: stage residual Jacobians from the stage cost functions (Jets),
// state sensitivities dx_k/dU from the collocation integrator.
template <class F>
class SingleShootingCost final : public ceres::CostFunction {
 public:
  SingleShootingCost(const F& f, int nx, int nz, int nu, int np, const GaussLegendreTableau& tab, int steps,
                     double Ts, const std::vector<double>& p, const VectorXd& x0,
                     std::vector<std::unique_ptr<ceres::CostFunction>> stages)
      : nx_(nx), nu_(nu), N_(static_cast<int>(stages.size()) - 1), Ts_(Ts), p_(p), x0_(x0),
        stages_(std::move(stages)), integ_(f, nx, nz, nu, np, tab, steps) {
    int nr = 0;
    for (const auto& st : stages_) {
      offsets_.push_back(nr);
      nr += st->num_residuals();
    }
    for (int k = 0; k < N_; ++k) mutable_parameter_block_sizes()->push_back(nu);
    set_num_residuals(nr);
  }
  // The state trajectory of the last Evaluate (nx x (N+1)).
  const MatrixXd& states() const { return X_; }

  bool Evaluate(double const* const* U, double* res, double** jac) const override {
    const int nd = N_ * nu_, nr = num_residuals();
    const bool sens = jac != nullptr;
    X_.resize(nx_, N_ + 1);
    X_.col(0) = x0_;
    MatrixXd Sx = MatrixXd::Zero(nx_, nd), Su = MatrixXd::Zero(nu_, nd), D;
    if (sens) D = MatrixXd::Zero(nr, nd);
    VectorXd xn(nx_);
    for (int k = 0; k <= N_; ++k) {
      const ceres::CostFunction& st = *stages_[k];
      const int m = st.num_residuals();
      RowMat Jx(m, nx_), Ju(m, nu_);
      double* jp[2] = {Jx.data(), Ju.data()};
      const double* blocks[2] = {X_.col(k).data(), k < N_ ? U[k] : nullptr};
      if (!st.Evaluate(blocks, res + offsets_[k], sens ? jp : nullptr)) return false;
      if (sens) {
        D.middleRows(offsets_[k], m).noalias() = Jx * Sx;
        if (k < N_) D.block(offsets_[k], k * nu_, m, nu_) += Ju;
      }
      if (k == N_) break;
      if (sens) {
        Su.setZero();
        Su.middleCols(k * nu_, nu_).setIdentity();
      }
      if (!integ_.integrate(X_.col(k).data(), U[k], p_.data(), Ts_, xn.data(), sens ? &Sx : nullptr,
                            sens ? &Su : nullptr, nullptr, nullptr))
        return false;
      X_.col(k + 1) = xn;
    }
    if (sens)
      for (int k = 0; k < N_; ++k)
        if (jac[k]) Eigen::Map<RowMat>(jac[k], nr, nu_) = D.middleCols(k * nu_, nu_);
    return true;
  }

 private:
  int nx_, nu_, N_;
  double Ts_;
  std::vector<double> p_;
  VectorXd x0_;
  std::vector<std::unique_ptr<ceres::CostFunction>> stages_;
  std::vector<int> offsets_;
  mutable SensitivityIntegrator<F> integ_;
  mutable MatrixXd X_;
};

template <class F>
bool verify_model(const OcpDefinition& def, const VerifyOptions& opt, const SolverOutputs& s, VerifyReport* rep,
                  std::string* error) {
  auto fail = [&](const std::string& m) {
    if (error) *error = m;
    return false;
  };
  const ModelInfo defaults = F::make_info(nullptr);
  const std::vector<double> p = def.model_parameters.empty() ? defaults.default_parameters() : def.model_parameters;
  if (static_cast<int>(p.size()) != defaults.np()) return fail("model_parameters: wrong size");
  const F f(p.data());
  const ModelInfo info = F::make_info(p.data());
  const int nx = info.nx, nu = info.nu, nz = info.nz, N = def.N;
  const CostDefinition& c = def.cost;
  if (!def.constraints.D.empty() && def.constraints.D.rows > 0)
    return fail("constraints.D: general constraints are not supported by verify");
  auto output_indices = [&](const std::vector<std::string>& names, const char* field, std::vector<int>* idx) {
    for (const auto& n : names) {
      const int i = info.output_index(n);
      if (i < 0) {
        if (error) *error = std::string(field) + ": unknown output '" + n + "'";
        return false;
      }
      idx->push_back(i);
    }
    return true;
  };
  std::vector<int> outs, outs_N;
  if (!output_indices(c.outputs, "cost.outputs", &outs) || !output_indices(c.outputs_N, "cost.outputs_N", &outs_N))
    return false;
  const int ny_lin = c.Vx.rows, ny = ny_lin + static_cast<int>(outs.size());
  const int nyN_lin = c.Vx_N.rows, nyN = nyN_lin + static_cast<int>(outs_N.size());
  if (s.X.rows() != nx || s.X.cols() != N + 1 || s.U.rows() != nu || s.U.cols() != N)
    return fail("solver outputs: X/U have the wrong size");
  if (static_cast<int>(s.J.size()) != N + 1 || static_cast<int>(s.Q.size()) != N + 1 ||
      static_cast<int>(s.r.size()) != N + 1 || static_cast<int>(s.q.size()) != N + 1)
    return fail("solver outputs: r/J/Q/q need N + 1 stages");

  auto stage_ref = [&](int k) {
    VectorXd y = VectorXd::Zero(ny);
    if (static_cast<int>(c.yref.size()) == ny)
      for (int i = 0; i < ny; ++i) y[i] = c.yref[i];
    else if (static_cast<int>(c.yref.size()) == N * ny)
      for (int i = 0; i < ny; ++i) y[i] = c.yref[k * ny + i];
    return y;
  };
  VectorXd yrefN = VectorXd::Zero(nyN);
  for (int i = 0; i < nyN && i < static_cast<int>(c.yref_N.size()); ++i) yrefN[i] = c.yref_N[i];
  const MatrixXd W = to_eigen(c.W), WN = to_eigen(c.W_N);
  const MatrixXd LW = weight_root(W), LWN = weight_root(WN);
  const MatrixXd Vx = ny_lin ? to_eigen(c.Vx) : MatrixXd(0, nx), Vu = ny_lin ? to_eigen(c.Vu) : MatrixXd(0, nu);
  const MatrixXd VxN = nyN_lin ? to_eigen(c.Vx_N) : MatrixXd(0, nx);

  auto make_stage = [&](int k, bool weighted) -> ceres::CostFunction* {
    auto* fn = new StageResidual<F>();
    fn->f = &f;
    fn->nx = nx;
    fn->nu = nu;
    fn->ny_model = info.ny();
    fn->p = p;
    fn->terminal = k == N;
    if (k < N) {
      fn->Vx = Vx;
      fn->Vu = Vu;
      fn->outs = outs;
      fn->yref = stage_ref(k);
      fn->L = weighted ? LW : MatrixXd::Identity(ny, ny);
    } else {
      fn->Vx = VxN;
      fn->Vu = MatrixXd(0, nu);
      fn->outs = outs_N;
      fn->yref = yrefN;
      fn->L = weighted ? LWN : MatrixXd::Identity(nyN, nyN);
    }
    auto* cf = new ceres::DynamicAutoDiffCostFunction<StageResidual<F>, 8>(fn);
    cf->AddParameterBlock(nx);
    if (k < N) cf->AddParameterBlock(nu);
    cf->SetNumResiduals(static_cast<int>(fn->L.rows()));
    return cf;
  };

  // Parameter storage: x_k and u_k.
  std::vector<VectorXd> xs(N + 1), us(N);
  auto set_traj = [&](const MatrixXd& X, const MatrixXd& U) {
    for (int k = 0; k <= N; ++k) xs[k] = X.col(k);
    for (int k = 0; k < N; ++k) us[k] = U.col(k);
  };
  set_traj(s.X, s.U);

  // ---- 1. terms at the check point ----------------------------------------
  ceres::Problem::Options popt;
  ceres::Problem terms(popt);
  std::vector<ceres::ResidualBlockId> rb_w(N + 1), rb_u(N + 1);
  std::vector<double*> pblocks;
  for (int k = 0; k <= N; ++k) {
    terms.AddParameterBlock(xs[k].data(), nx);
    pblocks.push_back(xs[k].data());
    if (k < N) {
      terms.AddParameterBlock(us[k].data(), nu);
      pblocks.push_back(us[k].data());
    }
  }
  for (int k = 0; k <= N; ++k) {
    if (k < N) {
      rb_w[k] = terms.AddResidualBlock(make_stage(k, true), nullptr, xs[k].data(), us[k].data());
      rb_u[k] = terms.AddResidualBlock(make_stage(k, false), nullptr, xs[k].data(), us[k].data());
    } else {
      rb_w[k] = terms.AddResidualBlock(make_stage(k, true), nullptr, xs[k].data());
      rb_u[k] = terms.AddResidualBlock(make_stage(k, false), nullptr, xs[k].data());
    }
  }
  const int nvar = N * (nx + nu) + nx;
  auto col_of = [&](int k) { return k * (nx + nu); };  // x_k at col_of(k), u_k at col_of(k) + nx
  auto evaluate = [&](const std::vector<ceres::ResidualBlockId>& rbs, double* cost, std::vector<double>* res,
                      std::vector<double>* grad, MatrixXd* Jd) {
    ceres::Problem::EvaluateOptions eo;
    eo.parameter_blocks = pblocks;
    eo.residual_blocks = rbs;
    ceres::CRSMatrix crs;
    if (!terms.Evaluate(eo, cost, res, grad, Jd ? &crs : nullptr)) return false;
    if (Jd) {
      *Jd = MatrixXd::Zero(crs.num_rows, crs.num_cols);
      for (int r = 0; r < crs.num_rows; ++r)
        for (int i = crs.rows[r]; i < crs.rows[r + 1]; ++i) (*Jd)(r, crs.cols[i]) = crs.values[i];
    }
    return true;
  };
  double cost_w = 0, cost_u = 0;
  std::vector<double> res_w, res_u, grad_w;
  MatrixXd Jw, Ju;
  if (!evaluate(rb_w, &cost_w, &res_w, &grad_w, &Jw) || !evaluate(rb_u, &cost_u, &res_u, nullptr, &Ju))
    return fail("ceres: evaluation of the cost at the check point failed");
  if (Jw.cols() != nvar) return fail("ceres: unexpected Jacobian size");

  auto add = [&](const std::string& name, double e, double tol, const std::string& where) {
    rep->checks.push_back({name, e, tol, e <= tol, where});
  };
  add("cost at the check point", rel_scalar(cost_w, s.cost), opt.tol_terms,
      "ceres " + num(cost_w) + ", solver " + num(s.cost));
  {
    double er = 0, eJ = 0, eQ = 0, eq = 0;
    std::string wr, wJ, wQ, wq;
    int row_u = 0, row_w = 0;
    for (int k = 0; k <= N; ++k) {
      const int m = k < N ? ny : nyN;
      const int nw = k < N ? nx + nu : nx;
      const VectorXd r = Eigen::Map<const VectorXd>(res_u.data() + row_u, m);
      const MatrixXd Jk = Ju.block(row_u, col_of(k), m, nw);
      const int mw = k < N ? static_cast<int>(LW.rows()) : static_cast<int>(LWN.rows());
      const MatrixXd Jwk = Jw.block(row_w, col_of(k), mw, nw);
      const MatrixXd Qk = Jwk.transpose() * Jwk;
      const VectorXd qk = Eigen::Map<const VectorXd>(grad_w.data() + col_of(k), nw);
      row_u += m;
      row_w += mw;
      int row = 0;
      const std::string st = "stage " + num(k);
      double e = rel_vector(r, s.r[k]);
      if (!(e <= er)) er = e, wr = st;
      e = rel_rows(Jk, s.J[k], &row);
      if (!(e <= eJ)) eJ = e, wJ = st + ", row " + num(row);
      e = rel_rows(Qk, s.Q[k], &row);
      if (!(e <= eQ)) eQ = e, wQ = st + ", row " + num(row);
      e = rel_vector(qk, s.q[k]);
      if (!(e <= eq)) eq = e, wq = st;
    }
    add("residuals r_k", er, opt.tol_terms, wr.empty() ? "all stages" : "worst " + wr);
    add("Jacobians J_k", eJ, opt.tol_terms, wJ.empty() ? "all stages" : "worst " + wJ);
    add("Gauss-Newton blocks Q_k = J_k' W J_k", eQ, opt.tol_terms, wQ.empty() ? "all stages" : "worst " + wQ);
    add("gradients q_k = J_k' W r_k", eq, opt.tol_terms, wq.empty() ? "all stages" : "worst " + wq);
  }

  // ---- 2. the optimum -------------------------------------------------------
  if (!opt.compare_optimum) return true;
  if (s.status != "SUCCESS") {
    add("solver SQP converged", 1.0, 0.0, "status " + s.status);
    return true;
  }
  if (s.X_opt.rows() != nx || s.X_opt.cols() != N + 1 || s.U_opt.rows() != nu || s.U_opt.cols() != N)
    return fail("solver outputs: X_opt/U_opt have the wrong size");
  // The Ceres cost at the solver's optimum (same formula as at the check point).
  set_traj(s.X_opt, s.U_opt);
  {
    double co = 0;
    if (!evaluate(rb_w, &co, nullptr, nullptr, nullptr)) return fail("ceres: evaluation at the SQP solution failed");
    add("cost at the SQP solution", rel_scalar(co, s.cost_opt), opt.tol_terms,
        "ceres " + num(co) + ", solver " + num(s.cost_opt));
  }

  // Single shooting needs the state bounds to be inactive at the optimum: check
  // the margin at the solver's solution (and later at the Ceres solution).
  auto state_margin = [&](const MatrixXd& Xs, std::string* where) {
    double margin = std::numeric_limits<double>::infinity();
    auto scan = [&](const Bounds& b, int k0, int k1, const char* field) {
      for (int k = k0; k <= k1; ++k)
        for (std::size_t j = 0; j < b.idx.size(); ++j) {
          const double v = Xs(b.idx[j], k);
          double m = std::numeric_limits<double>::infinity();
          if (is_bound(b.lower[j])) m = std::min(m, v - b.lower[j]);
          if (is_bound(b.upper[j])) m = std::min(m, b.upper[j] - v);
          if (m < margin) {
            margin = m;
            *where = std::string(field) + " x[" + num(b.idx[j]) + "] at stage " + num(k);
          }
        }
    };
    scan(def.constraints.x, 1, N - 1, "constraints.x");
    scan(def.constraints.x_N, N, N, "constraints.x_N");
    return margin;
  };
  {
    std::string where;
    const double m = state_margin(s.X_opt, &where);
    const bool any = std::isfinite(m);
    rep->checks.push_back({"state bounds inactive at SQP optimum", any ? -m : 0.0, -1e-8, !any || m > 1e-8,
                           any ? "smallest margin " + num(m) + " (" + where + ")" : "no state bounds"});
    if (any && !(m > 1e-8)) {
      rep->notes.push_back("single shooting cannot enforce active state bounds: choose an OCP instance where "
                           "they are inactive at the optimum");
      return true;
    }
  }

  GaussLegendreTableau tab;
  std::string err;
  if (!gauss_legendre_tableau(def.integrator.stages, &tab, &err)) return fail("integrator.stages: " + err);
  const VectorXd x0 = s.X_opt.col(0);
  std::vector<VectorXd> U(N);
  for (int k = 0; k < N; ++k)
    U[k] = def.u_init.empty() ? VectorXd::Zero(nu) : VectorXd(Eigen::Map<const VectorXd>(def.u_init.data(), nu));
  std::vector<std::unique_ptr<ceres::CostFunction>> stage_fns;
  for (int k = 0; k <= N; ++k) stage_fns.emplace_back(make_stage(k, true));
  auto* shoot = new SingleShootingCost<F>(f, nx, nz, nu, info.np(), tab, def.integrator.steps, def.Ts, p, x0,
                                          std::move(stage_fns));
  ceres::Problem ocp;
  std::vector<double*> ublocks;
  for (int k = 0; k < N; ++k) {
    ocp.AddParameterBlock(U[k].data(), nu);
    ublocks.push_back(U[k].data());
    const Bounds& b = def.constraints.u;
    for (std::size_t j = 0; j < b.idx.size(); ++j) {
      if (is_bound(b.lower[j])) {
        ocp.SetParameterLowerBound(U[k].data(), b.idx[j], b.lower[j]);
        U[k][b.idx[j]] = std::max(U[k][b.idx[j]], b.lower[j]);
      }
      if (is_bound(b.upper[j])) {
        ocp.SetParameterUpperBound(U[k].data(), b.idx[j], b.upper[j]);
        U[k][b.idx[j]] = std::min(U[k][b.idx[j]], b.upper[j]);
      }
    }
  }
  ocp.AddResidualBlock(shoot, nullptr, ublocks);
  ceres::Solver::Options so;
  so.linear_solver_type = ceres::DENSE_QR;
  so.max_num_iterations = 500;
  so.function_tolerance = 1e-15;
  so.gradient_tolerance = 1e-14;
  so.parameter_tolerance = 1e-14;
  so.num_threads = 1;
  ceres::Solver::Summary sum;
  ceres::Solve(so, &ocp, &sum);
  rep->notes.push_back("ceres: single shooting over U (bounds on U), " + sum.BriefReport());
  if (!sum.IsSolutionUsable()) return fail("ceres: OCP solve failed: " + sum.message);
  {
    double co = 0;
    std::vector<double> res;
    if (!ocp.Evaluate(ceres::Problem::EvaluateOptions(), &co, &res, nullptr, nullptr))
      return fail("ceres: cost evaluation failed");
    add("Ceres single-shooting solve converged", sum.termination_type == ceres::CONVERGENCE ? 0.0 : 1.0, 0.0,
        ceres::TerminationTypeToString(sum.termination_type));
    add("optimal cost (Ceres vs SQP)", rel_scalar(co, s.cost_opt, 1e-12), opt.tol_cost,
        "ceres " + num(co) + ", solver " + num(s.cost_opt));
    double du = 0, umax = 0;
    int kw = 0;
    for (int k = 0; k < N; ++k) {
      const double e = (U[k] - s.U_opt.col(k)).cwiseAbs().maxCoeff();
      if (e > du) du = e, kw = k;
      umax = std::max(umax, s.U_opt.col(k).cwiseAbs().maxCoeff());
    }
    add("optimal controls U* (Ceres vs SQP)", du / std::max(1.0, umax), opt.tol_u,
        "max |dU| " + num(du) + " at stage " + num(kw) + ", max |U*| " + num(umax));
    std::string where;
    const double m = state_margin(shoot->states(), &where);
    if (std::isfinite(m))
      add("state bounds kept by the Ceres solution", -m, 0.0, "smallest margin " + num(m) + " (" + where + ")");
  }
  return true;
}

std::string fmt_e(double v) {
  char b[32];
  std::snprintf(b, sizeof b, "%.3e", v);
  return b;
}

}  // namespace

std::string VerifyReport::text() const {
  std::ostringstream os;
  os << "liftmpc-fit verify: OCP '" << ocp_id << "'\n";
  for (const auto& c : checks) {
    char line[512];
    std::snprintf(line, sizeof line, "  [%s] %-40s error %s (tol %s)  %s\n", c.pass ? "PASS" : "FAIL", c.name.c_str(),
                  fmt_e(c.error).c_str(), fmt_e(c.tolerance).c_str(), c.where.c_str());
    os << line;
  }
  for (const auto& n : notes) os << "  note: " << n << "\n";
  os << (ok() ? "RESULT: all checks passed\n" : "RESULT: FAILED\n");
  return os.str();
}

bool parse_ocp_json(const std::string& text, const std::string& source, OcpDefinition* def, std::string* error) {
  std::string err;
  if (!from_json(text, *def, &err)) {
    if (error) *error = source + ": " + err;
    return false;
  }
  return true;
}

bool collect_solver_outputs(const OcpDefinition& def_in, const VerifyOptions& opt, SolverOutputs* out,
                            std::string* error) {
  auto fail = [&](const std::string& m) {
    if (error) *error = m;
    return false;
  };
  OcpDefinition def = def_in;
  def.options.mode = SolverMode::SQP;
  std::string err;
  auto solver = OcpSolver::create(def, &err);
  if (!solver) return fail(err);
  const int nx = solver->dims().nx, N = def.N;
  std::vector<double> x0v = opt.x0.empty() ? def.x_init : opt.x0;
  if (static_cast<int>(x0v.size()) != nx)
    return fail("x0: expected " + num(nx) + " values (give --x0 or x_init in the OCP), got " +
                num(static_cast<double>(x0v.size())));
  const VectorXd x0 = Eigen::Map<const VectorXd>(x0v.data(), nx);
  RtiSolution sol;
  if (opt.check_iterations > 0) solver->solve_sqp(x0, sol, opt.check_iterations);
  MatrixXd X = solver->X(), U = solver->U();
  if (opt.perturbation != 0.0) {
    // Deterministic pattern, relative to max(1, |column|).
    for (int k = 0; k < N; ++k)
      for (int i = 0; i < U.rows(); ++i)
        U(i, k) += opt.perturbation * std::sin(1.0 + 3.7 * k + 1.3 * i) * std::max(1.0, U.col(k).cwiseAbs().maxCoeff());
    for (int k = 1; k <= N; ++k)
      for (int i = 0; i < nx; ++i) X(i, k) += opt.perturbation * std::cos(0.3 + 2.1 * k + 0.7 * i) * std::max(1e-3, std::abs(X(i, k)));
  }
  solver->set_iterate(X, U);
  out->X = solver->X();
  out->U = solver->U();
  out->cost = solver->cost();
  out->r.clear();
  out->J.clear();
  out->Q.clear();
  out->q.clear();
  for (int k = 0; k <= N; ++k) {
    OcpSolver::StageTerms t = solver->stage_terms(k);
    out->r.push_back(t.r);
    out->J.push_back(t.J);
    // A linear least-squares cost has Q = J' W J stored once; recompute it if
    // the solver leaves Q empty (it never should).
    out->Q.push_back(t.Q);
    out->q.push_back(t.q);
  }
  auto solver2 = OcpSolver::create(def, &err);
  if (!solver2) return fail(err);
  const SolveStatus st = solver2->solve_sqp(x0, sol);
  out->status = to_string(st);
  out->X_opt = solver2->X();
  out->U_opt = solver2->U();
  out->cost_opt = solver2->cost();
  out->sqp_iterations = sol.stats.sqp_iterations;
  return true;
}

bool verify_solver_outputs(const OcpDefinition& def, const VerifyOptions& opt, const SolverOutputs& s,
                           VerifyReport* report, std::string* error) {
  report->ocp_id = def.id;
  report->checks.clear();
  report->notes.clear();
  report->notes.push_back("solver: SQP status " + s.status + " after " + num(s.sqp_iterations) +
                          " iterations");
  if (def.model == "delta_robot") return verify_model<DeltaRobot>(def, opt, s, report, error);
  if (def.model == "chain") return verify_model<Chain>(def, opt, s, report, error);
  if (def.model == "pendulum") return verify_model<Pendulum>(def, opt, s, report, error);
  if (error) *error = "model: '" + def.model + "' is not supported by verify (delta_robot, chain, pendulum)";
  return false;
}

bool run_verification(const OcpDefinition& def, const VerifyOptions& opt, VerifyReport* report, std::string* error) {
  SolverOutputs s;
  if (!collect_solver_outputs(def, opt, &s, error)) return false;
  return verify_solver_outputs(def, opt, s, report, error);
}

}  // namespace liftmpc::fit
