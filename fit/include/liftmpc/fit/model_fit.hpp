// Parameter estimation for any model whose equations liftmpc holds as
// expressions: a carried model (an OCP definition's "model_definition") or a
// compiled model with an expression form (delta_robot, pendulum). Used by
// `liftmpc-fit identify --ocp OCP.json --data DATA.csv` (docs/fit.md, "Any model").
//
// Data: a CSV (parse_named_csv) with the time "t", every control of the model by
// its name (zero-order hold on [t_i, t_i+1); the last row's controls are not
// used), and one or more measured columns, each named by a differential state
// or a model output. Any other column is an error naming it and the known names.
//
// identify_model(): output-error least squares over multiple-shooting segments.
// - Unknowns: the estimated parameters (default: every PHYSICAL parameter) and,
//   per segment, its start state x (nx). Initial guesses: the measured value of a
//   state at the segment's first sample, else the definition's x_init.
// - Residuals per segment: measured - predicted at every sample (weight 1/sigma)
//   and the continuity x(end) - next start (weight continuity_weight / sigma).
// - Derivatives: the fit's Gauss-Legendre integrator (collocation.hpp) with
//   implicit-function-theorem sensitivities; the model's exact Jacobians over
//   [xdot | x | z | u | p] (ExpressionModel::residual_jacobian_full), outputs by
//   outputs_jacobian_full. No finite differences.
// - Bounds, solver and covariance as identify() (identify.hpp).
//
// Thread safety: reentrant; the model is only read (each call makes its own workspace).
#pragma once

#include <Eigen/Core>
#include <memory>
#include <string>
#include <vector>

#include "liftmpc/expression/expression_model.hpp"
#include "liftmpc/fit/data.hpp"
#include "liftmpc/fit/identify.hpp"
#include "liftmpc/types.hpp"

namespace liftmpc::fit {

/// The model of an OCP definition as an ExpressionModel with the definition's
/// model_parameters (or defaults). nullptr and *error naming the field otherwise.
std::unique_ptr<ExpressionModel> expression_model_of(const OcpDefinition& def, std::string* error);

struct ModelExperiment {
  std::vector<double> t;              ///< n sample times
  Eigen::MatrixXd u;                  ///< nu x n controls
  std::vector<std::string> measured;  ///< names of the measured columns, file order
  std::vector<int> state;             ///< per measured column: state index, or -1
  std::vector<int> output;            ///< per measured column: output index, or -1
  Eigen::MatrixXd y;                  ///< measured x n values
  int samples() const { return static_cast<int>(t.size()); }
};

/// Maps a table's columns to the model's names (see the top of this file).
bool model_experiment(const NamedTable& table, const ModelInfo& info, const std::string& source,
                      ModelExperiment* out, std::string* error);

struct ModelFitOptions {
  std::vector<std::string> estimate;  ///< parameter names; empty = every PHYSICAL parameter
  int segment_samples = 25;
  int stages = 3;
  int steps = 1;
  double sigma = 0.0;  ///< known noise sigma; 0 = estimate it from the residuals
  /// 1e2: with 1e3 the quadrotor test needed 100+ LM iterations (25 with 1e2),
  /// the same estimates to 6 digits.
  double continuity_weight = 1e2;
  double bound_factor = 5.0;
  int max_iterations = 100;
};

/// `model` carries the initial parameter values (fixed ones stay); x_guess (nx)
/// starts the unmeasured states. Result fields as identify()'s (identify.hpp),
/// with model = info().name and max_continuity_defect over all of x.
bool identify_model(const ExpressionModel& model, const std::vector<double>& x_guess, const ModelExperiment& data,
                    const ModelFitOptions& opt, IdentifyResult* out, std::string* error);

}  // namespace liftmpc::fit
