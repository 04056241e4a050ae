// Plant simulation for closed-loop runs: the model integrated by the STANDARD
// collocation integrator with its own (finer) settings, independent of the
// controller's integrator.
#pragma once

#include <Eigen/Core>
#include <memory>
#include <string>
#include <vector>

#include "liftmpc/integrator.hpp"
#include "liftmpc/model.hpp"

namespace liftmpc {

struct SimulatorSettings {
  int stages = 4;             ///< Gauss-Legendre stages
  int steps = 8;              ///< integration steps per sample
  int newton_iterations = 10; ///< Newton iterations per step (warm-started)
};

class Simulator {
 public:
  /// nullptr and *error on failure (unknown model, bad parameters or settings).
  static std::unique_ptr<Simulator> create(const std::string& model, const std::vector<double>& params, double Ts,
                                           const SimulatorSettings& settings, std::string* error);
  /// The same for a compiled model's name or a model carried in a definition (ModelRegistry).
  static std::unique_ptr<Simulator> create(const std::string& model, const ModelDefinition& carried,
                                           const std::vector<double>& params, double Ts,
                                           const SimulatorSettings& settings, std::string* error);
  /// x_next = x(t + Ts) for constant u; p: np values (the online parameters).
  /// Returns false (and leaves x_next untouched) on an integrator failure.
  bool step(const double* x, const double* u, const double* p, double* x_next);
  const Model& model() const { return *model_; }
  const std::string& last_error() const { return error_; }

 private:
  Simulator() = default;
  std::unique_ptr<Model> model_;
  std::unique_ptr<Integrator> integrator_;
  IntervalMemory mem_;
  Eigen::MatrixXd dphi_;
  std::string error_;
};

}  // namespace liftmpc
