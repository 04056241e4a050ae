// RiccatiActiveSetSolver: a primal-dual active set method on the stage-wise QP
// (liftmpc/ocp_qp.hpp) whose equality-constrained subproblems are solved by a
// Riccati recursion with the active constraints as augmented-Lagrangian
// penalties, made exact by iterative refinement. Built for RTI: prepare() does
// every factorization (at a predicted x_0), solve() at the actual x_0 is one
// forward sweep while the working set stays optimal. See docs/qp.md.
//
// Equality-constrained QP of a working set A (c_i' w = b_i for i in A, b_i the
// active side's bound):
//   stationarity  r_d = H w + g + [A' pi_k - pi_{k-1}; B' pi_k] + sum_A c_i y_i
//   dynamics      r_e = A x_k + B u_k + b_k - x_{k+1},  x_0 = x0
//   active        r_a,i = c_i' w - b_i
// One refinement step solves the LQ problem with the Hessian
// H + sum_A sigma_i c_i c_i' (the factorized one), the gradient
// r_d + sum_A sigma_i c_i r_a,i and the dynamics residuals, and sets
// dy_i = sigma_i (c_i' dw + r_a,i): afterwards the stationarity holds exactly
// and the active residual is dy / sigma; the iteration contracts like the
// method of multipliers (rate ~ |H| / sigma) and absorbs the rounding of the
// penalized recursion like iterative refinement.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <limits>
#include <stdexcept>

#include "liftmpc/ocp_qp.hpp"
#include "qp_internal.hpp"
#include "riccati_recursion.hpp"

