// The Ceres steps both estimators share (identify.cpp for the delta robot,
// model_fit.cpp for any model): the Levenberg-Marquardt solve and the
// covariance of the estimated parameter block. Internal to liftmpc_fit_core.
#pragma once

#include <ceres/ceres.h>

#include <algorithm>
#include <cmath>
#include <string>
#include <vector>

#include "liftmpc/fit/identify.hpp"

namespace liftmpc::fit::detail {

/// LM with DENSE_QR to tight tolerances, single-threaded; fills the reports,
/// iterations, termination and converged. False (and *error) when Ceres gives no
/// usable solution.
inline bool solve_least_squares(ceres::Problem& problem, int max_iterations, IdentifyResult* out,
                                std::string* error) {
  ceres::Solver::Options so;
  so.linear_solver_type = ceres::DENSE_QR;
  so.max_num_iterations = max_iterations;
  so.function_tolerance = 1e-14;
  so.gradient_tolerance = 1e-16;
  so.parameter_tolerance = 1e-12;
  so.num_threads = 1;
  ceres::Solver::Summary summary;
  ceres::Solve(so, &problem, &summary);
  out->brief_report = summary.BriefReport();
  out->full_report = summary.FullReport();
  out->iterations = static_cast<int>(summary.iterations.size()) - 1;
  out->termination = ceres::TerminationTypeToString(summary.termination_type);
  out->converged = summary.termination_type == ceres::CONVERGENCE;
  if (summary.IsSolutionUsable()) return true;
  if (error) *error = "identify: Ceres failed: " + summary.message + "\n" + out->brief_report;
  return false;
}

/// DENSE_SVD covariance of the block `theta`, times `scale` (the residual
/// variance factor when sigma is estimated, else 1); sets covariance, value and
/// stddev. False (and *error) when the Jacobian is rank deficient.
inline bool parameter_covariance(ceres::Problem& problem, std::vector<double>& theta, double scale,
                                 IdentifyResult* out, std::string* error) {
  const int ne = static_cast<int>(theta.size());
  ceres::Covariance::Options copt;
  copt.algorithm_type = ceres::DENSE_SVD;
  copt.null_space_rank = 0;
  copt.num_threads = 1;
  ceres::Covariance covariance(copt);
  std::vector<std::pair<const double*, const double*>> blocks = {{theta.data(), theta.data()}};
  if (!covariance.Compute(blocks, &problem)) {
    if (error)
      *error = "identify: covariance could not be computed (Jacobian rank deficient: a parameter is not "
               "identifiable from these data)";
    return false;
  }
  Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor> C(ne, ne);
  covariance.GetCovarianceBlock(theta.data(), theta.data(), C.data());
  C *= scale;
  out->covariance = C;
  out->value = theta;
  out->stddev.resize(static_cast<std::size_t>(ne));
  for (int e = 0; e < ne; ++e) out->stddev[static_cast<std::size_t>(e)] = std::sqrt(std::max(0.0, C(e, e)));
  return true;
}

}  // namespace liftmpc::fit::detail
