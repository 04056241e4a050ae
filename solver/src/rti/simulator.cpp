#include "liftmpc/simulator.hpp"

#include "liftmpc/registry.hpp"

namespace liftmpc {

std::unique_ptr<Simulator> Simulator::create(const std::string& model, const std::vector<double>& params, double Ts,
                                             const SimulatorSettings& settings, std::string* error) {
  return create(model, ModelDefinition{}, params, Ts, settings, error);
}

std::unique_ptr<Simulator> Simulator::create(const std::string& model, const ModelDefinition& carried,
                                             const std::vector<double>& params, double Ts,
                                             const SimulatorSettings& settings, std::string* error) {
  std::unique_ptr<Simulator> s(new Simulator());
  const ModelRegistry registry;
  const auto resolved = registry.resolve(model, carried, error);
  if (!resolved) return nullptr;
  s->model_ = registry.create(*resolved, params, error);
  if (!s->model_) return nullptr;
  IntegratorSettings is;
  is.scheme = IntegratorScheme::STANDARD;
  is.stages = settings.stages;
  is.steps = settings.steps;
  is.newton_iterations = settings.newton_iterations;
  s->integrator_ = Integrator::create(*s->model_, is, Ts, error);
  if (!s->integrator_) return nullptr;
  s->mem_ = s->integrator_->make_memory();
  s->dphi_.setZero(s->model_->nx(), s->model_->nx() + s->model_->nu());
  return s;
}

bool Simulator::step(const double* x, const double* u, const double* p, double* x_next) {
  Eigen::VectorXd next(model_->nx());
  const IntegratorResult r = integrator_->integrate(x, u, p, mem_, next.data(), dphi_.data());
  if (!r.ok()) {
    error_ = r.message;
    mem_.initialized = false;
    return false;
  }
  Eigen::Map<Eigen::VectorXd>(x_next, model_->nx()) = next;
  return true;
}

}  // namespace liftmpc
