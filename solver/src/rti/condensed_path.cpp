// Full condensing + dense QP (the short-horizon path).
//
// With the linearized dynamics dx_{k+1} = A_k dx_k + B_k du_k + d_k the states
// are dx_k = dxf_k + sum_{j<k} G_{k,j} du_j, where dxf is the "free" trajectory
// (du = 0) from dx_0 = x0 - xbar_0 and G_{k,j} = A_{k-1} ... A_{j+1} B_j. The
// condensed Hessian follows from the cost-to-go matrices P_N = Qxx_N,
// P_k = Qxx_k + A_k' P_{k+1} A_k:
//   H_jj = B_j' P_{j+1} B_j + Quu_j,   H_ij = (B_i' P_{i+1} A_i + Qux_i) G_{i,j}  (i > j).
// None of this depends on x0, so it is all done in prepare() together with the
// QP's factorization. The gradient and the constraint bounds depend on x0 only
// through dxf, which solve() computes with one forward and one backward
// (adjoint) sweep: O(N nx^2).
#include <algorithm>
#include <chrono>

#include "../integrators/small_kernels.hpp"
#include "qp_path.hpp"

namespace liftmpc::rti {

namespace {

using Eigen::MatrixXd;
using Eigen::VectorXd;
using Clock = std::chrono::steady_clock;
namespace kern = liftmpc::detail::kern;

/// Condensing of the stage-wise QP into one over du (N nu variables) with the
/// state bounds and D rows as general rows; and the x0-dependent parts.
class Condenser {
 public:
  explicit Condenser(const OcpLayout& l) : L_(l) {
    const int N = l.N, nx = l.nx, nu = l.nu, nw = nx + nu;
    nqp_ = N * nu;
    mqp_ = l.n_rows();
    // Padded column-major storage for the register-blocked kernels
    // (integrators/small_kernels.hpp): every column of a left operand or a
    // product has a multiple of 8 rows; the padding rows stay zero.
    ldx_ = kern::pad8(nx);
    ldw_ = kern::pad8(nw);
    ldu_ = kern::pad8(std::max(nu, 1));
    Pbuf_.setZero(ldx_, nx * (N + 1));
    PBA_.setZero(ldx_, nw);
    BAt_.setZero(ldw_, nx);
    W_.setZero(ldw_, nw);
    Ap_.setZero(ldx_, nx);
    Mbuf_.setZero(ldu_, nx * N);
    Htmp_.setZero(ldu_, std::max(nqp_, 1));
    G_.setZero(N * ldx_, nqp_);
    Hc_.setZero(nqp_, nqp_);
    Ac_.setZero(mqp_, nqp_);
    dxf_.setZero(nx, N + 1);
    lam_.setZero(nx, N + 1);
    g_.setZero(nqp_);
    lb_.setZero(nqp_);
    ub_.setZero(nqp_);
    lbA_.setZero(mqp_);
    ubA_.setZero(mqp_);
    tmp_nx_.setZero(nx);
    tmp_nw_.setZero(nx + nu);
    tmp_grad_.setZero(nqp_);
  }
  int nqp() const { return nqp_; }
  int mqp() const { return mqp_; }
  const MatrixXd& H() const { return Hc_; }
  const MatrixXd& A() const { return Ac_; }

