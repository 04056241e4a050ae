// STANDARD: Algorithm 1 of the seed paper.
//
// Steps are solved sequentially (Remark 1). Step 1 factorizes the exact
// Newton matrix at the initial guess (mem.K from the previous call, i.e. a
// warm start) and performs L Newton iterations with it (eq. 7). After the
// iterations of every step a fresh Jacobian is evaluated and factorized at the
// result for the sensitivities (eq. 8); that factorization also serves as the
// (frozen) Newton matrix of the next step's L iterations, so one interval costs
// 1 + Ns LU factorizations, as in the paper's Table 1.
#include "collocation_integrator.hpp"

namespace liftmpc::detail {
namespace {

class StandardIntegrator final : public CollocationIntegrator {
 public:
  StandardIntegrator(const Model& m, const IntegratorSettings& s, double Ts, CollocationTableau t)
      : CollocationIntegrator(m, s, Ts, std::move(t)) {
    delta_.setZero(n_);
    Kw_.setZero(n_, nw_);
  }

  IntegratorResult integrate(const double* x, const double* u, const double* p,
                             IntervalMemory& mem, double* phi, double* dphi_dw) override {
    IntegratorResult res = check_inputs(x, u, p, mem, false);
    if (!res.ok()) return res;
    if (!mem.initialized) mem.K.setZero();
    const int L = settings_.newton_iterations;
    xprev_ = MapC(x, nx_);
    Xw_.setZero();
    Xw_.leftCols(nx_).setIdentity();
    for (int j = 0; j < Ns_; ++j) {
      double* Kj = mem.K.data() + j * n_;
      Eigen::Map<Vec> K(Kj, n_);
      for (int it = 0; it < L; ++it) {
        if (j == 0 && it == 0) {
          eval_stages(xprev_.data(), Kj, u, p, true);
          assemble_exact();
          if (!factorize_exact()) return singular(mem);
        } else {
          eval_stages(xprev_.data(), Kj, u, p, false);
        }
        solve_exact(f_.data(), n_, delta_.data(), n_, 1);
        K -= delta_;
      }
      // Fresh Jacobian at K^[L] for eq. (8).
      eval_stages(xprev_.data(), Kj, u, p, true);
      assemble_exact();
      if (!factorize_exact()) return singular(mem);
      for (int r = 0; r < S_; ++r) {
        auto R = rhs_.block(r * nk_, 1, nk_, nw_);
        R.noalias() = Fx(r) * Xw_;
        if (nu_ > 0) R.rightCols(nu_) += Fu(r);
      }
      solve_exact(rhs_.data() + n_, n_, Kw_.data(), n_, nw_);
      for (int r = 0; r < S_; ++r) {
        xprev_.noalias() += hb_[r] * K.segment(r * nk_, nx_);
        Xw_.noalias() -= hb_[r] * Kw_.middleRows(r * nk_, nx_);
      }
    }
    Eigen::Map<Vec>(phi, nx_) = xprev_;
    Eigen::Map<Mat>(dphi_dw, nx_, nw_) = Xw_;
    if (!all_finite(phi, nx_) || !all_finite(dphi_dw, nx_ * nw_) ||
        !all_finite(mem.K.data(), n_ * Ns_)) {
      mem.initialized = false;
      return {IntegratorStatus::NON_FINITE_RESULT, "integrator: non-finite result"};
    }
    mem.initialized = true;
    return res;
  }

 private:
  IntegratorResult singular(IntervalMemory& mem) {
    mem.initialized = false;
    return {IntegratorStatus::SINGULAR_MATRIX, "collocation Newton matrix: zero pivot"};
  }
  Vec delta_;
  Mat Kw_;  ///< -dK^j/dw of the current step
};

}  // namespace

std::unique_ptr<Integrator> make_standard(const Model& m, const IntegratorSettings& s, double Ts,
                                          CollocationTableau t, std::string*) {
  return std::make_unique<StandardIntegrator>(m, s, Ts, std::move(t));
}

}  // namespace liftmpc::detail
