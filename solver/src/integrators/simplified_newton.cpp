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
    T_ = tr_.Lambda * tr_.Vinv / h_;
    for (const auto& b : tr_.blocks) {
      if (b.complex) {
        clu_.emplace_back(nk_);
      } else {
        rlu_.emplace_back(nk_);
      }
    }
    Mr_.setZero(nk_, nk_);
    Mc_.setZero(nk_, nk_);
    rhat_.setZero(n_, 1 + nw_);
    yhat_.setZero(n_, 1 + nw_);
    crhs_.setZero(nk_, 1 + nw_);
    csol_.setZero(nk_, 1 + nw_);
  }

 protected:
  bool factorize_approx() override {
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
    for (int i = 0; i < S_; ++i) {
      auto Ri = rhat_.middleRows(i * nk_, nk_);
      Ri = T_(i, 0) * rhs_.topRows(nk_);
      for (int l = 1; l < S_; ++l) Ri += T_(i, l) * rhs_.middleRows(l * nk_, nk_);
    }
    int ir = 0, ic = 0;
    for (const auto& b : tr_.blocks) {
      const int i = b.index;
      if (b.complex) {
        crhs_.real() = rhat_.middleRows(i * nk_, nk_);
        crhs_.imag() = rhat_.middleRows((i + 1) * nk_, nk_);
        csol_.noalias() = clu_[ic++].solve(crhs_);
        yhat_.middleRows(i * nk_, nk_) = csol_.real();
        yhat_.middleRows((i + 1) * nk_, nk_) = csol_.imag();
      } else {
        yhat_.middleRows(i * nk_, nk_).noalias() = rlu_[ir++].solve(rhat_.middleRows(i * nk_, nk_));
      }
    }
    const Mat& V = tr_.V;
    for (int l = 0; l < S_; ++l) {
      auto Yl = sol_.middleRows(l * nk_, nk_);
      Yl = V(l, 0) * yhat_.topRows(nk_);
      for (int i = 1; i < S_; ++i) Yl += V(l, i) * yhat_.middleRows(i * nk_, nk_);
    }
  }

 private:
  SimplifiedNewtonTransform tr_;
  Mat T_;  ///< Lambda inv(V) / h
  std::vector<Eigen::PartialPivLU<Mat>> rlu_;
  std::vector<Eigen::PartialPivLU<Eigen::MatrixXcd>> clu_;
  Mat Mr_;
  Eigen::MatrixXcd Mc_;
  Mat rhat_, yhat_;
  Eigen::MatrixXcd crhs_, csol_;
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
