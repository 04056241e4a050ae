// Dense convex QP solver for the condensed RTI subproblem:
//
//   min_z  0.5 z' H z + g' z
//   s.t.   lb  <= z   <= ub     (simple bounds; +-inf or |v| >= kNoBound = 1e20 means none)
//          lbA <= A z <= ubA    (general constraints, m rows)
//
// The split follows the RTI phases: set_hessian() (preparation: factorize H,
// which does not depend on the state estimate) and solve() (feedback: the
// gradient and bounds do). Sizes are fixed at construction; set_hessian(),
// set_constraints() and solve() never allocate.
//
// Thread safety: one object per thread.
#pragma once

#include <Eigen/Core>

namespace liftmpc {

enum class QpStatus {
  OPTIMAL = 0,
  INFEASIBLE,      ///< no z satisfies the constraints
  MAX_ITERATIONS,  ///< iteration limit reached
  NOT_CONVEX,      ///< H is not positive definite (factorization failed)
  NUMERICAL_ERROR, ///< NaN/Inf in the data, or breakdown
};

const char* to_string(QpStatus s);

/// Which algorithm solve() runs (docs/qp.md has the measurements behind the default).
enum class QpMethod {
  ACTIVE_SET = 0,  ///< dual active set, Goldfarb-Idnani 1983 (QR / Cholesky factor updates)
  INTERIOR_POINT,  ///< primal-dual interior point, Mehrotra predictor-corrector, dense normal equations
};

const char* to_string(QpMethod m);

struct QpOptions {
  int max_iterations = 500;   ///< active-set changes (active set) / Newton iterations (interior point, capped at 200)
  double feasibility_tol = 1e-10;  ///< constraint violation accepted as satisfied (relative to max(1, |bound|))
  bool warm_start = false;    ///< start from the previous active set when the solver supports it
  QpMethod method = QpMethod::ACTIVE_SET;  ///< algorithm
};

struct QpInfo {
  int iterations = 0;
  double kkt_residual = 0;  ///< inf-norm of stationarity, primal and complementarity
  double objective = 0;
  int active_constraints = 0;  ///< bounds + general rows active at the solution (active set; IP: |y| > 0 rows)
};

class DenseQpSolver {
 public:
  DenseQpSolver(int n, int m, const QpOptions& options = {});
  ~DenseQpSolver();
  DenseQpSolver(const DenseQpSolver&) = delete;
  DenseQpSolver& operator=(const DenseQpSolver&) = delete;

  int n() const;
  int m() const;

  /// Preparation: store and factorize H (n x n, symmetric). NOT_CONVEX if not PD.
  QpStatus set_hessian(const Eigen::Ref<const Eigen::MatrixXd>& H);
  /// Preparation: the general constraint matrix A (m x n).
  void set_constraints(const Eigen::Ref<const Eigen::MatrixXd>& A);
  /// Preparation: set_hessian(H) then set_constraints(A), with the warm start's
  /// factorization (QpOptions::warm_start) done once, for the new H and A, instead
  /// of after each call. Returns set_hessian's status.
  QpStatus set_problem(const Eigen::Ref<const Eigen::MatrixXd>& H, const Eigen::Ref<const Eigen::MatrixXd>& A);

  /// Feedback: solve with the stored H and A. z (n), and multipliers:
  /// y_bounds (n) and y_A (m), positive on active upper bounds and negative on
  /// active lower bounds, so that H z + g + y_bounds + A' y_A = 0.
  QpStatus solve(const Eigen::Ref<const Eigen::VectorXd>& g,
                 const Eigen::Ref<const Eigen::VectorXd>& lb, const Eigen::Ref<const Eigen::VectorXd>& ub,
                 const Eigen::Ref<const Eigen::VectorXd>& lbA, const Eigen::Ref<const Eigen::VectorXd>& ubA,
                 QpInfo* info = nullptr);

  const Eigen::VectorXd& z() const;
  const Eigen::VectorXd& y_bounds() const;
  const Eigen::VectorXd& y_A() const;

  /// Human-readable reason for the last non-OPTIMAL status of set_hessian()/set_constraints()/solve(),
  /// naming the offending field ("H(3,2) is NaN", "lb(4) > ub(4)", ...); "" after success.
  const char* last_message() const;
  /// Options can be changed between solves (e.g. the method); sizes cannot. The interior
  /// point workspace is allocated only when that method is selected (here or at construction).
  void set_options(const QpOptions& options);
  const QpOptions& options() const;

 private:
  struct Impl;
  Impl* impl_;
  QpStatus set_hessian_impl(const Eigen::Ref<const Eigen::MatrixXd>& H, bool warm);
  void set_constraints_impl(const Eigen::Ref<const Eigen::MatrixXd>& A, bool warm);
};

/// KKT residual (inf-norm) of a candidate primal-dual point, independent of any solver:
/// max of |H z + g + y_b + A' y_A|, bound/constraint violations and complementarity
/// (multiplier sign consistent with the active side, times the slack).
double qp_kkt_residual(const Eigen::Ref<const Eigen::MatrixXd>& H, const Eigen::Ref<const Eigen::VectorXd>& g,
                       const Eigen::Ref<const Eigen::MatrixXd>& A,
                       const Eigen::Ref<const Eigen::VectorXd>& lb, const Eigen::Ref<const Eigen::VectorXd>& ub,
                       const Eigen::Ref<const Eigen::VectorXd>& lbA, const Eigen::Ref<const Eigen::VectorXd>& ubA,
                       const Eigen::Ref<const Eigen::VectorXd>& z, const Eigen::Ref<const Eigen::VectorXd>& y_b,
                       const Eigen::Ref<const Eigen::VectorXd>& y_A);

}  // namespace liftmpc
