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
    g_ = sn_.gamma / h_;
    P_ = g_ * (Mat::Identity(S_, S_) - sn_.E) * sn_.Winv;
    slu_ = Eigen::PartialPivLU<Mat>(nk_);
    Ms_.setZero(nk_, nk_);
    Hg_.setZero(nk_, nk_);
    rhat_.setZero(n_, 1 + nw_);
    acc_.setZero(nk_, 1 + nw_);
  }

 protected:
  bool factorize_approx() override {
    Hg_ = g_ * H(0);
    Ms_ = Hg_;
    Ms_.leftCols(nx_) += Fx(0);
    slu_.compute(Ms_);
    return pivots_ok(slu_);
  }

  void solve_approx() override {
    for (int i = 0; i < S_; ++i) {
      auto Ri = rhat_.middleRows(i * nk_, nk_);
      Ri = P_(i, 0) * rhs_.topRows(nk_);
      for (int l = 1; l < S_; ++l) Ri += P_(i, l) * rhs_.middleRows(l * nk_, nk_);
    }
    // yhat stored in rhat_ in place, stage by stage.
    for (int i = 0; i < S_; ++i) {
      auto Ri = rhat_.middleRows(i * nk_, nk_);
      if (i > 0) {
        acc_ = sn_.E(i, 0) * rhat_.topRows(nk_);
        for (int l = 1; l < i; ++l) acc_ += sn_.E(i, l) * rhat_.middleRows(l * nk_, nk_);
        Ri.noalias() += Hg_ * acc_;
      }
      acc_.noalias() = slu_.solve(Ri);
      Ri = acc_;
    }
    const Mat& W = sn_.W;
    for (int l = 0; l < S_; ++l) {
      auto Yl = sol_.middleRows(l * nk_, nk_);
      Yl = W(l, 0) * rhat_.topRows(nk_);
      for (int i = 1; i < S_; ++i) Yl += W(l, i) * rhat_.middleRows(i * nk_, nk_);
    }
  }

 private:
  SingleNewtonTableau sn_;
  double g_ = 0.0;
  Mat P_;  ///< gamma/h (I - E) inv(W)
  Eigen::PartialPivLU<Mat> slu_;
  Mat Ms_, Hg_, rhat_, acc_;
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
