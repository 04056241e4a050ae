// Dual active-set method of Goldfarb and Idnani (Math. Programming 27, 1983,
// "A numerically stable dual method for solving strictly convex quadratic
// programs"), written from the paper's description:
//
//  * constraints are handled in the form n' z >= b: the lower side of
//    lb <= c'z <= ub is (n, b) = (c, lb), the upper side (-c, -ub); a pair is
//    never active on both sides, an equality (lb == ub) is added first and
//    never dropped (free multiplier);
//  * the method keeps J = L^{-T} Q and R with J' N = [R; 0] for the active
//    normals N (L L' = H), so that the primal step is J2 J2' n+ and the dual
//    step R^{-1} J1' n+; adding / dropping a constraint updates J and R with
//    Givens rotations (the paper's numerically stable variant);
//  * it starts from the unconstrained minimum -H^{-1} g (J = L^{-T} comes
//    from set_hessian()), repeatedly adds the most violated constraint
//    (violation divided by the row norm), takes partial steps that drop a
//    constraint whose multiplier reaches zero, and reports INFEASIBLE when a
//    violated constraint has neither a primal step nor a droppable
//    multiplier (the paper's infeasibility test).
#include <algorithm>
#include <cmath>
#include <limits>

#include "qp_internal.hpp"

namespace liftmpc::qp_detail {

namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();
/// ||J2' n||^2 below this fraction of ||J' n||^2: n lies in the span of the active normals.
constexpr double kDependentTol = 1e-20;

/// Rotate columns x, y of length len: x <- c x + s y, y <- c y - s x.
inline void rotate(double* x, double* y, Eigen::Index len, double c, double s) {
  for (Eigen::Index i = 0; i < len; ++i) {
    const double xi = x[i], yi = y[i];
    x[i] = c * xi + s * yi;
    y[i] = c * yi - s * xi;
  }
}

/// Givens rotation with c a + s b = h, -s a + c b = 0.
inline void givens(double a, double b, double& c, double& s, double& h) {
  h = std::hypot(a, b);
  if (h == 0) {
    c = 1;
    s = 0;
  } else {
    c = a / h;
    s = b / h;
  }
}

}  // namespace

void ActiveSetSolver::resize(int n, int m) {
  n_ = n;
  m_ = m;
  J_.setZero(n, n);
  R_.setZero(n, n);
  d_.setZero(n);
  zstep_.setZero(n);
  r_.setZero(n);
  u_.setZero(n + 1);
  Az_.setZero(m);
  tmp_.setZero(n);
  tmp2_.setZero(n);
  act_.assign(static_cast<std::size_t>(n) + 1, 0);
  sgn_.assign(static_cast<std::size_t>(n) + 1, 0);
  iseq_.assign(static_cast<std::size_t>(n) + 1, 0);
  state_.assign(static_cast<std::size_t>(n + m), 0);
  warm_act_.assign(static_cast<std::size_t>(n) + 1, 0);
  warm_sgn_.assign(static_cast<std::size_t>(n) + 1, 0);
  warm_q_ = 0;
  warm_prepared_ = false;
  q_ = 0;
}

void ActiveSetSolver::reset_factor(const QpData& data) {
  J_ = data.J0;  // same size: a copy, no allocation
  q_ = 0;
}

double ActiveSetSolver::normal_dot(const QpData& data, int k, const Eigen::VectorXd& v) const {
  return k < n_ ? v[k] : data.At.col(k - n_).dot(v);
}

void ActiveSetSolver::compute_d(const QpData& data, int k, int sign) {
  if (k < n_) {
    d_ = J_.row(k).transpose();
  } else {
    d_.noalias() = J_.transpose() * data.At.col(k - n_);
  }
  if (sign < 0) d_ = -d_;
}

void ActiveSetSolver::compute_step() {
  const int q = q_, t = n_ - q_;
  if (t > 0) {
    zstep_.noalias() = J_.rightCols(t) * d_.tail(t);
  } else {
    zstep_.setZero();
  }
  if (q > 0) {
    r_.head(q) = d_.head(q);
    R_.topLeftCorner(q, q).triangularView<Eigen::Upper>().solveInPlace(r_.head(q));
  }
}

