// RiccatiIpmSolver: Mehrotra predictor-corrector on the stage-wise QP
// (liftmpc/ocp_qp.hpp), the Newton systems solved by a Riccati recursion.
//
// Each inequality side i (a bound or a general row, lower or upper) is
// c_i' w - s_i = b_i with s_i >= 0 and multiplier lambda_i >= 0 (for an upper
// side c_i = -row, b_i = -upper). With the residuals
//   r_d = H w + g + dynamics terms - sum_i lambda_i c_i   (stationarity)
//   r_p,i = c_i' w - b_i - s_i,   r_c,i = s_i lambda_i - tau_i
// eliminating ds and dlambda from the Newton system leaves, for the step dw,
// the equality-constrained LQ problem with
//   Hessian   H + sum_i Sigma_i c_i c_i',    Sigma_i = lambda_i / s_i
//   gradient  r_d + sum_i c_i (r_c,i + lambda_i r_p,i) / s_i
//   dynamics  dx_{k+1} = A dx_k + B du_k + (A x_k + B u_k + b_k - x_{k+1}),  dx_0 = x0 - x_0
// solved exactly by the Riccati recursion (its costates are the step of the
// dynamics multipliers). Then ds_i = c_i' dw + r_p,i and
// dlambda_i = -(r_c,i + lambda_i ds_i) / s_i. The predictor uses tau = 0, the
// corrector tau = sigma mu - ds_aff dlambda_aff with the same factorization
// (one more vector sweep). Working with residuals (not the new point) keeps
// the last iterations accurate when some Sigma_i are huge.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <limits>
#include <new>
#include <stdexcept>

#include "liftmpc/ocp_qp.hpp"
#include "qp_internal.hpp"
#include "riccati_recursion.hpp"

