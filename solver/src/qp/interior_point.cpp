// Primal-dual interior point method with Mehrotra's predictor-corrector
// (Mehrotra 1992; the QP form as in Nocedal & Wright, "Numerical
// Optimization", 2nd ed., section 16.6), dense normal equations.
//
// Every finite side of lb <= c'z <= ub becomes G_i z - b_i = s_i >= 0 with
// G_i = +c' (lower, b_i = lb) or -c' (upper, b_i = -ub), multiplier lam_i >= 0;
// equalities (lb == ub) become E z = e with a free multiplier nu. Residuals
//   r_d = H z + g - G' lam + E' nu,   r_p = G z - b - s,   r_e = E z - e,
// Newton step with D = Lam S^{-1}:
//   (H + G' D G) dz + E' dnu = -r_d - G' S^{-1} (r_c + Lam r_p),  E dz = -r_e,
//   ds = G dz + r_p,  dlam = -S^{-1} (r_c + Lam ds),
// the equalities eliminated with the Schur complement E K^{-1} E'.
// One Cholesky of K = H + G' D G per iteration (the bound rows add to the
// diagonal, the general rows A' D_A A), used twice (predictor and corrector).
#include <algorithm>
#include <cmath>
#include <limits>

#include "qp_internal.hpp"

namespace liftmpc::qp_detail {

namespace {
/// Relative tolerance on stationarity, primal residual and mean complementarity.
constexpr double kIpTol = 1e-11;
/// Accepted when the iteration cannot continue (breakdown, iteration limit).
constexpr double kIpAcceptTol = 1e-9;
/// Multipliers beyond this (relative to the data) with the primal residual still
/// large: the constraints are declared infeasible.
constexpr double kIpInfeasibleLam = 1e13;
constexpr int kIpMaxIter = 200;
/// Below this merit the active set guessed from lam > s is tried (polish /
/// crossover: one equality-constrained solve); accepted if its KKT residual is
/// below kIpPolishTol (relative), which usually ends the iteration early.
constexpr double kIpPolishTry = 1e-5;
constexpr double kIpPolishTol = 1e-10;
constexpr double kFractionToBoundary = 0.995;

double max_step(const Eigen::VectorXd& x, const Eigen::VectorXd& dx, int p) {
  double a = 1.0;
  for (int i = 0; i < p; ++i) {
    if (dx[i] < 0) a = std::min(a, -x[i] / dx[i]);
  }
  return a;
}
}  // namespace

void InteriorPointSolver::resize(int n, int m) {
  n_ = n;
  m_ = m;
  const int pmax = 2 * (n + m), emax = n + m;
  ik_.assign(static_cast<std::size_t>(pmax), 0);
  isg_.assign(static_cast<std::size_t>(pmax), 0);
  ek_.assign(static_cast<std::size_t>(emax), 0);
  for (Eigen::VectorXd* v : {&ib_, &s_, &lam_, &ds_, &dlam_, &ds_aff_, &dlam_aff_, &rp_, &rc_, &v_, &Gz_})
    v->setZero(pmax);
  for (Eigen::VectorXd* v : {&eb_, &nu_, &dnu_, &re_, &tmpe_}) v->setZero(emax);
  for (Eigen::VectorXd* v : {&rd_, &rhs_, &dz_, &tmpn_}) v->setZero(n);
  Az_.setZero(m);
  drow_.setZero(m);
  wrow_.setZero(m);
  K_.setZero(n, n);
  E_.setZero(emax, n);
  M_.setZero(n, emax);
  S_.setZero(emax, emax);
  P_.setZero(emax, n);
  for (Eigen::VectorXd* v : {&zbest_, &pz_, &pyb_, &pw_}) v->setZero(n);
  for (Eigen::VectorXd* v : {&lambest_, &sbest_}) v->setZero(pmax);
  nubest_.setZero(emax);
  py_.setZero(emax);
  pyA_.setZero(m);
  pwm_.setZero(m);
  pk_.assign(static_cast<std::size_t>(emax), 0);
}


bool InteriorPointSolver::polish(const QpData& data, const QpBounds& b, Eigen::VectorXd& z, Eigen::VectorXd& yb,
                                 Eigen::VectorXd& yA, double tol) {
  const int n = n_, m = m_;
  // Guessed active set: equalities and the sides with lam > s; at most one side per constraint.
  int q = 0;
  for (int e = 0; e < ne_ && q < n; ++e) pk_[q++] = ek_[e];
  for (int i = 0; i < p_; ++i) {
    if (lam_[i] > s_[i]) {
      if (q >= n) return false;  // more than n: degenerate, keep the interior point
      pk_[q++] = isg_[i] > 0 ? ik_[i] : -1 - ik_[i];  // encode the side: >= 0 lower, < 0 upper
    }
  }
  auto kof = [](int code) { return code >= 0 ? code : -1 - code; };
  auto bval = [&](int j) {
    const int code = pk_[j], k = kof(code);
    return code >= 0 ? b.lo(k, n) : b.up(k, n);
  };
  // P = C_A J0; (P P') y = -(b_A + P J0' g); z = -J0 (J0' g + P' y).
  const Eigen::Map<const Eigen::VectorXd> g(b.g, n);
  pw_.noalias() = data.J0.transpose() * g;
  for (int j = 0; j < q; ++j) {
    const int k = kof(pk_[j]);
    if (k < n) {
      P_.row(j) = data.J0.row(k);
    } else {
      P_.row(j).noalias() = data.At.col(k - n).transpose() * data.J0;
    }
  }
  auto S = S_.topLeftCorner(q, q);
  for (int f = 0; f < q; ++f)
    for (int e = f; e < q; ++e) S(e, f) = P_.row(e).dot(P_.row(f));
  if (q > 0 && !cholesky_in_place(S, 1e-13)) return false;
  auto y = py_.head(q);
  for (int j = 0; j < q; ++j) y[j] = -(bval(j) + P_.row(j).dot(pw_));
  if (q > 0) {
    S.triangularView<Eigen::Lower>().solveInPlace(y);
    S.triangularView<Eigen::Lower>().adjoint().solveInPlace(y);
    pw_.noalias() += P_.topRows(q).transpose() * y;
  }
  pz_.noalias() = -data.J0 * pw_;
  pyb_.setZero();
  pyA_.setZero();
  const double ytol = 1e-9 * (1 + (q > 0 ? y.lpNorm<Eigen::Infinity>() : 0.0));
  for (int j = 0; j < q; ++j) {
    const int code = pk_[j], k = kof(code);
    const bool eq = j < ne_;
    // sign: lower side needs y <= 0, upper side y >= 0
    if (!eq && ((code >= 0 && y[j] > 0) || (code < 0 && y[j] < 0))) {
      // weakly active (multiplier ~ 0 with the wrong sign): leave it at zero, the
      // KKT residual below decides whether the point is acceptable
      if (std::abs(y[j]) > ytol) return false;
      y[j] = 0;
    }
    if (k < n) {
      pyb_[k] = y[j];
    } else {
      pyA_[k - n] = y[j];
    }
  }
  const Eigen::Map<const Eigen::VectorXd> lb(b.lb, n), ub(b.ub, n), lbA(b.lbA, m), ubA(b.ubA, m);
  const double r_new = kkt_residual_ws(data.H, g, data.A, lb, ub, lbA, ubA, pz_, pyb_, pyA_, pw_, pwm_);
  if (!(r_new <= tol)) return false;
  z = pz_;
  yb = pyb_;
  yA = pyA_;
  return true;
}

void InteriorPointSolver::compute_G(const QpData& data, const Eigen::VectorXd& x, Eigen::VectorXd& out) {
  if (m_ > 0) Az_.noalias() = data.A * x;
  for (int i = 0; i < p_; ++i) {
    const int k = ik_[i];
    out[i] = isg_[i] * (k < n_ ? x[k] : Az_[k - n_]);
  }
}

void InteriorPointSolver::apply_Gt(const QpData& data, const Eigen::VectorXd& v, Eigen::VectorXd& out) {
  if (m_ > 0) wrow_.setZero();
  for (int i = 0; i < p_; ++i) {
    const int k = ik_[i];
    if (k < n_) {
      out[k] -= isg_[i] * v[i];
    } else {
      wrow_[k - n_] += isg_[i] * v[i];
    }
  }
  if (m_ > 0) out.noalias() -= data.At * wrow_;
}

bool InteriorPointSolver::factorize(const QpData& data) {
  K_ = data.H;
  if (m_ > 0) drow_.setZero();
  bool any_row = false;
  for (int i = 0; i < p_; ++i) {
    const int k = ik_[i];
    const double d = lam_[i] / s_[i];
    if (k < n_) {
      K_(k, k) += d;
    } else {
      drow_[k - n_] += d;
      any_row = true;
    }
  }
  if (any_row) {
    // Lower triangle of A' D_A A as rank-1 updates (rows of A are columns of At;
    // zeros, e.g. the block-triangular structure of condensed MPC, are skipped).
    // Eigen's GEMM would allocate its blocking workspace for dynamic sizes.
    const int n = n_;
    for (int i = 0; i < m_; ++i) {
      const double di = drow_[i];
      if (di == 0) continue;
      const auto a = data.At.col(i);
      for (int c = 0; c < n; ++c) {
        const double f = di * a[c];
        if (f != 0) K_.col(c).tail(n - c).noalias() += f * a.tail(n - c);
      }
    }
  }
  if (!cholesky_in_place(K_, 0.0)) return false;
  if (ne_ > 0) {
    auto M = M_.leftCols(ne_);
    M = E_.topRows(ne_).transpose();
    for (int e = 0; e < ne_; ++e) {
      K_.triangularView<Eigen::Lower>().solveInPlace(M.col(e));
      K_.triangularView<Eigen::Lower>().adjoint().solveInPlace(M.col(e));
    }
    auto S = S_.topLeftCorner(ne_, ne_);
    for (int f = 0; f < ne_; ++f)
      for (int e = f; e < ne_; ++e) S(e, f) = E_.row(e).dot(M.col(f));
    double dmax = 0;
    for (int e = 0; e < ne_; ++e) dmax = std::max(dmax, S(e, e));
    for (int e = 0; e < ne_; ++e) S(e, e) += 1e-14 * dmax;  // dependent equality rows
    if (!cholesky_in_place(S, 1e-300)) return false;
  }
  return true;
}

void InteriorPointSolver::solve_newton(const QpData& data) {
  for (int i = 0; i < p_; ++i) v_[i] = (rc_[i] + lam_[i] * rp_[i]) / s_[i];
  rhs_ = -rd_;
  apply_Gt(data, v_, rhs_);
  dz_ = rhs_;
  K_.triangularView<Eigen::Lower>().solveInPlace(dz_);
  K_.triangularView<Eigen::Lower>().adjoint().solveInPlace(dz_);
  if (ne_ > 0) {
    auto dnu = dnu_.head(ne_);
    dnu.noalias() = E_.topRows(ne_) * dz_;
    dnu += re_.head(ne_);
    const auto S = S_.topLeftCorner(ne_, ne_);
    S.triangularView<Eigen::Lower>().solveInPlace(dnu);
    S.triangularView<Eigen::Lower>().adjoint().solveInPlace(dnu);
    dz_.noalias() -= M_.leftCols(ne_) * dnu;
  }
  compute_G(data, dz_, ds_);
  for (int i = 0; i < p_; ++i) {
    ds_[i] += rp_[i];
    dlam_[i] = -(rc_[i] + lam_[i] * ds_[i]) / s_[i];
  }
}

QpStatus InteriorPointSolver::solve(const QpData& data, const QpBounds& b, const QpOptions& opt, Eigen::VectorXd& z,
                                    Eigen::VectorXd& yb, Eigen::VectorXd& yA, QpInfo& info) {
  const int n = n_, m = m_;
  p_ = 0;
  ne_ = 0;
  double bscale = 1;
  for (int k = 0; k < n + m; ++k) {
    const double lo = b.lo(k, n), up = b.up(k, n);
    if (lo == up && has_lower(lo)) {
      ek_[ne_] = k;
      eb_[ne_] = lo;
      if (k < n) {
        E_.row(ne_).setZero();
        E_(ne_, k) = 1;
      } else {
        E_.row(ne_) = data.A.row(k - n);
      }
      ++ne_;
      bscale = std::max(bscale, std::abs(lo));
      continue;
    }
    if (has_lower(lo)) {
      ik_[p_] = k;
      isg_[p_] = 1;
      ib_[p_] = lo;
      ++p_;
      bscale = std::max(bscale, std::abs(lo));
    }
    if (has_upper(up)) {
      ik_[p_] = k;
      isg_[p_] = -1;
      ib_[p_] = -up;
      ++p_;
      bscale = std::max(bscale, std::abs(up));
    }
  }
  const Eigen::Map<const Eigen::VectorXd> g(b.g, n);
  const double gscale = 1 + g.lpNorm<Eigen::Infinity>();

  // Start: the equality-constrained minimizer (lam = 0), then s = max(G z - b, 1), lam = 1.
  for (int i = 0; i < p_; ++i) {
    s_[i] = 1;
    lam_[i] = 0;
    rp_[i] = 0;
    rc_[i] = 0;
  }
  if (!factorize(data)) return QpStatus::NUMERICAL_ERROR;
  rd_ = g;
  if (ne_ > 0) re_.head(ne_) = -eb_.head(ne_);
  solve_newton(data);
  z = dz_;
  if (ne_ > 0) {
    nu_.head(ne_) = dnu_.head(ne_);
    // The equalities alone are linear: one Newton step satisfies them unless they
    // are inconsistent (the regularized Schur complement then leaves a residual).
    re_.head(ne_).noalias() = E_.topRows(ne_) * z;
    re_.head(ne_) -= eb_.head(ne_);
    if (re_.head(ne_).lpNorm<Eigen::Infinity>() > 1e-6 * bscale * (1 + z.lpNorm<Eigen::Infinity>())) {
      info.iterations = 0;
      return QpStatus::INFEASIBLE;
    }
  }
  compute_G(data, z, Gz_);
  for (int i = 0; i < p_; ++i) {
    s_[i] = std::max(Gz_[i] - ib_[i], 1.0);
    lam_[i] = 1;
  }

  const int max_iter = std::min(opt.max_iterations, kIpMaxIter);
  int it = 0;
  QpStatus status = QpStatus::MAX_ITERATIONS;
  double best_merit = std::numeric_limits<double>::infinity();
  auto polished_active = [&]() {
    int c = 0;
    for (int i = 0; i < n; ++i) c += yb[i] != 0;
    for (int i = 0; i < m; ++i) c += yA[i] != 0;
    return c;
  };
  int best_it = 0;
  bool best_is_current = false;
  for (;; ++it) {
    // Residuals.
    compute_G(data, z, Gz_);
    rd_.noalias() = data.H * z;
    const double hz = rd_.lpNorm<Eigen::Infinity>();
    rd_ += g;
    apply_Gt(data, lam_, rd_);
    if (ne_ > 0) {
      rd_.noalias() += E_.topRows(ne_).transpose() * nu_.head(ne_);
      re_.head(ne_).noalias() = E_.topRows(ne_) * z;
      re_.head(ne_) -= eb_.head(ne_);
    }
    double rpn = 0, mu = 0, lmax = 0, cmax = 0;
    for (int i = 0; i < p_; ++i) {
      rp_[i] = Gz_[i] - ib_[i] - s_[i];
      rpn = std::max(rpn, std::abs(rp_[i]));
      mu += s_[i] * lam_[i];
      lmax = std::max(lmax, lam_[i]);
      // complementarity measured with the true slack, as qp_kkt_residual() does
      cmax = std::max(cmax, lam_[i] * std::abs(Gz_[i] - ib_[i]));
    }
    if (ne_ > 0) rpn = std::max(rpn, re_.head(ne_).lpNorm<Eigen::Infinity>());
    mu = p_ > 0 ? mu / p_ : 0;
    const double rdn = rd_.lpNorm<Eigen::Infinity>();
    if (!std::isfinite(rdn) || !std::isfinite(rpn) || !std::isfinite(mu)) {
      status = QpStatus::NUMERICAL_ERROR;
      break;
    }
    const double dscale = std::max(gscale, hz);
    if (rdn <= kIpTol * dscale && rpn <= kIpTol * bscale && cmax <= kIpTol * dscale) {
      status = QpStatus::OPTIMAL;
      best_is_current = true;
      break;
    }
    // The normal equations lose accuracy as D = Lam / S spans more orders of
    // magnitude: keep the best iterate, return it when the iteration stalls or
    // breaks down and it is good enough.
    const double merit = std::max({rdn / dscale, rpn / bscale, cmax / dscale});
    if (merit < best_merit) {
      best_merit = merit;
      best_it = it;
      best_is_current = true;
      zbest_ = z;
      sbest_.head(p_) = s_.head(p_);
      lambest_.head(p_) = lam_.head(p_);
      if (ne_ > 0) nubest_.head(ne_) = nu_.head(ne_);
    } else {
      best_is_current = false;
    }
    if (merit <= kIpPolishTry && polish(data, b, z, yb, yA, kIpPolishTol * dscale)) {
      info.iterations = it;
      info.active_constraints = polished_active();
      return QpStatus::OPTIMAL;
    }
    const bool acceptable = best_merit <= kIpAcceptTol;
    if (acceptable && it - best_it >= 4) {
      status = QpStatus::OPTIMAL;
      break;
    }
    if (lmax > kIpInfeasibleLam * dscale && rpn > std::sqrt(kIpTol) * bscale) {
      status = QpStatus::INFEASIBLE;
      break;
    }
    if (it >= max_iter) {
      if (acceptable) status = QpStatus::OPTIMAL;
      break;
    }
    if (!factorize(data)) {
      status = acceptable ? QpStatus::OPTIMAL : QpStatus::NUMERICAL_ERROR;
      break;
    }
    // Predictor (affine scaling).
    for (int i = 0; i < p_; ++i) rc_[i] = s_[i] * lam_[i];
    solve_newton(data);
    const double a_aff = std::min(max_step(s_, ds_, p_), max_step(lam_, dlam_, p_));
    double mu_aff = 0;
    for (int i = 0; i < p_; ++i) mu_aff += (s_[i] + a_aff * ds_[i]) * (lam_[i] + a_aff * dlam_[i]);
    mu_aff = p_ > 0 ? mu_aff / p_ : 0;
    const double sigma = mu > 0 ? std::pow(mu_aff / mu, 3) : 0;
    // Corrector.
    for (int i = 0; i < p_; ++i) rc_[i] = s_[i] * lam_[i] + ds_[i] * dlam_[i] - sigma * mu;
    solve_newton(data);
    double amax = std::min(max_step(s_, ds_, p_), max_step(lam_, dlam_, p_));
    if (amax < 0.5 * a_aff) {
      // The second-order term hurts (it can make the iteration cycle): centered step without it.
      for (int i = 0; i < p_; ++i) rc_[i] = s_[i] * lam_[i] - std::max(sigma, 0.1) * mu;
      solve_newton(data);
      amax = std::min(max_step(s_, ds_, p_), max_step(lam_, dlam_, p_));
    }
    double a = std::min(1.0, kFractionToBoundary * amax);
    // Safeguard: Mehrotra's second-order term can raise the complementarity
    // (and make the iteration cycle); backtrack until mu decreases.
    for (int bt = 0; bt < 20 && rpn <= 1e-6 * bscale; ++bt) {
      double mu_new = 0;
      for (int i = 0; i < p_; ++i) mu_new += (s_[i] + a * ds_[i]) * (lam_[i] + a * dlam_[i]);
      mu_new = p_ > 0 ? mu_new / p_ : 0;
      if (mu_new <= (1 - 0.01 * a) * mu) break;
      a *= 0.5;
    }
    z.noalias() += a * dz_;
    for (int i = 0; i < p_; ++i) {
      s_[i] += a * ds_[i];
      lam_[i] += a * dlam_[i];
    }
    if (ne_ > 0) nu_.head(ne_) += a * dnu_.head(ne_);
  }
  info.iterations = it;
  if (status != QpStatus::OPTIMAL) return status;
  if (!best_is_current) {
    z = zbest_;
    s_.head(p_) = sbest_.head(p_);
    lam_.head(p_) = lambest_.head(p_);
    if (ne_ > 0) nu_.head(ne_) = nubest_.head(ne_);
  }

  yb.setZero();
  yA.setZero();
  int active = 0;
  for (int i = 0; i < p_; ++i) {
    const int k = ik_[i];
    const double y = -isg_[i] * lam_[i];
    if (k < n) {
      yb[k] += y;
    } else {
      yA[k - n] += y;
    }
    if (lam_[i] > s_[i]) ++active;
  }
  for (int e = 0; e < ne_; ++e) {
    const int k = ek_[e];
    if (k < n) {
      yb[k] += nu_[e];
    } else {
      yA[k - n] += nu_[e];
    }
  }
  info.active_constraints = active + ne_;
  return QpStatus::OPTIMAL;
}

}  // namespace liftmpc::qp_detail
