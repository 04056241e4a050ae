// INEXACT_REUSE: eq. (12) with the Jacobian approximation of eq. (13): the
// exact Newton matrix dg^1/dK^1 of the first integration step (at the current
// K bar), factorized once per call and reused for the diagonal blocks of all
// Ns steps. The sensitivities follow the Newton-type iteration (12b), whose
// right-hand side dG/dw + dG/dK K^w uses the exact stage Jacobians.
#include "collocation_integrator.hpp"

namespace liftmpc::detail {
namespace {

class InexactReuseIntegrator final : public LiftedIntegrator {
 public:
  using LiftedIntegrator::LiftedIntegrator;

 protected:
  bool factorize_approx() override {
    assemble_exact();
    return factorize_exact();
  }
  void solve_approx() override { solve_exact(rhs_.data(), n_, sol_.data(), n_, 1 + nw_); }
};

}  // namespace

std::unique_ptr<Integrator> make_inexact_reuse(const Model& m, const IntegratorSettings& s,
                                               double Ts, CollocationTableau t, std::string*) {
  return std::make_unique<InexactReuseIntegrator>(m, s, Ts, std::move(t));
}

}  // namespace liftmpc::detail
