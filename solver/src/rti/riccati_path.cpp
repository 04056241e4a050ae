// The stage-wise QP path: the Gauss-Newton QP in ShootingMemory solved without
// condensing, so that the cost of both phases grows linearly in N.
//
// Preparation (everything but x0 is known): the linearization and the bounds
// in step variables are copied into an OcpQp, and RiccatiActiveSetSolver
// solves it at the predicted x0 (a zero step from the linearization point)
// from the previous sample's working set, shifted with the trajectory: all
// Riccati factorizations happen here. Feedback: the prepared solution moved to
// the actual x0 by one forward sweep of the prepared recursion (exact while the
// working set stays optimal; otherwise refinement and working-set changes).
//
// Fallback: when the active-set rule does not settle within a few changes
// (typically the first sample after a large change of the reference), the
// interior point RiccatiIpmSolver solves the QP - in the preparation at the
// predicted x0, whose active set then seeds the active-set solver, or in the
// feedback at the actual x0 (warm-started from the previous sample's
// multipliers, docs/qp.md).
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstddef>

#include "../integrators/small_kernels.hpp"
#include "liftmpc/ocp_qp.hpp"
#include "qp_path.hpp"

namespace liftmpc::rti {

namespace {

using Eigen::MatrixXd;
using Eigen::VectorXd;
using Clock = std::chrono::steady_clock;

OcpQpDims stage_dims(const OcpLayout& l) {
  OcpQpDims d = OcpQpDims::uniform(l.N, l.nx, l.nu);
  for (int k = 0; k <= l.N; ++k) {
    if (k < l.N)
      for (int j = 0; j < l.nu; ++j)
        if (std::isfinite(l.lbu[j]) || std::isfinite(l.ubu[j])) d.idxb[k].push_back(l.nx + j);
    int ng = 0;
    for (int r = l.stage_row_begin[k]; r < l.stage_row_begin[k + 1]; ++r) {
      if (l.rows[r].general)
        ++ng;
      else
        d.idxb[k].push_back(l.rows[r].idx);
    }
    d.ng[k] = ng;
  }
  return d;
}

/// y(0..rows) += A(0..rows, 0..cols) x (column-major, ld), by columns (vectorizes).
inline void axpy_columns(const double* __restrict A, int ld, int rows, int cols, const double* __restrict x,
                         double* __restrict y) {
  for (int j = 0; j < cols; ++j) {
    const double xj = x[j];
    const double* a = A + static_cast<std::ptrdiff_t>(j) * ld;
    for (int i = 0; i < rows; ++i) y[i] += a[i] * xj;
  }
}

/// a . b over n entries, 8 partial sums at a time.
inline double dot(const double* a, const double* b, int n) {
  namespace kern = detail::kern;
  int i = 0;
  double v = 0;
  if (n >= 8) {
    kern::v8d acc = kern::load(a) * kern::load(b);
    for (i = 8; i + 8 <= n; i += 8) acc += kern::load(a + i) * kern::load(b + i);
    v = ((acc[0] + acc[1]) + (acc[2] + acc[3])) + ((acc[4] + acc[5]) + (acc[6] + acc[7]));
  }
  for (; i < n; ++i) v += a[i] * b[i];
  return v;
}

class RiccatiPath final : public QpPath {
 public:
  explicit RiccatiPath(const OcpLayout& l) : L_(l), qp_(stage_dims(l)), ipm_(qp_.dims), as_(qp_.dims) {
    RiccatiIpmOptions o;
    o.max_iterations = std::min(l.options.max_qp_iterations, 200);
    o.tolerance = 1e-12;
    o.warm_start = true;
    o.warm_floor = 1e-3;
    ipm_.set_options(o);
    RiccatiActiveSetOptions ao;
    // Beyond a few working-set changes the interior point (then the active
    // set from its answer) is cheaper than one change at a time.
    ao.max_changes = 8;
    as_.set_options(ao);
    const int N = l.N, nx = l.nx;
    // General rows: the D rows of each stage (stage-constant matrix).
    for (int k = 0; k < N; ++k) {
      int g = 0;
      for (int r = l.stage_row_begin[k]; r < l.stage_row_begin[k + 1]; ++r) {
        if (!l.rows[r].general) continue;
        qp_.C[k].row(g).head(nx) = l.Dx.row(l.rows[r].idx);
        qp_.C[k].row(g).tail(l.nu) = l.Du.row(l.rows[r].idx);
        ++g;
      }
    }
    Hshared_.setZero(l.nw, l.nw);
    dxf_.setZero(nx, N + 1);
    lam_.setZero(nx, N + 1);
    gu_.setZero(l.nu);
    dx0_.setZero(nx);
    zero_.setZero(nx);
  }
  QpSolverKind kind() const override { return QpSolverKind::RICCATI; }

