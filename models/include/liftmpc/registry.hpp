// Build a model from its registry name, so an OCP can name its model as a string.
// The registry is an immutable table (no global mutable state); thread-safe.
#pragma once

#include <memory>
#include <string>
#include <vector>

#include "liftmpc/model.hpp"

namespace liftmpc {

/// Names of every registered model, sorted.
std::vector<std::string> model_names();

/// The model's info with its default parameters, or nullptr for an unknown name.
/// (For models with structural parameters, dimensions are those of the defaults.)
std::unique_ptr<ModelInfo> model_info(const std::string& name);

/// Creates `name` with `params` (np values, or empty for the defaults).
/// On failure returns nullptr and sets *error to "field: reason", e.g.
/// "model: unknown model 'foo' (known: chain, delta_robot, mass_spring, pendulum)" or
/// "model_parameters[2] (m): must be finite, got nan".
std::unique_ptr<Model> create_model(const std::string& name, const std::vector<double>& params,
                                    std::string* error);

}  // namespace liftmpc