bool ActiveSetSolver::add_active(int k, int sign, bool eq) {
  // Rotate d_ = J' n into (d_0..d_q, 0, ..., 0), applying the same rotations to J.
  for (int i = n_ - 1; i > q_; --i) {
    if (d_[i] == 0) continue;
    double c, s, h;
    givens(d_[i - 1], d_[i], c, s, h);
    d_[i - 1] = h;
    d_[i] = 0;
    rotate(J_.col(i - 1).data(), J_.col(i).data(), n_, c, s);
  }
  if (q_ >= n_ || d_[q_] == 0) return false;
  R_.col(q_).head(q_ + 1) = d_.head(q_ + 1);
  act_[q_] = k;
  sgn_[q_] = sign;
  iseq_[q_] = eq ? 1 : 0;
  ++q_;
  return true;
}

void ActiveSetSolver::drop_active(int j) {
  const int q = q_;
  for (int c = j; c < q - 1; ++c) {
    R_.col(c).head(c + 2) = R_.col(c + 1).head(c + 2);
    act_[c] = act_[c + 1];
    sgn_[c] = sgn_[c + 1];
    iseq_[c] = iseq_[c + 1];
    u_[c] = u_[c + 1];
  }
  // R is now upper Hessenberg in columns j..q-2: restore the triangle.
  for (int c = j; c < q - 1; ++c) {
    double cs, sn, h;
    givens(R_(c, c), R_(c + 1, c), cs, sn, h);
    R_(c, c) = h;
    R_(c + 1, c) = 0;
    for (int k = c + 1; k < q - 1; ++k) {
      const double a = R_(c, k), b = R_(c + 1, k);
      R_(c, k) = cs * a + sn * b;
      R_(c + 1, k) = cs * b - sn * a;
    }
    rotate(J_.col(c).data(), J_.col(c + 1).data(), n_, cs, sn);
  }
  R_.col(q - 1).setZero();
  --q_;
}

void ActiveSetSolver::polish(const QpData& /*data*/, const QpBounds& b, Eigen::VectorXd& z) {
  // With J' N = [R; 0] and N' z = b_act:  w = R^{-T} b_act, u = R^{-1}(w + J1' g),
  // z = J1 w - J2 J2' g  (stationarity H z + g = N u holds exactly).
  const int q = q_, t = n_ - q_;
  const Eigen::Map<const Eigen::VectorXd> g(b.g, n_);
  tmp2_.noalias() = J_.transpose() * g;
  if (q > 0) {
    for (int j = 0; j < q; ++j) tmp_[j] = bvalue(b, j);
    R_.topLeftCorner(q, q).triangularView<Eigen::Upper>().transpose().solveInPlace(tmp_.head(q));
    u_.head(q) = tmp_.head(q) + tmp2_.head(q);
    R_.topLeftCorner(q, q).triangularView<Eigen::Upper>().solveInPlace(u_.head(q));
    z.noalias() = J_.leftCols(q) * tmp_.head(q);
  } else {
    z.setZero();
  }
  if (t > 0) z.noalias() -= J_.rightCols(t) * tmp2_.tail(t);
}

void ActiveSetSolver::prepare_warm(const QpData& data) {
  warm_prepared_ = false;
  if (!data.hessian_ok || !data.constraints_ok || warm_q_ == 0) return;
  reset_factor(data);
  for (int j = 0; j < warm_q_; ++j) {
    compute_d(data, warm_act_[j], warm_sgn_[j]);
    const double dn = d_.squaredNorm();
    const double d2 = d_.tail(n_ - q_).squaredNorm();
    if (!(d2 > kDependentTol * dn)) continue;  // dependent with the new data: leave it out
    add_active(warm_act_[j], warm_sgn_[j], false);
  }
  warm_prepared_ = true;
}

