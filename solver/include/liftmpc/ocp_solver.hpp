// The RTI solver: direct multiple shooting, generalized Gauss-Newton, and
// either full condensing + a dense QP (short horizons) or a Riccati-based
// interior point method on the stage-wise QP (long horizons, linear in N),
// with any of the five lifted integrators. Parts (solver/src/rti/):
//   ocp_layout       sizes, options, the constraint rows
//   stage_cost       the least-squares cost (one assembly for prepare and stage_terms)
//   shooting_memory  iterate, lifted memories, linearization per interval
//   qp_path          the QP interface; condensed_path.cpp, riccati_path.cpp
//   prep_pool        threads for the preparation (ExecutionOptions::threads)
//   solution_builder sizing and filling RtiSolution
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
// solvers are independent (each owns its preparation threads, if any).
// prepare() and feedback() do not allocate after create() when the
// RtiSolution passed in comes from make_solution() (or keeps the vectors a
// previous call sized).
#pragma once

#include <Eigen/Core>
#include <memory>
#include <string>

#include "liftmpc/ocp_validate.hpp"
#include "liftmpc/types.hpp"

namespace liftmpc {

class Model;

/// Which QP path the RTI solver uses (docs/qp.md, docs/ocp.md).
enum class QpSolverKind {
  AUTO = 0,  ///< by the measured crossover: DENSE for short horizons, RICCATI for long ones
  DENSE,     ///< full condensing + dense active set (warm started; O(N^2..N^3))
  RICCATI,   ///< Riccati-based primal-dual interior point on the stage-wise QP (O(N))
};
const char* to_string(QpSolverKind k);

/// How a solver runs (not part of the OCP's mathematics: results do not depend
/// on it, up to the QP tolerance between the QP paths).
struct ExecutionOptions {
  QpSolverKind qp_solver = QpSolverKind::AUTO;
  /// Threads for the preparation phase (integration + linearization per interval),
  /// 1 = the calling thread only. Results are bit-identical for every value.
  int threads = 1;
  /// A carried model's tapes as machine code (ExpressionLimits::native_code; bit for bit
  /// the interpreter's results); false = the interpreter. No effect on compiled models.
  bool native_code = true;
};

// riccati_crossover_N(nx, nu), the horizon from which AUTO picks RICCATI: liftmpc/ocp_validate.hpp
// (the memory estimate of check_ocp follows the same rule).

class OcpSolver {
 public:
  static std::unique_ptr<OcpSolver> create(const OcpDefinition& def, std::string* error);
  static std::unique_ptr<OcpSolver> create(const OcpDefinition& def, const ExecutionOptions& exec,
                                           std::string* error);
  ~OcpSolver();
  OcpSolver(const OcpSolver&) = delete;
  OcpSolver& operator=(const OcpSolver&) = delete;

  const OcpDefinition& definition() const;
  const OcpDimensions& dims() const;
  const Model& model() const;
  /// The QP path in use (AUTO resolved) and the preparation threads.
  QpSolverKind qp_solver() const;
  int threads() const;

  /// A solution with every buffer sized for this OCP (u0, U, X) and capacity
  /// reserved for the id and messages: feedback() into it never allocates.
  RtiSolution make_solution() const;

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

  /// Objective at the last linearization point (0.5 sum |y - yref|_W^2).
  double cost() const;

  /// Verification access (allocates; not for the hot path). For stage
  /// k = 0..N at the current iterate: the least-squares residual r_k = y_k - yref_k,
  /// its Jacobian J_k (ny x (nx+nu); terminal: ny_N x nx), the weight W_k, and
  /// the Gauss-Newton Hessian block Q_k and gradient q_k that the solver stored
  /// at its last preparation (call prepare(false) first for a consistent view).
  struct StageTerms {
    Eigen::VectorXd r;
    Eigen::MatrixXd J;
    Eigen::MatrixXd W;
    Eigen::MatrixXd Q;
    Eigen::VectorXd q;
  };
  StageTerms stage_terms(int k) const;
  /// The parameters used at stage k (np) and the per-stage reference (ny, or ny_N at k = N).
  Eigen::VectorXd stage_parameters(int k) const;

  struct Impl;

 private:
  explicit OcpSolver(std::unique_ptr<Impl> impl);
  std::unique_ptr<Impl> impl_;
};

}  // namespace liftmpc
