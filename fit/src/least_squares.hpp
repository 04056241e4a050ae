// The Ceres steps both estimators share (identify.cpp for the delta robot,
// model_fit.cpp for any model): the Levenberg-Marquardt solve and the
// covariance of the estimated parameter block. Internal to liftmpc_fit_core.
#pragma once

#include <ceres/ceres.h>

#include <algorithm>
#include <cmath>
#include <string>
#include <utility>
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

/// Multiple-shooting segments [i0, i1] of `samples` samples each over n samples;
/// the last one takes the remainder (no segment shorter than half a segment).
inline std::vector<std::pair<int, int>> shooting_segments(int n, int samples) {
  std::vector<std::pair<int, int>> segs;
  for (int i0 = 0; i0 < n; i0 += samples) {
    int i1 = std::min(n - 1, i0 + samples - 1);
    if (n - 1 - i1 < samples / 2) i1 = n - 1;
    segs.emplace_back(i0, i1);
    if (i1 == n - 1) break;
  }
  return segs;
}

/// After the solve: residual statistics (each segment's residuals are
/// `outputs_per_sample` per sample, then, except for the last, `start_dim`
/// continuity rows weighted `wc`), sigma_hat, the covariance (scaled by the
/// residual variance unless sigma_known), and the parameter vector with the
/// estimates `theta` at indices `est` of `p0`. Fails on dof <= 0 or a rank-deficient Jacobian.
inline bool finish_fit(ceres::Problem& problem, std::vector<double>& theta, const std::vector<std::pair<int, int>>& segs,
                       int outputs_per_sample, int start_dim, double sigma_w, double wc, bool sigma_known,
                       const std::vector<double>& p0, const std::vector<int>& est, IdentifyResult* out,
                       std::string* error) {
  double cost = 0;
  std::vector<double> res;
  problem.Evaluate(ceres::Problem::EvaluateOptions(), &cost, &res, nullptr, nullptr);
  double chi2 = 0, defect = 0;
  int n_out = 0;
  std::size_t off = 0;
  const int M = static_cast<int>(segs.size());
  for (int j = 0; j < M; ++j) {
    const int no = outputs_per_sample * (segs[static_cast<std::size_t>(j)].second - segs[static_cast<std::size_t>(j)].first + 1);
    for (int r = 0; r < no; ++r) chi2 += res[off + static_cast<std::size_t>(r)] * res[off + static_cast<std::size_t>(r)];
    n_out += no;
    off += static_cast<std::size_t>(no);
    if (j + 1 < M) {
      for (int r = 0; r < start_dim; ++r) defect = std::max(defect, std::abs(res[off + static_cast<std::size_t>(r)]) / wc);
      off += static_cast<std::size_t>(start_dim);
    }
  }
  const int ne = static_cast<int>(theta.size());
  const int unknowns = M * start_dim + ne, constraints = (M - 1) * start_dim;
  const int dof = n_out - (unknowns - constraints);
  if (dof <= 0) {
    if (error) *error = "data: not enough samples for the unknowns (dof " + std::to_string(dof) + ")";
    return false;
  }
  const double variance_factor = chi2 / dof;  // (sigma_hat / sigma_w)^2
  out->sigma_hat = sigma_w * std::sqrt(variance_factor);
  out->max_continuity_defect = defect;
  out->cost = cost;
  out->segments = M;
  out->unknowns = unknowns;
  out->residuals = static_cast<int>(res.size());
  if (!parameter_covariance(problem, theta, sigma_known ? 1.0 : variance_factor, out, error)) return false;
  out->model_parameters = p0;
  for (int e = 0; e < ne; ++e)
    out->model_parameters[static_cast<std::size_t>(est[static_cast<std::size_t>(e)])] = theta[static_cast<std::size_t>(e)];
  return true;
}

}  // namespace liftmpc::fit::detail