  bool prepare(const ShootingMemory& s, const char**) override {
    const int N = L_.N, nu = L_.nu;
    // No copies of the matrices: the QP's [A B]_k are views of the linearization, its
    // H_k one shared matrix when the stage cost's Hessian is the same at every stage
    // (else the QP's own per-stage copies), plus the regularization of the Quu block;
    // H_N is QN itself.
    const bool shared = s.constant_stage_hessians();
    if (shared) {
      Hshared_ = s.Q[0];
      Hshared_.diagonal().tail(nu).array() += L_.options.hessian_regularization;
    }
    for (int k = 0; k < N; ++k) {
      qp_.bind_BA(k, s.dphi[k].data());
      if (shared) {
        qp_.bind_H(k, Hshared_.data());
      } else {
        qp_.bind_H(k, nullptr);  // the QP's own array
        qp_.H[k] = s.Q[k];
        qp_.H[k].diagonal().tail(nu).array() += L_.options.hessian_regularization;
      }
      qp_.b[k] = s.d.col(k);
      qp_.g[k] = s.q.col(k);
    }
    qp_.bind_H(N, s.QN.data());
    qp_.g[N] = s.qN;
    // Bounds in step variables (known before x0).
    for (int k = 0; k <= N; ++k) {
      int b = 0, g = 0;
      if (k < N)
        for (int j = 0; j < nu; ++j)
          if (std::isfinite(L_.lbu[j]) || std::isfinite(L_.ubu[j])) {
            qp_.lb[k][b] = L_.lbu[j] - s.U(j, k);
            qp_.ub[k][b] = L_.ubu[j] - s.U(j, k);
            ++b;
          }
      for (int r = L_.stage_row_begin[k]; r < L_.stage_row_begin[k + 1]; ++r) {
        const ConstraintRow& c = L_.rows[r];
        if (!c.general) {
          qp_.lb[k][b] = c.lower - s.X(c.idx, k);
          qp_.ub[k][b] = c.upper - s.X(c.idx, k);
          ++b;
        } else {
          const double off = L_.Dx.row(c.idx).dot(s.X.col(k)) + L_.Du.row(c.idx).dot(s.U.col(k));
          qp_.lg[k][g] = c.lower - off;
          qp_.ug[k][g] = c.upper - off;
          ++g;
        }
      }
    }
    // The active-set solver at the predicted x0 (a zero step from the
    // linearization point): every factorization happens here. Should its
    // working set not settle, the interior point finds the active set here
    // (still before x0 is known) and the active-set solver starts from it.
    if (s.shifts != shifts_) {
      as_.shift_working_set();
      shifts_ = s.shifts;
    }
    use_as_ = as_.prepare(qp_, zero_) == QpStatus::OPTIMAL;
    if (!use_as_ && ipm_.solve(qp_, zero_) == QpStatus::OPTIMAL) {
      as_.set_working_set(ipm_.y_bounds(), ipm_.y_general(), kActiveThreshold);
      use_as_ = as_.prepare(qp_, zero_) == QpStatus::OPTIMAL;
    }
    return true;
  }

  QpPathResult solve(const double* x0p, ShootingMemory& s) override {
    const int N = L_.N, nx = L_.nx, nu = L_.nu;
    for (int i = 0; i < nx; ++i) dx0_[i] = x0p[i] - s.X(i, 0);
    QpPathResult res;
    QpInfo info;
    const auto tq = Clock::now();
    const std::vector<VectorXd>* w = nullptr;
    if (use_as_) {
      res.status = as_.solve(dx0_, &info);
      res.iterations = info.iterations;
      if (res.status == QpStatus::OPTIMAL) {
        w = &as_.w();
        yb_ = &as_.y_bounds();
        yg_ = &as_.y_general();
      }
    }
    if (!w) {
      // Fallback: the interior point (its active set seeds the next preparation).
      const int it = res.iterations;
      res.status = ipm_.solve(qp_, dx0_, &info);
      res.iterations = it + info.iterations;
      if (res.status == QpStatus::OPTIMAL) {
        w = &ipm_.w();
        yb_ = &ipm_.y_bounds();
        yg_ = &ipm_.y_general();
        as_.set_working_set(ipm_.y_bounds(), ipm_.y_general(), kActiveThreshold);
      }
    }
    res.qp_us = std::chrono::duration<double, std::micro>(Clock::now() - tq).count();
    if (res.status != QpStatus::OPTIMAL) return res;
    for (int k = 0; k < N; ++k) {
      s.dX.col(k) = (*w)[k].head(nx);
      s.dU.col(k) = (*w)[k].tail(nu);
    }
    s.dX.col(N) = (*w)[N];
    res.stationarity = condensed_stationarity(s);
    return res;
  }