  void condense(const ShootingMemory& s) {
    using kern::gemm;
    const int N = L_.N, nx = L_.nx, nu = L_.nu, nw = nx + nu;
    const int mrx = ldx_ / 8, mrw = ldw_ / 8, mru = ldu_ / 8;
    const auto& dphi = s.dphi;
    const auto& Q = s.Q;
    const kern::Idx ldG = G_.rows();
    // Cost-to-go P_k (padded, column block k of Pbuf_) and, from
    // W = [A B]' P_{k+1} [A B]:  P_k = Qxx_k + A'PA,  M_k = Qux_k + B'PA,
    // H_kk = Quu_k + B'PB.
    Pbuf_.block(0, N * nx, nx, nx) = s.QN;
    for (int k = N - 1; k >= 0; --k) {
      const double* BA = dphi[k].data();  // nx x nw, column-major, ld nx
      gemm(kern::SET, mrx, nx, nw, Pbuf_.data() + (k + 1) * nx * ldx_, ldx_, BA, nx, PBA_.data(), ldx_);
      BAt_.topRows(nw) = dphi[k].transpose();
      gemm(kern::SET, mrw, nx, nw, BAt_.data(), ldw_, PBA_.data(), ldx_, W_.data(), ldw_);
      auto Mk = Mbuf_.block(0, k * nx, nu, nx);
      Mk = W_.block(nx, 0, nu, nx) + Q[k].bottomLeftCorner(nu, nx);
      Hc_.block(k * nu, k * nu, nu, nu) = W_.block(nx, nx, nu, nu) + Q[k].bottomRightCorner(nu, nu);
      if (k >= 1) Pbuf_.block(0, k * nx, nx, nx) = W_.topLeftCorner(nx, nx) + Q[k].topLeftCorner(nx, nx);
    }
    // G_{k,j} (row block k-1 of G_, ldx_ rows each): G_{j+1,j} = B_j,
    // G_{k+1,j} = A_k G_{k,j}.
    for (int k = 0; k < N; ++k) {
      if (k >= 1) {
        Ap_.topRows(nx) = dphi[k].leftCols(nx);
        gemm(kern::SET, mrx, nx, k * nu, Ap_.data(), ldx_, G_.data() + (k - 1) * ldx_, ldG, G_.data() + k * ldx_,
             ldG);
      }
      G_.block(k * ldx_, k * nu, nx, nu) = dphi[k].rightCols(nu);
    }
    // Off-diagonal Hessian blocks H_ij = M_i G_{i,j}, i > j (G_{i,j} at row block i-1).
    for (int i = 1; i < N; ++i) {
      gemm(kern::SET, mru, nx, i * nu, Mbuf_.data() + i * nx * ldu_, ldu_, G_.data() + (i - 1) * ldx_, ldG,
           Htmp_.data(), ldu_);
      Hc_.block(i * nu, 0, nu, i * nu) = Htmp_.block(0, 0, nu, i * nu);
      Hc_.block(0, i * nu, i * nu, nu) = Htmp_.block(0, 0, nu, i * nu).transpose();
    }
    Hc_.diagonal().array() += L_.options.hessian_regularization;
    // Constraint rows.
    for (int r = 0; r < mqp_; ++r) {
      const ConstraintRow& c = L_.rows[r];
      auto row = Ac_.row(r);
      row.setZero();
      if (!c.general) {
        row.head(c.stage * nu) = G_.row((c.stage - 1) * ldx_ + c.idx).head(c.stage * nu);
      } else {
        if (c.stage >= 1)
          row.head(c.stage * nu).noalias() =
              L_.Dx.row(c.idx) * G_.block((c.stage - 1) * ldx_, 0, nx, c.stage * nu);
        row.segment(c.stage * nu, nu) = L_.Du.row(c.idx);
      }
    }
  }

  /// Free trajectory, condensed gradient and bounds at x0.
  void embed(const double* x0p, const ShootingMemory& s) {
    const int N = L_.N, nx = L_.nx, nu = L_.nu;
    const auto& dphi = s.dphi;
    const auto& Q = s.Q;
    Eigen::Map<const VectorXd> x0(x0p, nx);
    dxf_.col(0) = x0 - s.X.col(0);
    for (int k = 0; k < N; ++k) {
      dxf_.col(k + 1).noalias() = dphi[k].leftCols(nx) * dxf_.col(k);
      dxf_.col(k + 1) += s.d.col(k);
    }
    lam_.col(N).noalias() = s.QN * dxf_.col(N);
    lam_.col(N) += s.qN;
    for (int k = N - 1; k >= 0; --k) {
      tmp_nx_.noalias() = dphi[k].leftCols(nx).transpose() * lam_.col(k + 1);
      g_.segment(k * nu, nu).noalias() = dphi[k].rightCols(nu).transpose() * lam_.col(k + 1);
      g_.segment(k * nu, nu).noalias() += Q[k].bottomLeftCorner(nu, nx) * dxf_.col(k);
      g_.segment(k * nu, nu) += s.q.col(k).tail(nu);
      if (k >= 1) {
        lam_.col(k).noalias() = Q[k].topLeftCorner(nx, nx) * dxf_.col(k);
        lam_.col(k) += s.q.col(k).head(nx);
        lam_.col(k) += tmp_nx_;
      }
    }
    for (int k = 0; k < N; ++k) {
      lb_.segment(k * nu, nu) = L_.lbu - s.U.col(k);
      ub_.segment(k * nu, nu) = L_.ubu - s.U.col(k);
    }
    for (int r = 0; r < mqp_; ++r) {
      const ConstraintRow& c = L_.rows[r];
      double off;
      if (!c.general) {
        off = s.X(c.idx, c.stage) + dxf_(c.idx, c.stage);
      } else {
        off = L_.Dx.row(c.idx).dot(s.X.col(c.stage) + dxf_.col(c.stage)) + L_.Du.row(c.idx).dot(s.U.col(c.stage));
      }
      lbA_(r) = c.lower - off;
      ubA_(r) = c.upper - off;
    }
  }