QpStatus ActiveSetSolver::solve(const QpData& data, const QpBounds& b, const QpOptions& opt, Eigen::VectorXd& z,
                                Eigen::VectorXd& yb, Eigen::VectorXd& yA, QpInfo& info) {
  const int n = n_, m = m_;
  const double tol = opt.feasibility_tol;
  const Eigen::Map<const Eigen::VectorXd> g(b.g, n);
  std::fill(state_.begin(), state_.end(), 0);
  int iters = 0;
  auto is_eq = [&](int k) {
    const double lo = b.lo(k, n), up = b.up(k, n);
    return lo == up && has_lower(lo);
  };

  bool warm = opt.warm_start && warm_prepared_ && q_ > 0;
  if (warm) {
    // Entries whose side has disappeared go; equality flags follow the new bounds.
    for (int j = q_ - 1; j >= 0; --j) {
      const int k = act_[j];
      const bool ok = sgn_[j] > 0 ? has_lower(b.lo(k, n)) : has_upper(b.up(k, n));
      if (!ok) {
        drop_active(j);
      } else {
        iseq_[j] = is_eq(k) ? 1 : 0;
      }
    }
    for (int j = 0; j < q_; ++j) state_[act_[j]] = 1;
    for (int k = 0; k < n + m && warm; ++k) {
      if (state_[k] == 0 && is_eq(k)) warm = false;  // a new equality: start cold
    }
    if (warm) {
      // Drop the most negative multiplier until the start is dual feasible
      // (the empty set always is): then z is the minimizer on the active set
      // with u >= 0, a valid Goldfarb-Idnani iterate.
      for (;;) {
        polish(data, b, z);
        int worst = -1;
        double umin = 0;
        for (int j = 0; j < q_; ++j) {
          if (!iseq_[j] && u_[j] < umin) {
            umin = u_[j];
            worst = j;
          }
        }
        if (worst < 0) break;
        state_[act_[worst]] = 0;
        drop_active(worst);
      }
    } else {
      std::fill(state_.begin(), state_.end(), 0);
    }
  }
  if (!warm) {
    reset_factor(data);
    // Unconstrained minimum z = -J0 J0' g.
    tmp2_.noalias() = J_.transpose() * g;
    z.noalias() = -J_ * tmp2_;
    // Equalities first, full steps (their multipliers are free).
    for (int k = 0; k < n + m; ++k) {
      if (!is_eq(k)) continue;
      const double bk = b.lo(k, n);
      const double ck = normal_dot(data, k, z);
      const int sign = ck < bk ? 1 : -1;
      const double slack = sign > 0 ? ck - bk : bk - ck;  // <= 0
      compute_d(data, k, sign);
      compute_step();
      const double dn = d_.squaredNorm();
      const double dz2 = d_.tail(n - q_).squaredNorm();
      const double scale = k < n ? 1.0 : data.anorm[k - n];
      if (!(dz2 > kDependentTol * dn)) {
        if (std::abs(slack) <= tol * std::max({1.0, std::abs(bk), scale * z.lpNorm<Eigen::Infinity>()})) {
          state_[k] = 2;  // redundant equality
          continue;
        }
        return QpStatus::INFEASIBLE;
      }
      const double t = -slack / dz2;
      z.noalias() += t * zstep_;
      if (q_ > 0) u_.head(q_).noalias() -= t * r_.head(q_);
      u_[q_] = t;
      if (!add_active(k, sign, true)) return QpStatus::NUMERICAL_ERROR;
      state_[k] = 1;
      ++iters;
    }
  }

  for (;;) {
    if (iters >= opt.max_iterations) {
      info.iterations = iters;
      return QpStatus::MAX_ITERATIONS;
    }
    // Most violated constraint, violation measured in the distance c'z - bound / |c|.
    int p = -1, psign = 0;
    double best = 0;
    for (int k = 0; k < n; ++k) {
      if (state_[k]) continue;
      const double lo = b.lb[k], up = b.ub[k];
      if (has_lower(lo) && lo - z[k] > tol * std::max(1.0, std::abs(lo)) && lo - z[k] > best) {
        best = lo - z[k];
        p = k;
        psign = 1;
      } else if (has_upper(up) && z[k] - up > tol * std::max(1.0, std::abs(up)) && z[k] - up > best) {
        best = z[k] - up;
        p = k;
        psign = -1;
      }
    }
    if (m > 0) {
      Az_.noalias() = data.A * z;
      for (int i = 0; i < m; ++i) {
        const int k = n + i;
        if (state_[k]) continue;
        const double lo = b.lbA[i], up = b.ubA[i], an = data.anorm[i];
        if (!(an > 0)) continue;
        if (has_lower(lo) && lo - Az_[i] > tol * std::max(1.0, std::abs(lo)) && (lo - Az_[i]) / an > best) {
          best = (lo - Az_[i]) / an;
          p = k;
          psign = 1;
        } else if (has_upper(up) && Az_[i] - up > tol * std::max(1.0, std::abs(up)) && (Az_[i] - up) / an > best) {
          best = (Az_[i] - up) / an;
          p = k;
          psign = -1;
        }
      }
    }
    if (p < 0) break;  // primal feasible: optimal

    const double bp = psign > 0 ? b.lo(p, n) : -b.up(p, n);
    double slack = psign * normal_dot(data, p, z) - bp;  // < 0
    double up = 0;                                        // multiplier of p
    for (;;) {
      compute_d(data, p, psign);
      compute_step();
      // t1: largest dual step keeping the inequality multipliers >= 0.
      double t1 = kInf;
      int l = -1;
      for (int j = 0; j < q_; ++j) {
        if (!iseq_[j] && r_[j] > 0) {
          const double tj = u_[j] / r_[j];
          if (tj < t1) {
            t1 = tj;
            l = j;
          }
        }
      }
      const double dn = d_.squaredNorm();
      const double dz2 = d_.tail(n - q_).squaredNorm();
      const double t2 = dz2 > kDependentTol * dn ? -slack / dz2 : kInf;
      if (t1 == kInf && t2 == kInf) {
        info.iterations = iters;
        return QpStatus::INFEASIBLE;
      }
      if (++iters > opt.max_iterations) {
        info.iterations = iters;
        return QpStatus::MAX_ITERATIONS;
      }
      if (t2 == kInf) {  // dual step only
        if (q_ > 0) u_.head(q_).noalias() -= t1 * r_.head(q_);
        up += t1;
        state_[act_[l]] = 0;
        drop_active(l);
        continue;
      }
      const double t = std::min(t1, t2);
      z.noalias() += t * zstep_;
      if (q_ > 0) u_.head(q_).noalias() -= t * r_.head(q_);
      up += t;
      slack += t * dz2;
      if (t2 <= t1) {
        u_[q_] = up;
        if (!add_active(p, psign, false)) return QpStatus::NUMERICAL_ERROR;
        state_[p] = 1;
        break;
      }
      state_[act_[l]] = 0;
      drop_active(l);
    }
  }

  // Recompute z and u from the final factorization (removes the drift of the updates).
  polish(data, b, z);
  yb.setZero();
  yA.setZero();
  for (int j = 0; j < q_; ++j) {
    const int k = act_[j];
    double uj = u_[j];
    if (!iseq_[j]) uj = std::max(uj, 0.0);
    const double y = -sgn_[j] * uj;
    if (k < n) {
      yb[k] = y;
    } else {
      yA[k - n] = y;
    }
  }
  info.iterations = iters;
  info.active_constraints = q_;
  for (int j = 0; j < q_; ++j) {
    warm_act_[j] = act_[j];
    warm_sgn_[j] = sgn_[j];
  }
  warm_q_ = q_;
  warm_prepared_ = true;  // J_, R_ hold the factorization of this active set for the current H, A
  return QpStatus::OPTIMAL;
}

}  // namespace liftmpc::qp_detail
