// SIMPLIFIED_NEWTON: eq. (15)-(18). M = I (x) H + h A (x) J with H = [df/dxdot,
// df/dz] and J = [df/dx, 0] of the first stage of the first step (reused over
// the Ns steps). With inv(A) = V Lambda inv(V) (real block-diagonal form,
// computed at setup), M y = r becomes
//   (Lambda/h (x) H + I (x) J) y^ = ((Lambda inv(V) / h) (x) I) r,  y = (V (x) I) y^,
// i.e. one real nk x nk system (gamma/h H + J) per real eigenvalue and one
// complex nk x nk system ((alpha + i beta)/h H + J) per complex pair.
// The same transformed solves give K~ (12a) and K~^w (12b).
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
    int nr = 0, nc = 0;
    for (const auto& b : tr_.blocks) (b.complex ? nc : nr)++;
    Rinv_.assign(static_cast<std::size_t>(nr), Mat::Zero(nk_, nk_));
    Cr_.assign(static_cast<std::size_t>(nc), Mat::Zero(nk_, nk_));
    Ci_.assign(static_cast<std::size_t>(nc), Mat::Zero(nk_, nk_));
    piv_.assign(static_cast<std::size_t>(nk_), 0);
    colr_.setZero(nk_);
    coli_.setZero(nk_);
    rhat_.setZero(n_ * (1 + nw_));
    y_.setZero(n_ * (1 + nw_));
  }

 protected:
  int jacobian_stages_step1() const override { return 1; }  // H(0), Fx(0)

  bool factorize_approx() override {
    // Real eigenvalue gamma: inverse of gamma/h H + J. Pair alpha +- i beta:
    // inverse of (alpha + i beta)/h H + J in complex arithmetic (eq. 18 and the
    // complex form of Hairer & Wanner), split real / imaginary storage. Both by
    // Gauss-Jordan (pivots as LU with partial pivoting): applying an explicit
    // inverse is a matrix product, much faster than Eigen's triangular solves
    // at these sizes (and the Gauss-Jordan inverse is cheaper than LU + solve(I)).
    int ir = 0, ic = 0;
    for (const auto& b : tr_.blocks) {
      if (b.complex) {
        Mat& R = Cr_[ic];
        Mat& I = Ci_[ic];
        R = (b.alpha / h_) * H(0);
        R.leftCols(nx_) += Fx(0);
        I = (b.beta / h_) * H(0);
        if (!gauss_jordan_inverse_complex(nk_, R.data(), I.data(), nk_, piv_.data(),
                                          colr_.data(), coli_.data()))
          return false;
        ++ic;
      } else {
        Mat& R = Rinv_[ir];
        R = (b.alpha / h_) * H(0);
        R.leftCols(nx_) += Fx(0);
        if (!gauss_jordan_inverse(nk_, R.data(), nk_, piv_.data(), colr_.data())) return false;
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
        // y_i + i y_i+1 = (Cr + i Ci)(r^_i + i r^_i+1)
        const auto rr = Eigen::Map<const Mat>(rhat_.data() + o, nk_, m);
        const auto ri = Eigen::Map<const Mat>(rhat_.data() + o + blk, nk_, m);
        auto yr = Eigen::Map<Mat>(y_.data() + o, nk_, m);
        auto yi = Eigen::Map<Mat>(y_.data() + o + blk, nk_, m);
        yr.noalias() = Cr_[ic] * rr;
        yr.noalias() -= Ci_[ic] * ri;
        yi.noalias() = Cr_[ic] * ri;
        yi.noalias() += Ci_[ic] * rr;
        ++ic;
      } else {
        Eigen::Map<Mat>(y_.data() + o, nk_, m).noalias() =
            Rinv_[ir++] * Eigen::Map<const Mat>(rhat_.data() + o, nk_, m);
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
  std::vector<Mat> Rinv_;       ///< (gamma/h H + J)^-1 per real eigenvalue
  std::vector<Mat> Cr_, Ci_;    ///< ((alpha + i beta)/h H + J)^-1 per complex pair
  std::vector<int> piv_;
  Vec colr_, coli_;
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