namespace liftmpc {

using Eigen::MatrixXd;
using Eigen::VectorXd;
using qp_detail::has_lower;
using qp_detail::has_upper;

constexpr double kMaxSigma = 1e18;

OcpQpDims OcpQpDims::uniform(int N, int nx, int nu) {
  OcpQpDims d;
  d.N = N;
  d.nx = nx;
  d.nu = nu;
  d.idxb.assign(N + 1, {});
  d.ng.assign(N + 1, 0);
  return d;
}

namespace {
void check_dims(const OcpQpDims& d) {
  if (d.N < 1 || d.nx < 0 || d.nu < 0 || static_cast<int>(d.idxb.size()) != d.N + 1 ||
      static_cast<int>(d.ng.size()) != d.N + 1)
    throw std::invalid_argument("OcpQpDims: N >= 1, nx, nu >= 0, idxb and ng with N + 1 entries");
  for (int k = 0; k <= d.N; ++k) {
    const int n = k < d.N ? d.nx + d.nu : d.nx;
    for (int i : d.idxb[k])
      if (i < 0 || i >= n) throw std::invalid_argument("OcpQpDims: idxb[" + std::to_string(k) + "] out of range");
    if (d.ng[k] < 0) throw std::invalid_argument("OcpQpDims: ng < 0");
  }
}
}  // namespace

OcpQp::OcpQp(const OcpQpDims& d) : dims(d) {
  check_dims(d);
  const int N = d.N, nx = d.nx, nw = d.nx + d.nu;
  store_.assign(h_offset(N + 1), 0.0);
  BA.reserve(N);
  for (int k = 0; k < N; ++k) BA.emplace_back(store_.data() + ba_offset(k), nx, nw);
  b.assign(N, VectorXd::Zero(nx));
  H.reserve(N + 1);
  g.resize(N + 1);
  lb.resize(N + 1);
  ub.resize(N + 1);
  C.resize(N + 1);
  lg.resize(N + 1);
  ug.resize(N + 1);
  for (int k = 0; k <= N; ++k) {
    const int n = k < N ? nw : nx;
    const int nb = static_cast<int>(d.idxb[k].size());
    H.emplace_back(store_.data() + h_offset(k), n, n);
    g[k].setZero(n);
    lb[k].setConstant(nb, -std::numeric_limits<double>::infinity());
    ub[k].setConstant(nb, std::numeric_limits<double>::infinity());
    C[k].setZero(d.ng[k], n);
    lg[k].setConstant(d.ng[k], -std::numeric_limits<double>::infinity());
    ug[k].setConstant(d.ng[k], std::numeric_limits<double>::infinity());
  }
}

OcpQp::OcpQp(const OcpQp& o) : OcpQp(o.dims) {
  for (std::size_t k = 0; k < BA.size(); ++k) BA[k] = o.BA[k];
  for (std::size_t k = 0; k < H.size(); ++k) H[k] = o.H[k];
  b = o.b;
  g = o.g;
  lb = o.lb;
  ub = o.ub;
  C = o.C;
  lg = o.lg;
  ug = o.ug;
}

std::size_t OcpQp::ba_offset(int k) const {
  return static_cast<std::size_t>(k) * static_cast<std::size_t>(dims.nx) * static_cast<std::size_t>(dims.nx + dims.nu);
}

std::size_t OcpQp::h_offset(int k) const {
  const std::size_t nw = static_cast<std::size_t>(dims.nx + dims.nu), nx = static_cast<std::size_t>(dims.nx);
  const std::size_t kk = static_cast<std::size_t>(std::min(k, dims.N));
  return ba_offset(dims.N) + kk * nw * nw + (k > dims.N ? nx * nx : 0);
}

void OcpQp::bind_BA(int k, const double* data) {
  // The solvers never write through the view (const_cast: Map<MatrixXd> keeps the
  // type of the own-storage case, which the caller fills by assignment).
  double* p = data ? const_cast<double*>(data) : store_.data() + ba_offset(k);
  new (&BA[static_cast<std::size_t>(k)]) OcpQpMatrix(p, dims.nx, dims.nx + dims.nu);
}

void OcpQp::bind_H(int k, const double* data) {
  const int n = k < dims.N ? dims.nx + dims.nu : dims.nx;
  double* p = data ? const_cast<double*>(data) : store_.data() + h_offset(k);
  new (&H[static_cast<std::size_t>(k)]) OcpQpMatrix(p, n, n);
}

// The Riccati data (P, p, [A B], L, K, M_xu, kff, gt, re) in the shared base.
struct RiccatiIpmSolver::Stage : qp_detail::RiccatiStage {
  VectorXd v, lo, up;            // nc: constraint values at w+, bounds (bounds first, then rows)
  VectorXd sl, su, ll, lu;       // slacks, multipliers (absent side: s = 1, lambda = 0)
  VectorXd dsl, dsu, dll, dlu;   // step
  VectorXd asl, asu, all, alu;   // affine step (for the corrector)
  VectorXd tl, tu;               // centring targets
  VectorXd rpl, rpu;             // primal residuals of the sides
  VectorXd bw, bsl, bsu, bll, blu, bpi;  // the best point so far (fallback)
  VectorXd hl, hu;               // 1 where the side is present, else 0
  VectorXd sig, gc;              // nc: Sigma_l + Sigma_u, barrier gradient coefficient
  MatrixXd CS;                   // ng x n: diag(sig) C
  VectorXd m, t, r;              // n, nx, n (stationarity scratch)
};

RiccatiIpmSolver::RiccatiIpmSolver(const OcpQpDims& d, const RiccatiIpmOptions& o) : dims_(d), opt_(o) {
  check_dims(d);
  const int N = d.N, nx = d.nx;
  rec_ = std::make_unique<qp_detail::RiccatiRecursion>();
  rec_->init(d, st_, w_, yb_, yg_, pi_);
  wn_.resize(N + 1);
  pin_.assign(N, VectorXd::Zero(nx));
  for (int k = 0; k <= N; ++k) {
    Stage& s = st_[k];
    for (VectorXd* v : {&s.v, &s.lo, &s.up, &s.sl, &s.su, &s.ll, &s.lu, &s.dsl, &s.dsu, &s.dll, &s.dlu, &s.asl,
                        &s.asu, &s.all, &s.alu, &s.tl, &s.tu, &s.rpl, &s.rpu, &s.hl, &s.hu, &s.sig, &s.gc})
      v->setZero(s.nc);
    s.CS.setZero(s.ng, s.n);
    s.m.setZero(s.n);
    s.t.setZero(nx);
    s.bw.setZero(s.n);
    s.bpi.setZero(nx);
    for (VectorXd* v : {&s.bsl, &s.bsu, &s.bll, &s.blu}) v->setZero(s.nc);
    s.r.setZero(s.n);
    wn_[k].setZero(s.n);
  }
  tnx_.setZero(nx);
  tnx2_.setZero(nx);
  dx0_.setZero(nx);
}

RiccatiIpmSolver::~RiccatiIpmSolver() = default;

namespace {

/// Largest alpha in (0, 1] with v + alpha dv >= 0 where h = 1 (present sides).
double max_step(const VectorXd& v, const VectorXd& dv, const VectorXd& h, double alpha) {
  for (Eigen::Index i = 0; i < v.size(); ++i)
    if (h[i] != 0 && dv[i] < 0) alpha = std::min(alpha, -v[i] / dv[i]);
  return alpha;
}

}  // namespace

bool RiccatiIpmSolver::factorize() {
  const OcpQp& qp = *qp_;
  const int N = dims_.N, nx = dims_.nx;
  // Barrier Hessians H_k + E' diag(sig) E + C' diag(sig) C, added to M_k.
  auto add_barrier = [&](int k, auto&& M) {
    Stage& s = st_[k];
    const auto& idx = dims_.idxb[k];
    for (int i = 0; i < s.nb; ++i) M(idx[i], idx[i]) += s.sig[i];
    if (s.ng > 0) {
      s.CS = s.sig.tail(s.ng).asDiagonal() * qp.C[k];
      M.noalias() += qp.C[k].transpose() * s.CS;
    }
  };
  {
    auto PN = st_[N].P.topRows(nx);
    PN = qp.H[N];
    add_barrier(N, PN);
  }
  for (int k = N - 1; k >= 0; --k) {
    add_barrier(k, rec_->stage_hessian(st_[k], st_[k + 1], qp.BA[k], qp.H[k]));
    if (!rec_->factor_stage(st_[k], k, k >= 1, message_, sizeof(message_))) return false;
  }
  return true;
}


void RiccatiIpmSolver::sweep(const Eigen::Ref<const VectorXd>& dx0) {
  // The backward vector sweep (p, kff), then the forward sweep: wn_ = the step, pin_ = its costates.
  rec_->backward(st_, dims_.N);
  rec_->forward(st_, dims_.N, dx0, false, [&](int k) -> VectorXd& { return wn_[k]; },
                [&](int k) -> VectorXd& { return pin_[k]; });
}

void RiccatiIpmSolver::barrier_gradient(double, bool corrector, double sigma_mu) {
  // gt = r_d + sum_i c_i (r_c,i + lambda_i r_p,i) / s_i (upper sides: c_i = -row).
  const OcpQp& qp = *qp_;
  for (int k = 0; k <= dims_.N; ++k) {
    Stage& s = st_[k];
    for (int i = 0; i < s.nc; ++i) {
      double c = 0;
      if (s.hl[i] != 0) {
        const double tau = corrector ? sigma_mu - s.asl[i] * s.all[i] : 0.0;
        s.tl[i] = tau;
        c += (s.sl[i] * s.ll[i] - tau + s.ll[i] * s.rpl[i]) / s.sl[i];
      }
      if (s.hu[i] != 0) {
        const double tau = corrector ? sigma_mu - s.asu[i] * s.alu[i] : 0.0;
        s.tu[i] = tau;
        c -= (s.su[i] * s.lu[i] - tau + s.lu[i] * s.rpu[i]) / s.su[i];
      }
      s.gc[i] = c;
    }
    s.gt = s.r;
    const auto& idx = dims_.idxb[k];
    for (int i = 0; i < s.nb; ++i) s.gt[idx[i]] += s.gc[i];
    if (s.ng > 0) s.gt.noalias() += qp.C[k].transpose() * s.gc.tail(s.ng);
  }
}

void RiccatiIpmSolver::save_best() {
  for (int k = 0; k <= dims_.N; ++k) {
    Stage& s = st_[k];
    s.bw = w_[k];
    s.bsl = s.sl;
    s.bsu = s.su;
    s.bll = s.ll;
    s.blu = s.lu;
    if (k < dims_.N) s.bpi = pi_[k];
  }
}

void RiccatiIpmSolver::restore_best() {
  for (int k = 0; k <= dims_.N; ++k) {
    Stage& s = st_[k];
    w_[k] = s.bw;
    s.sl = s.bsl;
    s.su = s.bsu;
    s.ll = s.bll;
    s.lu = s.blu;
    if (k < dims_.N) pi_[k] = s.bpi;
  }
}

double RiccatiIpmSolver::stationarity(const OcpQp& qp) {
  // inf-norm of H w + g + E' y_b + C' y_g + dynamics terms, relative to
  // 1 + the largest of the terms that cancel in it.
  const int N = dims_.N, nx = dims_.nx;
  double r = 0, scale = 0;
  for (int k = 0; k <= N; ++k) {
    Stage& s = st_[k];
    const int from = k == 0 ? nx : 0;  // x_0 is fixed: its multiplier absorbs the x part of stage 0
    s.r.noalias() = qp.H[k] * w_[k];
    for (int i = from; i < s.n; ++i) scale = std::max(scale, std::abs(s.r[i]));
    s.r += qp.g[k];
    const auto& idx = dims_.idxb[k];
    for (int i = 0; i < s.nb; ++i) {
      const double y = s.lu[i] - s.ll[i];
      s.r[idx[i]] += y;
      scale = std::max(scale, std::abs(y));
    }
    if (s.ng > 0) {
      for (int i = 0; i < s.ng; ++i) s.gc[s.nb + i] = s.lu[s.nb + i] - s.ll[s.nb + i];
      s.m.noalias() = qp.C[k].transpose() * s.gc.tail(s.ng);
      for (int i = from; i < s.n; ++i) scale = std::max(scale, std::abs(s.m[i]));
      s.r += s.m;
    }
    if (k < N) {
      // [A B]' pi_k by the padded kernel (BAt: ldw x nx).
      const double* atpi = rec_->dynamics_transpose_times(s, pi_[k]);
      for (int i = from; i < s.n; ++i) scale = std::max(scale, std::abs(atpi[i]));
      s.r += Eigen::Map<const VectorXd>(atpi, s.n);
    }
    if (k >= 1) s.r.head(nx) -= pi_[k - 1];
    for (int i = from; i < s.n; ++i) r = std::max(r, std::abs(s.r[i]));
  }
  return r / (1 + std::max(scale, gscale_));
}

QpStatus RiccatiIpmSolver::solve(const OcpQp& qp, const Eigen::Ref<const VectorXd>& x0, QpInfo* info) {
  const int max_it = std::max(1, std::min(opt_.max_iterations, 200));
  if (opt_.warm_start && have_warm_) {
    // A warm start that does not converge within 25 iterations (a cold start
    // needs ~8-15) is abandoned for the cold start: never a worse answer.
    have_warm_ = false;
    QpInfo wi;
    const QpStatus st = solve_from(qp, x0, &wi, true, std::min(max_it, 25));
    if (st == QpStatus::OPTIMAL) {
      if (info) *info = wi;
      return st;
    }
    const QpStatus cs = solve_from(qp, x0, info, false, max_it);
    if (info) info->iterations += wi.iterations;
    return cs;
  }
  return solve_from(qp, x0, info, false, max_it);
}

QpStatus RiccatiIpmSolver::solve_from(const OcpQp& qp, const Eigen::Ref<const VectorXd>& x0, QpInfo* info,
                                      bool warm, int max_it) {
  qp_ = &qp;
  message_[0] = 0;
  have_warm_ = false;
  const int N = dims_.N, nx = dims_.nx;
  QpInfo local;
  QpInfo& inf = info ? *info : local;
  inf = QpInfo{};
  if (x0.size() != nx) {
    std::snprintf(message_, sizeof(message_), "x0: expected %d entries, got %d", nx, static_cast<int>(x0.size()));
    return QpStatus::NUMERICAL_ERROR;
  }
  // Data checks, bounds, the scale of the tolerances.
  double gmax = 0, bmax = 0;
  int m = 0;  // present sides
  for (int k = 0; k <= N; ++k) {
    Stage& s = st_[k];
    if (!qp.H[k].allFinite() || !qp.g[k].allFinite() || (k < N && (!qp.BA[k].allFinite() || !qp.b[k].allFinite())) ||
        !qp.C[k].allFinite()) {
      std::snprintf(message_, sizeof(message_), "stage %d: non-finite H, g, A, B, b or C", k);
      return QpStatus::NUMERICAL_ERROR;
    }
    gmax = std::max(gmax, qp.g[k].lpNorm<Eigen::Infinity>());
    for (int i = 0; i < s.nc; ++i) {
      const double lo = i < s.nb ? qp.lb[k][i] : qp.lg[k][i - s.nb];
      const double up = i < s.nb ? qp.ub[k][i] : qp.ug[k][i - s.nb];
      if (std::isnan(lo) || std::isnan(up)) {
        std::snprintf(message_, sizeof(message_), "stage %d constraint %d: NaN bound", k, i);
        return QpStatus::NUMERICAL_ERROR;
      }
      if (has_lower(lo) && has_upper(up) && lo > up) {
        std::snprintf(message_, sizeof(message_), "stage %d constraint %d: lower > upper", k, i);
        return QpStatus::INFEASIBLE;
      }
      s.lo[i] = lo;
      s.up[i] = up;
      s.hl[i] = has_lower(lo) ? 1 : 0;
      s.hu[i] = has_upper(up) ? 1 : 0;
      if (has_lower(lo)) bmax = std::max(bmax, std::abs(lo));
      if (has_upper(up)) bmax = std::max(bmax, std::abs(up));
      m += static_cast<int>(s.hl[i] + s.hu[i]);
    }
  }
  if (!x0.allFinite()) {
    std::snprintf(message_, sizeof(message_), "x0: non-finite value");
    return QpStatus::NUMERICAL_ERROR;
  }
  gscale_ = gmax;
  // The dynamics in the kernels' padded layouts (fixed during the solve).
  for (int k = 0; k < N; ++k) {
    Stage& s = st_[k];
    rec_->load_dynamics(s, qp.BA[k]);
  }
  // Stationarity (relative) and primal residual to the tolerance; the mean
  // complementarity 1e4 times tighter (it bounds the error that the barrier
  // leaves on inactive constraints). A point within 10 x of all three is kept
  // as the fallback answer should the iteration break down later (huge
  // Sigma_i on degenerate constraints).
  const double tol_d = opt_.tolerance;
  const double tol_p = opt_.tolerance * (1 + bmax);
  const double tol_mu = 1e-4 * opt_.tolerance * (1 + gmax);
  bool have_best = false;
  double best_merit = std::numeric_limits<double>::infinity();

  // Start: u = 0, x from the dynamics; slacks at least 1, multipliers 1.
  tnx_ = x0;
  for (int k = 0; k < N; ++k) {
    w_[k].head(nx) = tnx_;
    w_[k].tail(dims_.nu).setZero();
    tnx2_ = qp.b[k];
    tnx2_.noalias() += qp.BA[k] * w_[k];
    tnx_ = tnx2_;
    pi_[k].setZero();
  }
  w_[N] = tnx_;
  auto values = [&](int k, const VectorXd& w) {
    Stage& s = st_[k];
    const auto& idx = dims_.idxb[k];
    for (int i = 0; i < s.nb; ++i) s.v[i] = w[idx[i]];
    if (s.ng > 0) s.v.tail(s.ng).noalias() = qp.C[k] * w;
  };
  const double fl = std::max(opt_.warm_floor, 1e-12);
  for (int k = 0; k <= N; ++k) {
    Stage& s = st_[k];
    values(k, w_[k]);
    if (warm) {
      for (int i = 0; i < s.nc; ++i) {
        s.sl[i] = s.hl[i] != 0 ? std::max(fl, s.v[i] - s.lo[i]) : 1.0;
        s.su[i] = s.hu[i] != 0 ? std::max(fl, s.up[i] - s.v[i]) : 1.0;
        s.ll[i] = s.hl[i] != 0 ? std::max(fl, s.ll[i]) : 0.0;
        s.lu[i] = s.hu[i] != 0 ? std::max(fl, s.lu[i]) : 0.0;
      }
      continue;
    }
    for (int i = 0; i < s.nc; ++i) {
      s.sl[i] = s.hl[i] != 0 ? std::max(1.0, s.v[i] - s.lo[i]) : 1.0;
      s.su[i] = s.hu[i] != 0 ? std::max(1.0, s.up[i] - s.v[i]) : 1.0;
      s.ll[i] = s.hl[i];
      s.lu[i] = s.hu[i];
    }
  }

  QpStatus status = QpStatus::MAX_ITERATIONS;
  double rp = 0, rd = 0, mu = 0;
  int it = 0;
  for (;; ++it) {
    // Residuals at the current point: r_p, complementarity, dynamics, r_d.
    rp = 0;
    double comp = 0;
    for (int k = 0; k <= N; ++k) {
      Stage& s = st_[k];
      values(k, w_[k]);
      for (int i = 0; i < s.nc; ++i) {
        if (s.hl[i] != 0) {
          s.rpl[i] = s.v[i] - s.lo[i] - s.sl[i];
          rp = std::max(rp, std::abs(s.rpl[i]));
          comp += s.sl[i] * s.ll[i];
        }
        if (s.hu[i] != 0) {
          s.rpu[i] = s.up[i] - s.v[i] - s.su[i];
          rp = std::max(rp, std::abs(s.rpu[i]));
          comp += s.su[i] * s.lu[i];
        }
      }
      if (k < N) {
        rec_->dynamics_residual(s, qp.b[k], w_[k], w_[k + 1]);
      }
    }
    dx0_ = x0 - w_[0].head(nx);
    mu = m > 0 ? comp / m : 0.0;
    rd = stationarity(qp);
    if (rd <= tol_d && rp <= tol_p && mu <= tol_mu) {
      status = QpStatus::OPTIMAL;
      break;
    }
    {
      const double merit = std::max({rd / tol_d, rp / tol_p, mu / tol_mu});
      if (merit <= 10 && merit < best_merit) {
        best_merit = merit;
        have_best = true;
        save_best();
      }
    }
    if (it >= max_it) break;
    for (int k = 0; k <= N; ++k) {
      Stage& s = st_[k];
      for (int i = 0; i < s.nc; ++i)
        // Capped: beyond this a Sigma only destroys the pivots of the Riccati
        // blocks; the residual form of the step corrects the approximation.
        s.sig[i] = std::min(kMaxSigma, (s.hl[i] != 0 ? s.ll[i] / s.sl[i] : 0.0) + (s.hu[i] != 0 ? s.lu[i] / s.su[i] : 0.0));
    }
    if (!factorize()) {
      // At the start (moderate Sigma) a failed block means H is not convex on
      // the feasible directions; later it is a breakdown (huge Sigma).
      status = it == 0 ? QpStatus::NOT_CONVEX : QpStatus::NUMERICAL_ERROR;
      break;
    }
    auto steps = [&](bool corrector) {
      // From dw (wn_): ds, dlambda; the largest feasible step.
      double ap = 1, ad = 1;
      for (int k = 0; k <= N; ++k) {
        Stage& s = st_[k];
        values(k, wn_[k]);
        for (int i = 0; i < s.nc; ++i) {
          if (s.hl[i] != 0) {
            const double tau = corrector ? s.tl[i] : 0.0;
            s.dsl[i] = s.v[i] + s.rpl[i];
            s.dll[i] = (tau - s.sl[i] * s.ll[i] - s.ll[i] * s.dsl[i]) / s.sl[i];
          } else {
            s.dsl[i] = s.dll[i] = 0;
          }
          if (s.hu[i] != 0) {
            const double tau = corrector ? s.tu[i] : 0.0;
            s.dsu[i] = -s.v[i] + s.rpu[i];
            s.dlu[i] = (tau - s.su[i] * s.lu[i] - s.lu[i] * s.dsu[i]) / s.su[i];
          } else {
            s.dsu[i] = s.dlu[i] = 0;
          }
        }
        ap = max_step(s.sl, s.dsl, s.hl, ap);
        ap = max_step(s.su, s.dsu, s.hu, ap);
        ad = max_step(s.ll, s.dll, s.hl, ad);
        ad = max_step(s.lu, s.dlu, s.hu, ad);
      }
      return std::min(ap, ad);
    };
    // Predictor.
    barrier_gradient(0, false, 0);
    sweep(dx0_);
    double alpha = steps(false);
    double sigma_mu = 0;
    if (m > 0) {
      double comp_aff = 0;
      for (int k = 0; k <= N; ++k) {
        Stage& s = st_[k];
        for (int i = 0; i < s.nc; ++i) {
          if (s.hl[i] != 0) comp_aff += (s.sl[i] + alpha * s.dsl[i]) * (s.ll[i] + alpha * s.dll[i]);
          if (s.hu[i] != 0) comp_aff += (s.su[i] + alpha * s.dsu[i]) * (s.lu[i] + alpha * s.dlu[i]);
        }
        s.asl = s.dsl;
        s.asu = s.dsu;
        s.all = s.dll;
        s.alu = s.dlu;
      }
      const double mu_aff = comp_aff / m;
      const double sigma = std::pow(std::min(1.0, mu_aff / std::max(mu, 1e-300)), 3);
      sigma_mu = sigma * mu;
      // Corrector (same factorization).
      barrier_gradient(0, true, sigma_mu);
      sweep(dx0_);
      alpha = steps(true);
    }
    const double step = std::min(1.0, 0.995 * alpha);
    for (int k = 0; k <= N; ++k) {
      Stage& s = st_[k];
      w_[k] += step * wn_[k];
      s.sl += step * s.dsl;
      s.su += step * s.dsu;
      s.ll += step * s.dll;
      s.lu += step * s.dlu;
      if (k < N) pi_[k] += step * pin_[k];
    }
    if (!std::isfinite(mu)) {
      status = QpStatus::NUMERICAL_ERROR;
      break;
    }
  }
  if (status != QpStatus::OPTIMAL && have_best) {
    restore_best();
    status = QpStatus::OPTIMAL;
  }
  if (status == QpStatus::MAX_ITERATIONS && rp > std::sqrt(tol_p)) status = QpStatus::INFEASIBLE;
  have_warm_ = status == QpStatus::OPTIMAL;
  for (int k = 0; k <= N; ++k) {
    Stage& s = st_[k];
    for (int i = 0; i < s.nb; ++i) yb_[k][i] = s.lu[i] - s.ll[i];
    for (int i = 0; i < s.ng; ++i) yg_[k][i] = s.lu[s.nb + i] - s.ll[s.nb + i];
  }
  inf.iterations = it;
  inf.kkt_residual = std::max({rd, rp, mu});
  int active = 0;
  for (int k = 0; k <= N; ++k)
    for (int i = 0; i < st_[k].nc; ++i) active += (st_[k].ll[i] > st_[k].sl[i]) || (st_[k].lu[i] > st_[k].su[i]);
  inf.active_constraints = active;
  if (status == QpStatus::MAX_ITERATIONS)
    std::snprintf(message_, sizeof(message_), "no convergence in %d iterations (rd %.2e, rp %.2e, mu %.2e)", it, rd,
                  rp, mu);
  else if (status == QpStatus::INFEASIBLE && message_[0] == 0)
    std::snprintf(message_, sizeof(message_), "primal residual %.2e after %d iterations: infeasible", rp, it);
  return status;
}

}  // namespace liftmpc
