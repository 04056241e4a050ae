// SINGLE_NEWTON: eq. (19)-(20). M = I (x) H + h A~ (x) J with A~ the Single
// Newton approximation of A (inv(A~) = gamma W (I - E) inv(W), coefficients of
// Gonzalez-Pinto et al. 1995 / 2001, see collocation.cpp), H and J of the first
// stage of the first step, reused over the Ns steps. With g = gamma / h:
//   (g H + J) y^_i = r^_i + g H sum_{l<i} E_il y^_l,   r^ = (g (I - E) inv(W) (x) I) r,
//   y = (W (x) I) y^,
// i.e. one LU of the nk x nk matrix g H + J and S sequential solves.
// S = 1: A~ = A (1x1), so the scheme is the exact Newton matrix of step 1.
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
    slu_ = Eigen::PartialPivLU<Mat>(nk_);
    Ms_.setZero(nk_, nk_);
    Minv_.setZero(nk_, nk_);
    MinvHg_.setZero(nk_, nk_);
    I_.setIdentity(nk_, nk_);
    rhat_.setZero(n_ * (1 + nw_));
    y_.setZero(n_ * (1 + nw_));
    acc_.setZero(nk_, 1 + nw_);
  }

 protected:
  int jacobian_stages_step1() const override { return 1; }  // H(0), Fx(0)

  bool factorize_approx() override {
    // One LU of g H + J (nk x nk), turned into its explicit inverse: applying a
    // 21 x 21 inverse is one matrix product per stage, much faster than the
    // triangular solves with 22 right-hand sides it replaces (same flop count).
    Ms_ = g_ * H(0);
    Ms_.leftCols(nx_) += Fx(0);
    slu_.compute(Ms_);
    if (!pivots_ok(slu_)) return false;
    Minv_.noalias() = slu_.solve(I_);  // (inverse() would allocate)
    MinvHg_.noalias() = Minv_ * H(0);
    MinvHg_ *= g_;
    return true;
  }

  void solve_approx() override {
    const Eigen::Index blk = static_cast<Eigen::Index>(nk_) * (1 + nw_);
    // r^ = (g (I - E) inv(W) (x) I) r: one product on the stage-blocked layout.
    Eigen::Map<Mat>(rhat_.data(), blk, S_).noalias() =
        Eigen::Map<const Mat>(rhsb_.data(), blk, S_) * Pt_;
    // y^_i = M^-1 r^_i + M^-1 g H sum_{l<i} E_il y^_l   (eq. 20, sequential)
    Eigen::Map<Mat>(y_.data(), nk_, (1 + nw_) * S_).noalias() =
        Minv_ * Eigen::Map<const Mat>(rhat_.data(), nk_, (1 + nw_) * S_);
    for (int i = 1; i < S_; ++i) {
      acc_ = sn_.E(i, 0) * Eigen::Map<const Mat>(y_.data(), nk_, 1 + nw_);
      for (int l = 1; l < i; ++l)
        acc_ += sn_.E(i, l) * Eigen::Map<const Mat>(y_.data() + l * blk, nk_, 1 + nw_);
      Eigen::Map<Mat>(y_.data() + i * blk, nk_, 1 + nw_).noalias() += MinvHg_ * acc_;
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
  Eigen::PartialPivLU<Mat> slu_;
  Mat Ms_, Minv_, MinvHg_, I_;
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
