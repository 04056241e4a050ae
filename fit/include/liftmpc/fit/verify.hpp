// Gauss-Newton cost verification of the OCP solver against Ceres (liftmpc-fit verify).
//
// 1. Terms at a check point (X, U) (the solver's iterate after a few SQP
//    iterations, optionally perturbed): the OCP's least-squares residuals are
//    built as a ceres::Problem, one residual block per stage (linear part
//    Vx x + Vu u, model outputs through ceres::Jet by DynamicAutoDiffCostFunction),
//    evaluated with ceres::Problem::Evaluate. Compared with the solver: cost,
//    r_k, J_k (unweighted blocks), Q_k = J_k' W J_k and q_k = J_k' W r_k (blocks
//    weighted by W^(1/2)), relative tolerance 1e-10 (see compare rules below).
// 2. Optimum: Ceres solves the OCP by single shooting: the parameter blocks are
//    u_0..u_N-1 with the control bounds as Ceres parameter bounds (exact), one
//    cost function simulates x_k+1 = phi(x_k, u_k) from x_0 with an independent
//    Gauss-Legendre collocation integrator (the OCP's S and N_s, Newton to
//    convergence, fit/collocation.hpp) and its sensitivities dx_k/dU. State
//    bounds cannot be imposed this way: the check requires them to be inactive at
//    the solver's optimum (margin > 1e-8, reported; otherwise the comparison is
//    refused as a failed check) and satisfied at the Ceres solution. Compared
//    with the solver's converged SQP solution: cost (relative 1e-6) and U*
//    (max |dU| <= 1e-5 max(1, max |U*|)). General constraints D are not supported.
//    (A multiple-shooting variant with an augmented-Lagrangian continuity penalty
//    was tried first; Ceres' LM converged far too slowly on it.)
//
// Compare rules: scalars |a - b| / max(|a|, |b|); vectors max|a - b| / max(max|a|,
// max|b|) per stage; matrices per row: max_j |a_ij - b_ij| / max_j max(|a_ij|, |b_ij|)
// (a row that is zero in both passes). The worst stage/row is reported.
//
// Thread safety: reentrant (no shared state); each call builds its own objects.
#pragma once

#include <Eigen/Core>
#include <string>
#include <vector>

#include "liftmpc/types.hpp"

namespace liftmpc::fit {

struct VerifyOptions {
  std::vector<double> x0;      ///< initial state; empty = the definition's x_init
  int check_iterations = 2;    ///< SQP iterations before the check point
  double perturbation = 0.0;   ///< deterministic relative perturbation of (X, U) at the check point
  double tol_terms = 1e-10;
  double tol_cost = 1e-6;
  double tol_u = 1e-5;
  bool compare_optimum = true;  ///< false: only the terms at the check point (no Ceres solve)
};

/// What the solver reports (a plain struct so that tests can corrupt it).
struct SolverOutputs {
  // At the check point:
  Eigen::MatrixXd X, U;               ///< nx x (N+1), nu x N
  double cost = 0.0;
  std::vector<Eigen::VectorXd> r;     ///< N+1 residuals y_k - yref_k
  std::vector<Eigen::MatrixXd> J;     ///< N+1: ny x (nx+nu); terminal ny_N x nx
  std::vector<Eigen::MatrixXd> Q;     ///< N+1 Gauss-Newton blocks
  std::vector<Eigen::VectorXd> q;     ///< N+1 gradients
  // The converged SQP solution:
  std::string status;                 ///< "SUCCESS" when converged
  Eigen::MatrixXd X_opt, U_opt;
  double cost_opt = 0.0;
  int sqp_iterations = 0;
};

struct Check {
  std::string name;
  double error = 0.0;
  double tolerance = 0.0;
  bool pass = false;
  std::string where;  ///< worst stage / row, or a note
};

struct VerifyReport {
  std::string ocp_id;
  std::vector<Check> checks;
  std::vector<std::string> notes;
  bool ok() const {
    if (checks.empty()) return false;
    for (const auto& c : checks)
      if (!c.pass) return false;
    return true;
  }
  std::string text() const;
};

/// Parses an OCP definition (liftmpc JSON format); errors are prefixed by `source`.
bool parse_ocp_json(const std::string& text, const std::string& source, OcpDefinition* def, std::string* error);

/// Runs the liftmpc solver (SQP mode) and collects its outputs.
bool collect_solver_outputs(const OcpDefinition& def, const VerifyOptions& opt, SolverOutputs* out,
                            std::string* error);

/// The comparison with Ceres. False (and *error) only for unusable input
/// (unsupported model or constraints, wrong sizes); failed checks are in *report.
bool verify_solver_outputs(const OcpDefinition& def, const VerifyOptions& opt, const SolverOutputs& s,
                           VerifyReport* report, std::string* error);

/// collect_solver_outputs + verify_solver_outputs.
bool run_verification(const OcpDefinition& def, const VerifyOptions& opt, VerifyReport* report, std::string* error);

}  // namespace liftmpc::fit
