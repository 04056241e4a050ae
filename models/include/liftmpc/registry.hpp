// Build a model from its registry name, so an OCP can name its model as a string, or from
// the model an OCP definition carries (ModelRegistry). The registry is an immutable table
// (no global mutable state); thread-safe.
#pragma once

#include <memory>
#include <string>
#include <vector>

#include "liftmpc/expression/expression.hpp"
#include "liftmpc/model.hpp"

namespace liftmpc {

/// Names of every registered model, sorted.
std::vector<std::string> model_names();

/// The model's info with its default parameters, or nullptr for an unknown name.
/// (For models with structural parameters, dimensions are those of the defaults.)
std::unique_ptr<ModelInfo> model_info(const std::string& name);

/// Whether `v` is admissible for parameter `p`: the one rule that create_model and
/// check_ocp apply (finite; an integer for STRUCTURAL parameters; in [lower, upper]).
enum class ParameterProblem { NONE, NOT_FINITE, NOT_INTEGER, OUT_OF_RANGE };
ParameterProblem check_parameter(const ParameterInfo& p, double v);

/// A combination of a compiled model's parameters (and, when `x` is not null, of the state
/// x as the initial guess x_init) that admits no consistent configuration: the reason as
/// "field: reason", or "" when there is none or the model has no such rule. check_ocp
/// applies it at definition time. delta_robot: the reference p_ref is within reach of
/// arms of lengths l_arm and l, and x closes the three kinematic chains (|p - e_k| = l);
/// pendulum: x is on the rod (|p| = L). Tolerance: 1e-3 of l^2 (L^2), so that a hand-written
/// x_init with a few digits passes. `params` = np values, or empty = the defaults.
std::string configuration_problem(const std::string& name, const std::vector<double>& params, const double* x);

/// Creates `name` with `params` (np values, or empty for the defaults).
/// On failure returns nullptr and sets *error to "field: reason", e.g.
/// "model: unknown model 'foo' (known: chain, delta_robot, mass_spring, pendulum)" or
/// "model_parameters[2] (m): must be finite, got nan".
std::unique_ptr<Model> create_model(const std::string& name, const std::vector<double>& params,
                                    std::string* error);

/// Checks `params` (np values, or empty = defaults) against a parameter table: finite,
/// integer when structural, inside [lower, upper]. false and *error = "model_parameters...".
bool check_parameters(const ModelInfo& info, const std::vector<double>& params, std::string* error);

/// Resolves an OCP definition's model: a compiled model's name, or a model carried in the
/// definition (ModelDefinition, compiled here once). Immutable after construction: one
/// registry may serve every thread.
class ModelRegistry {
 public:
  explicit ModelRegistry(ExpressionLimits limits = {}) : limits_(limits) {}
  const ExpressionLimits& limits() const { return limits_; }

  /// What `resolve` found: the model's info with its default parameters, and how to create it.
  struct Resolved {
    ModelInfo info;
    std::string compiled;                              ///< the registry name, or empty
    std::shared_ptr<const expr::CompiledModel> program;  ///< the carried model, or null
  };

  /// `name` non-empty: a compiled model (and `carried` must be empty); otherwise the carried
  /// definition. nullptr and *error = "field: reason" ("model: ...", "model_definition...").
  std::unique_ptr<Resolved> resolve(const std::string& name, const ModelDefinition& carried,
                                    std::string* error) const;

  /// Creates the resolved model with `params` (np values or empty = defaults), checked
  /// against the parameter table (finite, integer when structural, inside the range).
  std::unique_ptr<Model> create(const Resolved& r, const std::vector<double>& params,
                                std::string* error) const;

 private:
  ExpressionLimits limits_;
};

}  // namespace liftmpc