  /// inf-norm of the condensed QP's gradient at du = 0 plus the constraint
  /// terms with the IPM's multipliers (the quantity the condensed path reports):
  /// an adjoint sweep along the free trajectory.
  double condensed_stationarity(const ShootingMemory& s) {
    // Raw loops on the column-major [A B]_k (ld = nx) and H_k: the dynamic-size gemv
    // of Eigen cost more than the arithmetic at these sizes (18 x 21 for the delta robot).
    const int N = L_.N, nx = L_.nx, nu = L_.nu, nw = nx + nu;
    dxf_.col(0) = dx0_;
    for (int k = 0; k < N; ++k) {
      double* y = dxf_.col(k + 1).data();
      for (int i = 0; i < nx; ++i) y[i] = s.d(i, k);
      axpy_columns(s.dphi[k].data(), nx, nx, nx, dxf_.col(k).data(), y);
    }
    const auto& yb = *yb_;
    const auto& yg = *yg_;
    auto add_multipliers = [&](int k, Eigen::Ref<VectorXd> gx, Eigen::Ref<VectorXd> gu) {
      const auto& idx = qp_.dims.idxb[k];
      for (std::size_t i = 0; i < idx.size(); ++i) {
        if (idx[i] < nx)
          gx[idx[i]] += yb[k][static_cast<Eigen::Index>(i)];
        else
          gu[idx[i] - nx] += yb[k][static_cast<Eigen::Index>(i)];
      }
      if (qp_.dims.ng[k] > 0) {
        gx.noalias() += qp_.C[k].leftCols(nx).transpose() * yg[k];
        if (k < N) gu.noalias() += qp_.C[k].rightCols(nu).transpose() * yg[k];
      }
    };
    lam_.col(N).noalias() = s.QN * dxf_.col(N);
    lam_.col(N) += s.qN;
    add_multipliers(N, lam_.col(N), gu_);  // gu_ unused at N (no u)
    double r = 0;
    for (int k = N - 1; k >= 0; --k) {
      const double* BA = s.dphi[k].data();
      const double* H = qp_.H[k].data();
      const double* l1 = lam_.col(k + 1).data();
      const double* x = dxf_.col(k).data();
      double* lk = lam_.col(k).data();
      // gu = B' lam_{k+1} + H_ux dxf_k + q_u (H_ux' = H_xu: the columns nx.. of H, symmetric).
      for (int j = 0; j < nu; ++j)
        gu_[j] = dot(BA + static_cast<std::ptrdiff_t>(nx + j) * nx, l1, nx) +
                 dot(H + static_cast<std::ptrdiff_t>(nx + j) * nw, x, nx) + s.q(nx + j, k);
      // lam_k = A' lam_{k+1} + q_x + H_xx dxf_k.
      for (int i = 0; i < nx; ++i) lk[i] = dot(BA + static_cast<std::ptrdiff_t>(i) * nx, l1, nx) + s.q(i, k);
      axpy_columns(H, nw, nx, nx, x, lk);
      add_multipliers(k, lam_.col(k), gu_);
      if (nu > 0) r = std::max(r, gu_.cwiseAbs().maxCoeff());
    }
    return r;
  }

  const OcpLayout& L_;
  OcpQp qp_;
  MatrixXd Hshared_;  // H_k of every stage k < N when the stage Hessians are constant
  RiccatiIpmSolver ipm_;
  RiccatiActiveSetSolver as_;
  bool use_as_ = false;
  long shifts_ = 0;
  const std::vector<VectorXd>* yb_ = nullptr;
  const std::vector<VectorXd>* yg_ = nullptr;
  VectorXd zero_;
  static constexpr double kActiveThreshold = 1e-8;
  MatrixXd dxf_, lam_;
  VectorXd gu_, dx0_;
};

}  // namespace

std::unique_ptr<QpPath> make_riccati_path(const OcpLayout& layout) { return std::make_unique<RiccatiPath>(layout); }

}  // namespace liftmpc::rti
