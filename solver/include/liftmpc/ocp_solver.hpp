// The RTI solver: direct multiple shooting, generalized Gauss-Newton, full
// condensing and a dense QP, with any of the five lifted integrators.
//
// Usage (RTI):
//   std::string err;
//   auto solver = OcpSolver::create(def, &err);   // validates; nullptr + err on failure
//   solver->prepare();                            // first preparation
//   for each sample:
//     solver->feedback(estimate, solution);       // embed x0, solve QP, apply step -> u0
//     ... send solution.u0 ...
//     solver->prepare();                          // shift, integrate, linearize, condense
//
// In SQP mode (options.mode == SQP) feedback() iterates to the tolerance
// (each iteration a prepare + feedback without shift) and prepare() only shifts.
//
// Thread safety: one OcpSolver per thread (or serialize calls); distinct
// solvers are independent. prepare() and feedback() do not allocate after
// create() as long as the RtiSolution passed in keeps its vectors (the first
// call sizes them).
#pragma once

#include <Eigen/Core>
#include <memory>
#include <string>

#include "liftmpc/types.hpp"

namespace liftmpc {

class Model;

class OcpSolver {
 public:
  static std::unique_ptr<OcpSolver> create(const OcpDefinition& def, std::string* error);
  ~OcpSolver();
  OcpSolver(const OcpSolver&) = delete;
  OcpSolver& operator=(const OcpSolver&) = delete;

  const OcpDefinition& definition() const;
  const OcpDimensions& dims() const;
  const Model& model() const;

  /// Preparation phase. With `shift` (the default after a feedback) the
  /// trajectory and the lifted variables move one interval forward first.
  void prepare(bool shift = true);

  /// Feedback phase for an estimate: validates it (sizes, finiteness; an
  /// invalid estimate gets status INVALID_INPUT and a message naming the
  /// field, nothing changes), applies new references/parameters (which
  /// triggers a re-preparation, counted in preparation_us), solves the QP with
  /// x0, applies the step and fills `out` (u0, predicted U and X, statistics).
  SolveStatus feedback(const StateEstimate& est, RtiSolution& out);

  /// Convenience: feedback for x0 with the stored references.
  SolveStatus feedback(const Eigen::Ref<const Eigen::VectorXd>& x0, RtiSolution& out);

  /// SQP to options.sqp_tolerance at fixed x0 (no shift), from the current iterate.
  SolveStatus solve_sqp(const Eigen::Ref<const Eigen::VectorXd>& x0, RtiSolution& out,
                        int max_iterations = -1);

  /// Current iterate: X is nx x (N+1), U is nu x N (column k = stage k).
  const Eigen::MatrixXd& X() const;
  const Eigen::MatrixXd& U() const;
  /// Replace the iterate (the lifted variables are re-initialized).
  void set_iterate(const Eigen::Ref<const Eigen::MatrixXd>& X, const Eigen::Ref<const Eigen::MatrixXd>& U);

  /// Objective of the current iterate (0.5 sum |y - yref|_W^2).
  double cost() const;

  struct Impl;

 private:
  explicit OcpSolver(std::unique_ptr<Impl> impl);
  std::unique_ptr<Impl> impl_;
};

}  // namespace liftmpc
