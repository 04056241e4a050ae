// The stage-wise QP path: the Gauss-Newton QP in ShootingMemory handed to
// RiccatiIpmSolver as it is (no condensing), so that the cost of both phases
// grows linearly in N. The preparation only copies the linearization (the
// interior point's factorization depends on its iterates, so it runs in the
// feedback); the feedback embeds x0 and the bounds and solves.
//
// Warm start: the interior point starts from the previous sample's multipliers
// (same stage, at least 1e-3) with the slacks at the initial point's distances to
// the bounds (at least 1e-3), RiccatiIpmOptions::warm_start; the cold start
// (slacks >= 1, multipliers 1) after a failed solve. With the tolerance at 1e-12
// the delta robot's QPs take 6 iterations instead of 8 (docs/qp.md).
#include <algorithm>
#include <chrono>
#include <cmath>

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

class RiccatiPath final : public QpPath {
 public:
  explicit RiccatiPath(const OcpLayout& l) : L_(l), qp_(stage_dims(l)), ipm_(qp_.dims) {
    RiccatiIpmOptions o;
    o.max_iterations = std::min(l.options.max_qp_iterations, 200);
    o.tolerance = 1e-12;
    o.warm_start = true;
    o.warm_floor = 1e-3;
    ipm_.set_options(o);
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
    dxf_.setZero(nx, N + 1);
    lam_.setZero(nx, N + 1);
    gu_.setZero(l.nu);
    tmp_.setZero(nx);
    dx0_.setZero(nx);
  }
  QpSolverKind kind() const override { return QpSolverKind::RICCATI; }

  bool prepare(const ShootingMemory& s, const char**) override {
    const int N = L_.N, nx = L_.nx;
    for (int k = 0; k < N; ++k) {
      qp_.BA[k] = s.dphi[k];
      qp_.b[k] = s.d.col(k);
      qp_.H[k] = s.Q[k];
      qp_.H[k].diagonal().tail(L_.nu).array() += L_.options.hessian_regularization;
      qp_.g[k] = s.q.col(k);
    }
    qp_.H[N] = s.QN;
    qp_.g[N] = s.qN;
    (void)nx;
    return true;
  }

  QpPathResult solve(const double* x0p, ShootingMemory& s) override {
    const int N = L_.N, nx = L_.nx, nu = L_.nu;
    // Bounds in step variables.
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
    for (int i = 0; i < nx; ++i) dx0_[i] = x0p[i] - s.X(i, 0);
    QpPathResult res;
    QpInfo info;
    const auto tq = Clock::now();
    res.status = ipm_.solve(qp_, dx0_, &info);
    res.qp_us = std::chrono::duration<double, std::micro>(Clock::now() - tq).count();
    res.iterations = info.iterations;
    if (res.status != QpStatus::OPTIMAL) return res;
    const auto& w = ipm_.w();
    for (int k = 0; k < N; ++k) {
      s.dX.col(k) = w[k].head(nx);
      s.dU.col(k) = w[k].tail(nu);
    }
    s.dX.col(N) = w[N];
    res.stationarity = condensed_stationarity(s);
    return res;
  }

 private:
  /// inf-norm of the condensed QP's gradient at du = 0 plus the constraint
  /// terms with the IPM's multipliers (the quantity the condensed path reports):
  /// an adjoint sweep along the free trajectory.
  double condensed_stationarity(const ShootingMemory& s) {
    const int N = L_.N, nx = L_.nx, nu = L_.nu;
    dxf_.col(0) = dx0_;
    for (int k = 0; k < N; ++k) {
      dxf_.col(k + 1).noalias() = s.dphi[k].leftCols(nx) * dxf_.col(k);
      dxf_.col(k + 1) += s.d.col(k);
    }
    const auto& yb = ipm_.y_bounds();
    const auto& yg = ipm_.y_general();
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
      gu_.noalias() = s.dphi[k].rightCols(nu).transpose() * lam_.col(k + 1);
      gu_.noalias() += s.Q[k].bottomLeftCorner(nu, nx) * dxf_.col(k);
      gu_ += s.q.col(k).tail(nu);
      tmp_.noalias() = s.dphi[k].leftCols(nx).transpose() * lam_.col(k + 1);
      lam_.col(k).noalias() = s.Q[k].topLeftCorner(nx, nx) * dxf_.col(k);
      lam_.col(k) += s.q.col(k).head(nx);
      lam_.col(k) += tmp_;
      add_multipliers(k, lam_.col(k), gu_);
      if (nu > 0) r = std::max(r, gu_.cwiseAbs().maxCoeff());
    }
    return r;
  }

  const OcpLayout& L_;
  OcpQp qp_;
  RiccatiIpmSolver ipm_;
  MatrixXd dxf_, lam_;
  VectorXd gu_, tmp_, dx0_;
};

}  // namespace

std::unique_ptr<QpPath> make_riccati_path(const OcpLayout& layout) { return std::make_unique<RiccatiPath>(layout); }

}  // namespace liftmpc::rti
