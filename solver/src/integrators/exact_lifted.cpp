// EXACT_LIFTED: Algorithm 2 with eq. (9). One exact Newton step per call on
// the whole collocation system of all Ns steps; its Jacobian is block lower
// triangular, so the step is a forward substitution over the steps with one
// LU of the S nk x S nk diagonal block per step, shared by K~ (9a) and K~^w (9b).
// The whole step lives in LiftedIntegrator::integrate (exact_scheme() = true).
#include "collocation_integrator.hpp"

namespace liftmpc::detail {
namespace {

class ExactLiftedIntegrator final : public LiftedIntegrator {
 public:
  using LiftedIntegrator::LiftedIntegrator;

 protected:
  bool exact_scheme() const override { return true; }
};

}  // namespace

std::unique_ptr<Integrator> make_exact_lifted(const Model& m, const IntegratorSettings& s,
                                              double Ts, CollocationTableau t, std::string*) {
  return std::make_unique<ExactLiftedIntegrator>(m, s, Ts, std::move(t));
}

}  // namespace liftmpc::detail