namespace liftmpc {

using Eigen::MatrixXd;
using Eigen::VectorXd;
using qp_detail::has_lower;
using qp_detail::has_upper;

namespace {
enum : int { kInactive = 0, kUpper = 1, kLower = -1, kEquality = 2 };
constexpr int kWholeSetChanges = 6;
}  // namespace

// The Riccati data (P, p, [A B], L, K, M_xu, kff, gt, re) in the shared base.
struct RiccatiActiveSetSolver::Stage : qp_detail::RiccatiStage {
  VectorXd lo, up;         // nc: bounds first, then general rows
  Eigen::VectorXi ws;      // nc: kInactive / kUpper / kLower / kEquality
  VectorXd y, sb, sig, ra; // nc: multiplier (dense convention), penalty, penalty in the factorization, r_a
  VectorXd r, dw, m;       // n
  // The last converged working set and point (restored when a change makes
  // the working set inconsistent).
  Eigen::VectorXi ws0;
  VectorXd y0, w0, pi0;
};

RiccatiActiveSetSolver::RiccatiActiveSetSolver(const OcpQpDims& d, const RiccatiActiveSetOptions& o)
    : dims_(d), opt_(o) {
  OcpQp check(d);  // validates the dimensions (throws std::invalid_argument)
  (void)check;
  const int N = d.N, nx = d.nx;
  rec_ = std::make_unique<qp_detail::RiccatiRecursion>();
  rec_->init(d, st_, w_, yb_, yg_, pi_);
  dpi_.assign(N, VectorXd::Zero(nx));
  for (int k = 0; k <= N; ++k) {
    Stage& s = st_[k];
    for (VectorXd* v : {&s.lo, &s.up, &s.y, &s.sb, &s.sig, &s.ra}) v->setZero(s.nc);
    s.ws.setZero(s.nc);
    for (VectorXd* v : {&s.r, &s.dw, &s.m}) v->setZero(s.n);
    s.ws0.setZero(s.nc);
    s.y0.setZero(s.nc);
    s.w0.setZero(s.n);
    s.pi0.setZero(nx);
  }
  dx0_.setZero(nx);
}

RiccatiActiveSetSolver::~RiccatiActiveSetSolver() = default;

void RiccatiActiveSetSolver::clear_working_set() {
  for (Stage& s : st_) {
    s.ws.setZero();
    s.y.setZero();
  }
  prepared_ = false;
}

void RiccatiActiveSetSolver::shift_working_set() {
  const int N = dims_.N;
  for (int k = 0; k + 1 < N; ++k) {
    Stage& s = st_[k];
    const Stage& s1 = st_[k + 1];
    const auto& ia = dims_.idxb[k];
    const auto& ib = dims_.idxb[k + 1];
    for (int i = 0; i < s.nb; ++i)
      for (int j = 0; j < s1.nb; ++j)
        if (ib[j] == ia[i]) {
          s.ws[i] = s1.ws[j];
          s.y[i] = s1.y[j];
          break;
        }
    if (s.ng == s1.ng)
      for (int i = 0; i < s.ng; ++i) {
        s.ws[s.nb + i] = s1.ws[s1.nb + i];
        s.y[s.nb + i] = s1.y[s1.nb + i];
      }
  }
  prepared_ = false;
}

void RiccatiActiveSetSolver::set_working_set(const std::vector<VectorXd>& yb, const std::vector<VectorXd>& yg,
                                             double threshold) {
  for (int k = 0; k <= dims_.N; ++k) {
    Stage& s = st_[k];
    for (int i = 0; i < s.nc; ++i) {
      const double y = i < s.nb ? (k < static_cast<int>(yb.size()) && i < yb[k].size() ? yb[k][i] : 0.0)
                                : (k < static_cast<int>(yg.size()) && i - s.nb < yg[k].size() ? yg[k][i - s.nb] : 0.0);
      s.ws[i] = y > threshold ? kUpper : (y < -threshold ? kLower : kInactive);
      s.y[i] = s.ws[i] != kInactive ? y : 0.0;
    }
  }
  prepared_ = false;
}

bool RiccatiActiveSetSolver::load(const OcpQp& qp) {
  const int N = dims_.N;
  double hs = 0, gmax = 0, bmax = 0;
  for (int k = 0; k <= N; ++k) {
    Stage& s = st_[k];
    // x * 0 is 0 for every finite x and NaN otherwise: one vectorized pass per matrix.
    auto finite = [](const auto& M) { return M.size() == 0 || (M.array() * 0.0).sum() == 0.0; };
    if (!finite(qp.H[k]) || !finite(qp.g[k]) || (k < N && (!finite(qp.BA[k]) || !finite(qp.b[k]))) ||
        !finite(qp.C[k])) {
      std::snprintf(message_, sizeof(message_), "stage %d: non-finite H, g, A, B, b or C", k);
      return false;
    }
    for (int i = 0; i < s.n; ++i) hs = std::max(hs, std::abs(qp.H[k](i, i)));
    gmax = std::max(gmax, qp.g[k].lpNorm<Eigen::Infinity>());
    for (int i = 0; i < s.nc; ++i) {
      const double lo = i < s.nb ? qp.lb[k][i] : qp.lg[k][i - s.nb];
      const double up = i < s.nb ? qp.ub[k][i] : qp.ug[k][i - s.nb];
      if (std::isnan(lo) || std::isnan(up)) {
        std::snprintf(message_, sizeof(message_), "stage %d constraint %d: NaN bound", k, i);
        return false;
      }
      if (has_lower(lo) && has_upper(up) && lo > up) {
        std::snprintf(message_, sizeof(message_), "stage %d constraint %d: lower > upper", k, i);
        return false;
      }
      s.lo[i] = lo;
      s.up[i] = up;
      if (has_lower(lo)) bmax = std::max(bmax, std::abs(lo));
      if (has_upper(up)) bmax = std::max(bmax, std::abs(up));
      // The working set against the sides that exist now.
      int& ws = s.ws[i];
      if (has_lower(lo) && has_upper(up) && lo == up) {
        if (ws == kInactive) s.y[i] = 0;
        ws = kEquality;
      } else {
        if (ws == kEquality) ws = kInactive;
        if ((ws == kUpper && !has_upper(up)) || (ws == kLower && !has_lower(lo))) ws = kInactive;
        if (ws == kInactive) s.y[i] = 0;
      }
    }
  }
  dynamics_loaded_ = false;  // the padded [A B]' follow in the first factorize(N)
  hscale_ = hs > 0 ? hs : 1.0;
  gscale_ = gmax;
  bscale_ = bmax;
  for (int k = 0; k <= N; ++k) {
    Stage& s = st_[k];
    for (int i = 0; i < s.nc; ++i) {
      double c2 = 1;
      if (i >= s.nb) c2 = qp.C[k].row(i - s.nb).squaredNorm();
      s.sb[i] = opt_.penalty * hscale_ / (c2 > 0 ? c2 : 1.0);
    }
  }
  return true;
}

bool RiccatiActiveSetSolver::factorize(int from) {
  const OcpQp& qp = *qp_;
  const int N = dims_.N, nx = dims_.nx;
  from = dynamics_loaded_ ? std::min(from, N) : N;
  n_fact_ += static_cast<double>(from + 1) / (N + 1);
  // H_k + sum_active sigma_i c_i c_i' added into M (n x n, full symmetric).
  auto add_penalty = [&](int k, auto&& M) {
    Stage& s = st_[k];
    const auto& idx = dims_.idxb[k];
    for (int i = 0; i < s.nc; ++i) {
      s.sig[i] = s.ws[i] != kInactive ? s.sb[i] : 0.0;
      if (s.sig[i] == 0) continue;
      if (i < s.nb) {
        M(idx[i], idx[i]) += s.sig[i];
      } else {
        const auto c = qp.C[k].row(i - s.nb);
        for (int b = 0; b < s.n; ++b) {
          const double cb = s.sig[i] * c[b];
          if (cb == 0) continue;
          for (int a = 0; a < s.n; ++a) M(a, b) += cb * c[a];
        }
      }
    }
  };
  if (from >= N) {
    auto PN = st_[N].P.topRows(nx);
    PN = qp.H[N];
    add_penalty(N, PN);
  }
  // The first factorization after load() (always of every stage) also makes the
  // padded [A B]': [A B]_k is read once, in the pass that uses it.
  const bool load_dyn = !dynamics_loaded_;
  for (int k = std::min(from, N - 1); k >= 0; --k) {
    if (load_dyn) rec_->load_dynamics(st_[k], qp.BA[k]);
    add_penalty(k, rec_->stage_hessian(st_[k], st_[k + 1], qp.BA[k], qp.H[k]));
    if (!rec_->factor_stage(st_[k], k, k >= 1, message_, sizeof(message_))) return false;
  }
  dynamics_loaded_ = true;
  return true;
}

void RiccatiActiveSetSolver::backward() { rec_->backward(st_, dims_.N); }

void RiccatiActiveSetSolver::forward(const Eigen::Ref<const VectorXd>& dx0, bool homogeneous) {
  rec_->forward(st_, dims_.N, dx0, homogeneous, [&](int k) -> VectorXd& { return st_[k].dw; },
                [&](int k) -> VectorXd& { return dpi_[k]; });
}

double RiccatiActiveSetSolver::residuals(const Eigen::Ref<const VectorXd>& x0, double* rp_out) {
  const OcpQp& qp = *qp_;
  const int N = dims_.N, nx = dims_.nx;
  double rd = 0, scale = 0, rp = 0;
  for (int k = 0; k <= N; ++k) {
    Stage& s = st_[k];
    const int from = k == 0 ? nx : 0;  // x_0 is fixed
    if (at_zero_) {
      s.r = qp.g[k];  // w = 0, pi = 0 (the start of prepare())
    } else {
      s.r.noalias() = qp.H[k] * w_[k];
      for (int i = from; i < s.n; ++i) scale = std::max(scale, std::abs(s.r[i]));
      s.r += qp.g[k];
    }
    const auto& idx = dims_.idxb[k];
    for (int i = 0; i < s.nc; ++i) {
      const double y = s.y[i];
      const bool active = s.ws[i] != kInactive;
      double v;
      if (i < s.nb) {
        s.r[idx[i]] += y;
        v = w_[k][idx[i]];
      } else {
        const auto c = qp.C[k].row(i - s.nb);
        if (y != 0) s.r.noalias() += y * c.transpose();
        v = c.dot(w_[k]);
      }
      scale = std::max(scale, std::abs(y));
      if (active) {
        s.ra[i] = v - (s.ws[i] == kLower ? s.lo[i] : s.up[i]);
        rp = std::max(rp, std::abs(s.ra[i]));
      } else {
        s.ra[i] = 0;
      }
    }
    if (k < N && at_zero_) {
      s.re = qp.b[k];
      rp = std::max(rp, s.re.lpNorm<Eigen::Infinity>());
    } else if (k < N) {
      const double* atpi = rec_->dynamics_transpose_times(s, pi_[k]);
      for (int i = from; i < s.n; ++i) scale = std::max(scale, std::abs(atpi[i]));
      s.r += Eigen::Map<const VectorXd>(atpi, s.n);
      rec_->dynamics_residual(s, qp.b[k], w_[k], w_[k + 1]);
      rp = std::max(rp, s.re.lpNorm<Eigen::Infinity>());
    }
    if (k >= 1) s.r.head(nx) -= pi_[k - 1];
    for (int i = from; i < s.n; ++i) rd = std::max(rd, std::abs(s.r[i]));
  }
  dx0_ = x0 - w_[0].head(nx);
  rp = std::max(rp, dx0_.lpNorm<Eigen::Infinity>());
  *rp_out = rp;
  at_zero_ = false;
  return rd / (1 + std::max(scale, gscale_));
}

void RiccatiActiveSetSolver::refine_step() {
  const OcpQp& qp = *qp_;
  const int N = dims_.N;
  for (int k = 0; k <= N; ++k) {
    Stage& s = st_[k];
    s.gt = s.r;
    const auto& idx = dims_.idxb[k];
    for (int i = 0; i < s.nc; ++i) {
      if (s.sig[i] == 0) continue;
      const double c = s.sig[i] * s.ra[i];
      if (i < s.nb)
        s.gt[idx[i]] += c;
      else
        s.gt.noalias() += c * qp.C[k].row(i - s.nb).transpose();
    }
  }
  backward();
  forward(dx0_, false);
  for (int k = 0; k <= N; ++k) {
    Stage& s = st_[k];
    const auto& idx = dims_.idxb[k];
    for (int i = 0; i < s.nc; ++i) {
      if (s.sig[i] == 0) continue;
      const double cdw = i < s.nb ? s.dw[idx[i]] : qp.C[k].row(i - s.nb).dot(s.dw);
      s.y[i] += s.sig[i] * (cdw + s.ra[i]);
    }
    w_[k] += s.dw;
    if (k < N) pi_[k] += dpi_[k];
  }
}

int RiccatiActiveSetSolver::update_working_set(bool* changed, bool single_add) {
  const OcpQp& qp = *qp_;
  const double tv = 100 * opt_.tolerance * (1 + bscale_);
  double ymax = 0;
  for (const Stage& s : st_)
    for (int i = 0; i < s.nc; ++i) ymax = std::max(ymax, std::abs(s.y[i]));
  const double ty = 100 * opt_.tolerance * (1 + std::max(ymax, gscale_));
  int last = -1;
  int add_k = -1, add_i = -1, add_side = 0, drop_k = -1, drop_i = -1;
  double add_v = 0, drop_y = 0;
  for (int k = 0; k <= dims_.N; ++k) {
    Stage& s = st_[k];
    const auto& idx = dims_.idxb[k];
    for (int i = 0; i < s.nc; ++i) {
      int& ws = s.ws[i];
      const int before = ws;
      if (ws == kInactive) {
        const double v = i < s.nb ? w_[k][idx[i]] : qp.C[k].row(i - s.nb).dot(w_[k]);
        int side = 0;
        double viol = 0;
        if (has_upper(s.up[i]) && v > s.up[i] + tv)
          side = kUpper, viol = v - s.up[i];
        else if (has_lower(s.lo[i]) && v < s.lo[i] - tv)
          side = kLower, viol = s.lo[i] - v;
        if (side != 0 && single_add) {
          // Only the most violated (scaled by the row's norm) joins.
          viol /= std::sqrt(opt_.penalty * hscale_ / s.sb[i]);
          if (viol > add_v) add_v = viol, add_k = k, add_i = i, add_side = side;
        } else if (side != 0) {
          ws = side;
        }
      } else if ((ws == kUpper && s.y[i] < -ty) || (ws == kLower && s.y[i] > ty)) {
        if (single_add) {
          if (std::abs(s.y[i]) > drop_y) drop_y = std::abs(s.y[i]), drop_k = k, drop_i = i;
        } else {
          ws = kInactive;
        }
      }
      if (ws != before) {
        s.y[i] = 0;
        last = std::max(last, k);
      }
    }
  }
  if (drop_k >= 0) {
    // One change at a time: the most wrong multiplier leaves first.
    st_[drop_k].ws[drop_i] = kInactive;
    st_[drop_k].y[drop_i] = 0;
    last = std::max(last, drop_k);
  } else if (add_k >= 0) {
    st_[add_k].ws[add_i] = add_side;
    st_[add_k].y[add_i] = 0;
    last = std::max(last, add_k);
  }
  *changed = last >= 0;
  return last;
}

int RiccatiActiveSetSolver::drop_wrong_signs() {
  int last = -1;
  for (int k = 0; k <= dims_.N; ++k) {
    Stage& s = st_[k];
    for (int i = 0; i < s.nc; ++i)
      if ((s.ws[i] == kUpper && s.y[i] < 0) || (s.ws[i] == kLower && s.y[i] > 0)) {
        s.ws[i] = kInactive;
        s.y[i] = 0;
        last = k;
      }
  }
  return last;
}

void RiccatiActiveSetSolver::save_point() {
  for (int k = 0; k <= dims_.N; ++k) {
    Stage& s = st_[k];
    s.ws0 = s.ws;
    s.y0 = s.y;
    s.w0 = w_[k];
    if (k < dims_.N) s.pi0 = pi_[k];
  }
}

int RiccatiActiveSetSolver::restore_point() {
  int last = -1;
  for (int k = 0; k <= dims_.N; ++k) {
    Stage& s = st_[k];
    if (s.ws != s.ws0) last = k;
    s.ws = s.ws0;
    s.y = s.y0;
    w_[k] = s.w0;
    if (k < dims_.N) pi_[k] = s.pi0;
  }
  return last;
}

void RiccatiActiveSetSolver::publish() {
  for (int k = 0; k <= dims_.N; ++k) {
    const Stage& s = st_[k];
    for (int i = 0; i < s.nb; ++i) yb_[k][i] = s.y[i];
    for (int i = 0; i < s.ng; ++i) yg_[k][i] = s.y[s.nb + i];
  }
}

QpStatus RiccatiActiveSetSolver::iterate(const Eigen::Ref<const VectorXd>& x0, QpInfo* info, bool) {
  const double tol = opt_.tolerance, tol_p = opt_.tolerance * (1 + bscale_);
  bool single_add = false, have_point = false;
  int stale = -1;  // the factorization is stale from this stage down (after a restore)
  for (int chg = 0;; ++chg) {
    bool converged = false;
    double rd = 0, rp = 0, rp_prev = std::numeric_limits<double>::infinity();
    for (int ref = 0;; ++ref) {
      rd = residuals(x0, &rp);
      if (!std::isfinite(rd) || !std::isfinite(rp)) {
        std::snprintf(message_, sizeof(message_), "refinement broke down (non-finite residual)");
        return QpStatus::NUMERICAL_ERROR;
      }
      if (rd <= tol && rp <= tol_p) {
        converged = true;
        break;
      }
      // Stalled (an inconsistent working set: the active residual does not
      // contract like the method of multipliers does) or out of sweeps.
      if (ref >= opt_.max_refinements || (ref >= 2 && rp > 0.5 * rp_prev)) break;
      rp_prev = rp;
      refine_step();
      ++n_ref_;
    }
    if (info) info->kkt_residual = std::max(rd, rp);
    if (!converged) {
      // Inconsistent active constraints drive each other's multipliers apart:
      // the one on the wrong side (e.g. the looser of two upper bounds on the
      // same combination) leaves; refinement continues from the stalled point.
      const int dropped = drop_wrong_signs();
      if (dropped >= 0) {
        if (chg >= opt_.max_changes) {
          std::snprintf(message_, sizeof(message_), "the working set still changes after %d changes", chg);
          return QpStatus::MAX_ITERATIONS;
        }
        ++n_chg_;
        if (!factorize(std::max(dropped, stale))) return QpStatus::NOT_CONVEX;
        stale = -1;
        continue;
      }
      if (have_point && !single_add) {
        // The last change made the working set inconsistent (e.g. a state
        // bound that the saturated controls cannot reach): back to the last
        // converged working set, then one constraint at a time.
        stale = restore_point();
        single_add = true;
      } else {
        std::snprintf(message_, sizeof(message_),
                      "working set %d: the refinement does not converge (stationarity %.2e, primal %.2e)", chg, rd, rp);
        return QpStatus::MAX_ITERATIONS;
      }
    } else {
      polish_bound_multipliers();
      save_point();
      have_point = true;
    }
    // After a few changes of the whole-set rule (which may cycle), one change at a time.
    if (chg >= kWholeSetChanges) single_add = true;
    bool changed = false;
    int last = update_working_set(&changed, single_add);
    if (!changed && stale < 0) break;
    if (chg >= opt_.max_changes) {
      std::snprintf(message_, sizeof(message_), "the working set still changes after %d changes", chg);
      return QpStatus::MAX_ITERATIONS;
    }
    ++n_chg_;
    last = std::max(last, stale);
    stale = -1;
    if (!factorize(last)) return QpStatus::NOT_CONVEX;
  }
  publish();
  return QpStatus::OPTIMAL;
}

void RiccatiActiveSetSolver::polish_bound_multipliers() {
  // The multipliers of active bounds from the stationarity itself: y_i - r_d
  // at the bounded component makes that component's residual zero (the
  // augmented Lagrangian's y = sigma (c' w - b) carries the rounding of
  // w times sigma). x_0's components are fixed: not polished.
  const int nx = dims_.nx;
  for (int k = 0; k <= dims_.N; ++k) {
    Stage& s = st_[k];
    const auto& idx = dims_.idxb[k];
    for (int i = 0; i < s.nb; ++i) {
      if (s.ws[i] == kInactive || (k == 0 && idx[i] < nx)) continue;
      s.y[i] -= s.r[idx[i]];
      s.r[idx[i]] = 0;
    }
  }
}

QpStatus RiccatiActiveSetSolver::prepare(const OcpQp& qp, const Eigen::Ref<const VectorXd>& x0, QpInfo* info) {
  prepared_ = false;
  message_[0] = 0;
  n_fact_ = 0;
  n_ref_ = n_chg_ = 0;
  QpInfo local;
  QpInfo& inf = info ? *info : local;
  inf = QpInfo{};
  const int N = dims_.N, nx = dims_.nx;
  if (x0.size() != nx) {
    std::snprintf(message_, sizeof(message_), "x0: expected %d entries, got %d", nx, static_cast<int>(x0.size()));
    return QpStatus::NUMERICAL_ERROR;
  }
  if (!x0.allFinite()) {
    std::snprintf(message_, sizeof(message_), "x0: non-finite value");
    return QpStatus::NUMERICAL_ERROR;
  }
  qp_ = &qp;
  if (!load(qp)) return std::strstr(message_, "lower > upper") ? QpStatus::INFEASIBLE : QpStatus::NUMERICAL_ERROR;
  // Start: w = 0, pi = 0, the multipliers of the working set kept (the
  // first refinement solves the equality-constrained QP from there).
  for (int k = 0; k <= N; ++k) {
    w_[k].setZero();
    if (k < N) pi_[k].setZero();
  }
  pi_stale_ = false;
  at_zero_ = true;
  if (!factorize(N)) {
    clear_working_set();
    return QpStatus::NOT_CONVEX;
  }
  const QpStatus st = iterate(x0, &inf, true);
  inf.iterations = n_ref_ + n_chg_;
  if (st == QpStatus::OPTIMAL) {
    prepared_ = true;
  } else {
    clear_working_set();
  }
  int active = 0;
  for (const Stage& s : st_)
    for (int i = 0; i < s.nc; ++i) active += s.ws[i] != kInactive;
  inf.active_constraints = active;
  return st;
}

QpStatus RiccatiActiveSetSolver::solve(const Eigen::Ref<const VectorXd>& x0, QpInfo* info) {
  QpInfo local;
  QpInfo& inf = info ? *info : local;
  inf = QpInfo{};
  message_[0] = 0;
  n_fact_ = 0;
  n_ref_ = n_chg_ = 0;
  const int N = dims_.N, nx = dims_.nx;
  if (!prepared_) {
    std::snprintf(message_, sizeof(message_), "solve() without a successful prepare()");
    return QpStatus::NUMERICAL_ERROR;
  }
  if (x0.size() != nx || !x0.allFinite()) {
    std::snprintf(message_, sizeof(message_), "x0: %s", x0.size() != nx ? "wrong size" : "non-finite value");
    return QpStatus::NUMERICAL_ERROR;
  }
  const OcpQp& qp = *qp_;
  settle_pi();
  // Move the prepared solution to x0 along the prepared recursion: the
  // step of the equality-constrained QP for a change of x_0 alone (the
  // multipliers pi only when needed: settle_pi()).
  dx0_ = x0 - w_[0].head(nx);
  rec_->forward(st_, N, dx0_, true, [&](int k) -> VectorXd& { return st_[k].dw; },
                [&](int k) -> VectorXd& { return dpi_[k]; }, false);
  pi_stale_ = true;
  const double tv = 100 * opt_.tolerance * (1 + bscale_);
  const double tol_p = opt_.tolerance * (1 + bscale_);
  double ymax = gscale_;
  bool ok = true;
  int active = 0;
  for (int k = 0; k <= N; ++k) {
    Stage& s = st_[k];
    w_[k] += s.dw;
    const auto& idx = dims_.idxb[k];
    for (int i = 0; i < s.nc; ++i) {
      const bool bound = i < s.nb;
      if (s.ws[i] != kInactive) {
        ++active;
        // The prepared point is stationary with its y: the homogeneous step
        // adds sigma c' dw (not the prepared residual r_a, which the
        // multipliers' polish has already accounted for).
        const double cdw = bound ? s.dw[idx[i]] : qp.C[k].row(i - s.nb).dot(s.dw);
        s.y[i] += s.sig[i] * cdw;
        s.ra[i] += cdw;
        ymax = std::max(ymax, std::abs(s.y[i]));
        if (std::abs(s.ra[i]) > tol_p) ok = false;
      } else {
        const double v = bound ? w_[k][idx[i]] : qp.C[k].row(i - s.nb).dot(w_[k]);
        if ((has_upper(s.up[i]) && v > s.up[i] + tv) || (has_lower(s.lo[i]) && v < s.lo[i] - tv)) ok = false;
      }
    }
  }
  if (ok) {
    const double ty = 100 * opt_.tolerance * (1 + ymax);
    for (const Stage& s : st_)
      for (int i = 0; i < s.nc && ok; ++i)
        if ((s.ws[i] == kUpper && s.y[i] < -ty) || (s.ws[i] == kLower && s.y[i] > ty)) ok = false;
  }
  QpStatus st = QpStatus::OPTIMAL;
  if (ok) {
    publish();
  } else {
    settle_pi();
    st = iterate(x0, &inf, true);
    if (st != QpStatus::OPTIMAL) {
      prepared_ = false;
      clear_working_set();
    }
  }
  inf.iterations = 1 + n_ref_ + n_chg_;
  inf.active_constraints = active;
  return st;
}

void RiccatiActiveSetSolver::settle_pi() const {
  if (!pi_stale_) return;
  for (int k = 0; k < dims_.N; ++k) {
    rec_->homogeneous_pi(st_[k + 1], st_[k + 1].dw.data(), dpi_[k]);
    pi_[k] += dpi_[k];
  }
  pi_stale_ = false;
}

const std::vector<VectorXd>& RiccatiActiveSetSolver::pi() const {
  settle_pi();
  return pi_;
}

QpStatus RiccatiActiveSetSolver::solve(const OcpQp& qp, const Eigen::Ref<const VectorXd>& x0, QpInfo* info) {
  const QpStatus st = prepare(qp, x0, info);
  if (st != QpStatus::OPTIMAL) return st;
  const int it = info ? info->iterations : 0;
  const QpStatus s2 = solve(x0, info);
  if (info) info->iterations += it;
  return s2;
}

}  // namespace liftmpc
