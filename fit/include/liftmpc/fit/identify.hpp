// Parameter estimation for the delta robot (liftmpc-fit simulate / identify).
//
// simulate_experiment(): a recorded experiment. The plant is the delta robot DAE
// integrated by Gauss-Legendre collocation (S = 4, 4 steps per sample, Newton to
// 1e-13), driven by a joint-space PD controller with a first-order torque loop
// that tracks a multisine angle reference (5 sines per arm, 0.3..3.1 Hz, random
// phases from the seed); u = dT/dt is clipped to |u| <= 20 N m/s and T to
// |T| <= 0.45 N m. Gaussian noise (sigma) is added to the recorded theta and p.
//
// identify(): output-error least squares over multiple-shooting segments.
// - Unknowns: the estimated parameters (default l, l_arm, m, J) and, for each
//   segment, its start (p, pdot) (6). The rest of the start state is made
//   consistent with the constraints c(q) = 0 and G(q)^T v = 0 by construction:
//   theta = IK(p; l, l_arm) (closed form, branch nearest 0), thetadot_k =
//   (d_k . pdot) / (d_k . e_k'), T = the recorded torques, I = 0.
// - Residuals per segment: (theta, p)(t_i) - measured, weighted 1/sigma, at every
//   sample of the segment, and the continuity (p, pdot)(end) - next start,
//   weighted continuity_weight / sigma (a penalty; the bias it causes is of the
//   order of 1/continuity_weight^2 and far below the noise).
// - Derivatives: the start-state map by ceres::Jet; the trajectory by the
//   collocation integrator's forward sensitivities (implicit function theorem at
//   the converged Newton solution; model Jacobians, including parameter
//   derivatives, by ceres::Jet).
// - Parameter bounds (Ceres SetParameterLower/UpperBound): [initial / bound_factor,
//   initial * bound_factor] intersected with the model's admissible range.
// - Standard deviations: ceres::Covariance (DENSE_SVD) of the estimated block,
//   scaled by the residual variance chi^2 / dof unless sigma is given.
//
// Thread safety: all functions are reentrant (no shared state).
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <string>
#include <vector>

#include "liftmpc/fit/data.hpp"

namespace liftmpc::fit {

/// A parameter file: {"model": "delta_robot", "parameters": {"m": 0.06, ...}}
/// (names not given keep the model defaults), or a FIT.json ("model_parameters":
/// [np values in the model's order]).
struct ParameterSet {
  std::string model;
  std::vector<double> values;  ///< np, the model's order
};
bool parse_parameter_json(const std::string& text, const std::string& source, ParameterSet* out,
                          std::string* error);

struct SimulateOptions {
  double noise = 1e-4;     ///< measurement noise sigma on theta [rad] and p [m]
  uint64_t seed = 1;
  double duration = 3.0;   ///< [s]
  double Ts = 0.01;        ///< sample time [s]
};

/// params: the delta robot's 8 values (truth).
bool simulate_experiment(const std::vector<double>& params, const SimulateOptions& opt, Experiment* out,
                         std::string* error);

struct IdentifyOptions {
  std::vector<std::string> estimate = {"l", "l_arm", "m", "J"};
  std::vector<double> initial;  ///< 8 values (initial guess and fixed values); empty = model defaults
  int segment_samples = 25;     ///< samples per multiple-shooting segment
  int stages = 3;               ///< Gauss-Legendre stages of the fit's integrator
  int steps = 1;                ///< integration steps per sample interval
  double sigma = 0.0;           ///< known noise sigma; 0 = estimate it from the residuals
  double continuity_weight = 1e3;
  double bound_factor = 5.0;
  int max_iterations = 100;
};

struct IdentifyResult {
  std::string model = "delta_robot";         ///< the model's name (FIT.json "model")
  std::vector<std::string> parameter_names;  ///< all np names
  std::vector<double> model_parameters;      ///< np: estimated + fixed values
  std::vector<std::string> names;            ///< estimated
  std::vector<double> initial, value, stddev, lower, upper;
  Eigen::MatrixXd covariance;                ///< of the estimated parameters
  double cost = 0.0;                         ///< final Ceres cost
  double sigma_hat = 0.0;                    ///< estimated noise sigma (rms of output residuals, dof-corrected)
  double max_continuity_defect = 0.0;        ///< max |(p, pdot) defect| at the segment joints
  int iterations = 0;
  bool converged = false;
  std::string termination;
  std::string brief_report, full_report;
  int samples = 0, segments = 0, unknowns = 0, residuals = 0;
  double seconds = 0.0;
};

bool identify(const Experiment& data, const IdentifyOptions& opt, IdentifyResult* out, std::string* error);

/// FIT.json text (see docs/fit.md).
std::string fit_result_json(const IdentifyResult& r);

}  // namespace liftmpc::fit
