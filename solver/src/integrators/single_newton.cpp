// SINGLE_NEWTON: eq. (19)-(20). M = I (x) H + h A~ (x) J with A~ the Single
// Newton approximation of A (inv(A~) = gamma W (I - E) inv(W), coefficients of
// Gonzalez-Pinto et al. 1995 / 2001, see collocation.cpp), H and J of the first
// stage of the first step, reused over the Ns steps. With g = gamma / h:
//   (g H + J) y^_i = r^_i + g H sum_{l<i} E_il y^_l,   r^ = (g (I - E) inv(W) (x) I) r,
//   y = (W (x) I) y^,
// i.e. one LU of the nk x nk matrix g H + J and S sequential solves.
// S = 1: A~ = A (1x1), so the scheme is the exact Newton matrix of step 1.
#include <vector>

#include "collocation_integrator.hpp"

namespace liftmpc::detail {
namespace {

class SingleNewtonIntegrator final : public LiftedIntegrator {
 public:
  SingleNewtonIntegrator(const Model& m, const IntegratorSettings& s, double Ts,
                         CollocationTableau t, SingleNewtonTableau sn)
      : LiftedIntegrator(m, s, Ts, std::move(t)), sn_(std::move(sn)) {
    blocked_ = true;
    g_ = sn_.gamma / h_;
    Pt_ = (g_ * (Mat::Identity(S_, S_) - sn_.E) * sn_.Winv).transpose();
    Wt_ = sn_.W.transpose();
    Minv_.setZero(nk_, nk_);
    MinvFx_.setZero(nk_, nx_);
    piv_.assign(static_cast<std::size_t>(nk_), 0);
    col_.setZero(nk_);
    rhat_.setZero(n_ * (1 + nw_));
    y_.setZero(n_ * (1 + nw_));
    acc_.setZero(nk_, 1 + nw_);
  }

 protected:
  int jacobian_stages_step1() const override { return 1; }  // H(0), Fx(0)

  bool factorize_approx() override {
    // The explicit inverse of g H + J (nk x nk) by Gauss-Jordan (same pivots
    // as LU with partial pivoting): applying it is one matrix product per
    // stage, much faster than triangular solves with 1 + nw right-hand sides.
    Minv_ = g_ * H(0);
    Minv_.leftCols(nx_) += Fx(0);
    if (!gauss_jordan_inverse(nk_, Minv_.data(), nk_, piv_.data(), col_.data())) return false;
    // The E coupling needs M^-1 g H = M^-1 (M - J) = I - [M^-1 Fx, 0]: only nx columns.
    MinvFx_.noalias() = Minv_ * Fx(0);
    return true;
  }

  void solve_approx() override {
    const Eigen::Index blk = static_cast<Eigen::Index>(nk_) * (1 + nw_);
    // r^ = (g (I - E) inv(W) (x) I) r: one product on the stage-blocked layout.
    Eigen::Map<Mat>(rhat_.data(), blk, S_).noalias() =
        Eigen::Map<const Mat>(rhsb_.data(), blk, S_) * Pt_;
    // y^_i = M^-1 r^_i + M^-1 g H sum_{l<i} E_il y^_l   (eq. 20, sequential)
    //      = M^-1 r^_i + acc_i - [M^-1 Fx 0] acc_i,      acc_i = sum_{l<i} E_il y^_l.
    Eigen::Map<Mat>(y_.data(), nk_, (1 + nw_) * S_).noalias() =
        Minv_ * Eigen::Map<const Mat>(rhat_.data(), nk_, (1 + nw_) * S_);
    for (int i = 1; i < S_; ++i) {
      acc_ = sn_.E(i, 0) * Eigen::Map<const Mat>(y_.data(), nk_, 1 + nw_);
      for (int l = 1; l < i; ++l)
        acc_ += sn_.E(i, l) * Eigen::Map<const Mat>(y_.data() + l * blk, nk_, 1 + nw_);
      auto yi = Eigen::Map<Mat>(y_.data() + i * blk, nk_, 1 + nw_);
      yi += acc_;
      yi.noalias() -= MinvFx_ * acc_.topRows(nx_);
    }
    // y = (W (x) I) y^
    Eigen::Map<Mat>(solb_.data(), blk, S_).noalias() =
        Eigen::Map<const Mat>(y_.data(), blk, S_) * Wt_;
  }

 private:
  SingleNewtonTableau sn_;
  double g_ = 0.0;
  Mat Pt_;  ///< (gamma/h (I - E) inv(W))^T
  Mat Wt_;  ///< W^T
  Mat Minv_;    ///< (g H + J)^-1
  Mat MinvFx_;  ///< (g H + J)^-1 Fx
  std::vector<int> piv_;
  Vec col_;
  Vec rhat_, y_;
  Mat acc_;
};

}  // namespace

std::unique_ptr<Integrator> make_single_newton(const Model& m, const IntegratorSettings& s,
                                               double Ts, CollocationTableau t,
                                               std::string* error) {
  SingleNewtonTableau sn;
  if (!single_newton_tableau(s.stages, &sn, error)) return nullptr;
  return std::make_unique<SingleNewtonIntegrator>(m, s, Ts, std::move(t), std::move(sn));
}

}  // namespace liftmpc::detail