  /// inf-norm of g + y_b + A' y_A.
  double stationarity(const VectorXd& yb, const VectorXd& yA) {
    tmp_grad_ = g_ + yb;
    tmp_grad_.noalias() += Ac_.transpose() * yA;
    return nqp_ > 0 ? tmp_grad_.cwiseAbs().maxCoeff() : 0.0;
  }

  /// The state step from the control step: dx_{k+1} = A_k dx_k + B_k du_k + d_k.
  void expand(const VectorXd& z, ShootingMemory& s) {
    const int N = L_.N, nx = L_.nx, nu = L_.nu;
    for (int k = 0; k < N; ++k) s.dU.col(k) = z.segment(k * nu, nu);
    s.dX.col(0) = dxf_.col(0);
    for (int k = 0; k < N; ++k) {
      tmp_nw_.head(nx) = s.dX.col(k);
      tmp_nw_.tail(nu) = s.dU.col(k);
      s.dX.col(k + 1).noalias() = s.dphi[k] * tmp_nw_;
      s.dX.col(k + 1) += s.d.col(k);
    }
  }

  const VectorXd& g() const { return g_; }
  const VectorXd& lb() const { return lb_; }
  const VectorXd& ub() const { return ub_; }
  const VectorXd& lbA() const { return lbA_; }
  const VectorXd& ubA() const { return ubA_; }

 private:
  const OcpLayout& L_;
  int nqp_ = 0, mqp_ = 0, ldx_ = 0, ldw_ = 0, ldu_ = 0;
  MatrixXd Pbuf_, PBA_, BAt_, W_, Ap_, Mbuf_, Htmp_;
  MatrixXd G_, Hc_, Ac_;
  MatrixXd dxf_, lam_;
  VectorXd g_, lb_, ub_, lbA_, ubA_, tmp_nx_, tmp_nw_, tmp_grad_;
};

class CondensedPath final : public QpPath {
 public:
  explicit CondensedPath(const OcpLayout& l) : cond_(l) {
    QpOptions qo;
    qo.max_iterations = l.options.max_qp_iterations;
    // Follow the previous sample's active set (factorized in the preparation
    // phase): the feedback solve then needs ~2 active-set changes instead of ~12
    // (docs/qp.md).
    qo.warm_start = true;
    qp_ = std::make_unique<DenseQpSolver>(cond_.nqp(), cond_.mqp(), qo);
  }
  QpSolverKind kind() const override { return QpSolverKind::DENSE; }

  bool prepare(const ShootingMemory& s, const char** error) override {
    cond_.condense(s);
    const QpStatus hs = qp_->set_problem(cond_.H(), cond_.A());
    if (hs != QpStatus::OPTIMAL) {
      *error = hs == QpStatus::NOT_CONVEX ? "condensed Hessian: NOT_CONVEX" : "condensed Hessian: NUMERICAL_ERROR";
      return false;
    }
    return true;
  }

  QpPathResult solve(const double* x0, ShootingMemory& s) override {
    cond_.embed(x0, s);
    QpPathResult res;
    QpInfo info;
    const auto tq = Clock::now();
    res.status = qp_->solve(cond_.g(), cond_.lb(), cond_.ub(), cond_.lbA(), cond_.ubA(), &info);
    res.qp_us = std::chrono::duration<double, std::micro>(Clock::now() - tq).count();
    res.iterations = info.iterations;
    if (res.status == QpStatus::OPTIMAL) {
      res.stationarity = cond_.stationarity(qp_->y_bounds(), qp_->y_A());
      cond_.expand(qp_->z(), s);
    }
    return res;
  }

 private:
  Condenser cond_;
  std::unique_ptr<DenseQpSolver> qp_;
};

}  // namespace

std::unique_ptr<QpPath> make_condensed_path(const OcpLayout& layout) {
  return std::make_unique<CondensedPath>(layout);
}

}  // namespace liftmpc::rti
