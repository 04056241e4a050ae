// SIMPLIFIED_NEWTON: eq. (15)-(18). M = I (x) H + h A (x) J with H = [df/dxdot,
// df/dz] and J = [df/dx, 0] of the first stage of the first step (reused over
// the Ns steps). With inv(A) = V Lambda inv(V) (real block-diagonal form,
// computed at setup), M y = r becomes
//   (Lambda/h (x) H + I (x) J) y^ = ((Lambda inv(V) / h) (x) I) r,  y = (V (x) I) y^,
// i.e. one real nk x nk system (gamma/h H + J) per real eigenvalue and one
// complex nk x nk system ((alpha + i beta)/h H + J) per complex pair.
// The same transformed solves give K~ (12a) and K~^w (12b).
#include <complex>
#include <vector>

#include "collocation_integrator.hpp"

namespace liftmpc::detail {
namespace {

class SimplifiedNewtonIntegrator final : public LiftedIntegrator {
 public:
  SimplifiedNewtonIntegrator(const Model& m, const IntegratorSettings& s, double Ts,
                             CollocationTableau t, SimplifiedNewtonTransform tr)
      : LiftedIntegrator(m, s, Ts, std::move(t)), tr_(std::move(tr)) {
    blocked_ = true;
    Tt_ = (tr_.Lambda * tr_.Vinv / h_).transpose();
    Vt_ = tr_.V.transpose();
    for (const auto& b : tr_.blocks) {
      if (b.complex) {
        clu_.emplace_back(nk_);
      } else {
        rlu_.emplace_back(nk_);
      }
    }
    Mr_.setZero(nk_, nk_);
    Mc_.setZero(nk_, nk_);
    rhat_.setZero(n_ * (1 + nw_));
    y_.setZero(n_ * (1 + nw_));
    crhs_.setZero(nk_, 1 + nw_);
    csol_.setZero(nk_, 1 + nw_);
  }

 protected:
  int jacobian_stages_step1() const override { return 1; }  // H(0), Fx(0)

  bool factorize_approx() override {
    // Real eigenvalue gamma: LU of gamma/h H + J (real). Pair alpha +- i beta:
    // LU of (alpha + i beta)/h H + J in complex arithmetic (eq. 18 and the
    // complex form of Hairer & Wanner).
    int ir = 0, ic = 0;
    for (const auto& b : tr_.blocks) {
      if (b.complex) {
        Mc_.real() = (b.alpha / h_) * H(0);
        Mc_.real().leftCols(nx_) += Fx(0);
        Mc_.imag() = (b.beta / h_) * H(0);
        clu_[ic].compute(Mc_);
        if (!pivots_ok(clu_[ic])) return false;
        ++ic;
      } else {
        Mr_ = (b.alpha / h_) * H(0);
        Mr_.leftCols(nx_) += Fx(0);
        rlu_[ir].compute(Mr_);
        if (!pivots_ok(rlu_[ir])) return false;
        ++ir;
      }
    }
    return true;
  }

  void solve_approx() override {
    const Eigen::Index blk = static_cast<Eigen::Index>(nk_) * (1 + nw_);
    const int m = 1 + nw_;
    // r^ = ((Lambda inv(V) / h) (x) I) r (eq. 17): one product on the stage-blocked layout.
    Eigen::Map<Mat>(rhat_.data(), blk, S_).noalias() =
        Eigen::Map<const Mat>(rhsb_.data(), blk, S_) * Tt_;
    int ir = 0, ic = 0;
    for (const auto& b : tr_.blocks) {
      const Eigen::Index o = b.index * blk;
      if (b.complex) {
        // ((alpha + i beta)/h H + J)(y_i + i y_i+1) = r^_i + i r^_i+1, complex LU.
        crhs_.real() = Eigen::Map<const Mat>(rhat_.data() + o, nk_, m);
        crhs_.imag() = Eigen::Map<const Mat>(rhat_.data() + o + blk, nk_, m);
        csol_.noalias() = clu_[ic++].solve(crhs_);
        Eigen::Map<Mat>(y_.data() + o, nk_, m) = csol_.real();
        Eigen::Map<Mat>(y_.data() + o + blk, nk_, m) = csol_.imag();
      } else {
        Eigen::Map<Mat>(y_.data() + o, nk_, m).noalias() =
            rlu_[ir++].solve(Eigen::Map<const Mat>(rhat_.data() + o, nk_, m));
      }
    }
    // y = (V (x) I) y^
    Eigen::Map<Mat>(solb_.data(), blk, S_).noalias() =
        Eigen::Map<const Mat>(y_.data(), blk, S_) * Vt_;
  }

 private:
  SimplifiedNewtonTransform tr_;
  Mat Tt_;  ///< (Lambda inv(V) / h)^T
  Mat Vt_;  ///< V^T
  std::vector<Eigen::PartialPivLU<Mat>> rlu_;
  std::vector<Eigen::PartialPivLU<Eigen::MatrixXcd>> clu_;
  Mat Mr_;
  Eigen::MatrixXcd Mc_, crhs_, csol_;
  Vec rhat_, y_;
};

}  // namespace

std::unique_ptr<Integrator> make_simplified_newton(const Model& m, const IntegratorSettings& s,
                                                   double Ts, CollocationTableau t,
                                                   std::string* error) {
  SimplifiedNewtonTransform tr;
  if (!simplified_newton_transform(t.A, &tr, error)) return nullptr;
  return std::make_unique<SimplifiedNewtonIntegrator>(m, s, Ts, std::move(t), std::move(tr));
}

}  // namespace liftmpc::detail
