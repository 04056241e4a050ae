// The stage-wise (sparse) QP of an optimal control problem and a Riccati-based
// primal-dual interior point solver for it, whose cost grows linearly in N:
//
//   min  sum_{k<N} 0.5 w_k' H_k w_k + g_k' w_k  +  0.5 x_N' H_N x_N + g_N' x_N
//   s.t. x_0 = x0 (given),   x_{k+1} = A_k x_k + B_k u_k + b_k   (k < N)
//        lb_k <= w_k(idxb_k) <= ub_k,   lg_k <= C_k w_k <= ug_k
//
// with w_k = [x_k; u_k] (nw = nx + nu) for k < N and w_N = x_N. A side at or
// beyond 1e20 in magnitude (or infinite) is absent; lower = upper is an equality.
// Bounds on x_0 are constants (x_0 is fixed) and must hold at x0.
//
// The method (Mehrotra predictor-corrector; see docs/qp.md): the slacks and
// multipliers of the inequalities are eliminated, which adds the barrier terms
// C' diag(lambda/s) C to the stage Hessians and a term to the gradients; the
// remaining equality-constrained LQ problem is solved by one backward Riccati
// recursion (Cholesky of the nu x nu blocks) and one forward sweep. The
// corrector reuses the factorization (a vector sweep only). Per iteration
// O(N (nx + nu)^3); no allocation after construction.
//
// Thread safety: one solver per thread; OcpQp data is read only during solve().
#pragma once

#include <Eigen/Core>
#include <vector>

#include "liftmpc/qp.hpp"

namespace liftmpc {

struct OcpQpDims {
  int N = 0, nx = 0, nu = 0;
  /// N + 1 lists: the bounded components of w_k (indices into [x; u], stage N: into x).
  std::vector<std::vector<int>> idxb;
  /// N + 1 counts of general rows.
  std::vector<int> ng;
  /// Convenience: the same bounds / row count at every stage (resized to N + 1).
  static OcpQpDims uniform(int N, int nx, int nu);
};

/// The data of one QP; sized by the constructor, filled by the caller.
struct OcpQp {
  explicit OcpQp(const OcpQpDims& dims);
  OcpQpDims dims;
  std::vector<Eigen::MatrixXd> BA;  ///< N: nx x nw, [A_k B_k]
  std::vector<Eigen::VectorXd> b;   ///< N: nx
  std::vector<Eigen::MatrixXd> H;   ///< N + 1: nw x nw (stage N: nx x nx), symmetric
  std::vector<Eigen::VectorXd> g;   ///< N + 1
  std::vector<Eigen::VectorXd> lb, ub;  ///< N + 1: one entry per idxb[k]
  std::vector<Eigen::MatrixXd> C;   ///< N + 1: ng[k] x nw (stage N: ng[N] x nx)
  std::vector<Eigen::VectorXd> lg, ug;
};

struct RiccatiIpmOptions {
  int max_iterations = 60;
  /// Stop when the stationarity and primal residuals (relative to the data's
  /// magnitude) are below this and the mean complementarity below 1e-4 times it.
  double tolerance = 1e-10;
  /// Warm start (for RTI, where one QP follows another with the same structure):
  /// when the previous solve ended OPTIMAL, the slacks start at the initial
  /// point's own distances to the bounds and the multipliers at the previous
  /// solution's (same stage), both raised to at least warm_floor; otherwise,
  /// and when false, the cold start (slacks >= 1, multipliers 1). A warm start
  /// that has not converged after 25 iterations is abandoned for a cold start
  /// (QpInfo::iterations counts both).
  bool warm_start = false;
  double warm_floor = 1e-2;
};

class RiccatiIpmSolver {
 public:
  explicit RiccatiIpmSolver(const OcpQpDims& dims, const RiccatiIpmOptions& options = {});
  ~RiccatiIpmSolver();
  RiccatiIpmSolver(const RiccatiIpmSolver&) = delete;
  RiccatiIpmSolver& operator=(const RiccatiIpmSolver&) = delete;

  /// Solve with x_0 = x0. OPTIMAL, INFEASIBLE (detected: lower > upper, or the
  /// iteration stalls with a primal residual), MAX_ITERATIONS, NOT_CONVEX (a
  /// Riccati block not positive definite), NUMERICAL_ERROR (non-finite data).
  QpStatus solve(const OcpQp& qp, const Eigen::Ref<const Eigen::VectorXd>& x0, QpInfo* info = nullptr);

  /// The solution: w_k = [x_k; u_k] (stage N: x_N).
  const std::vector<Eigen::VectorXd>& w() const { return w_; }
  /// Multipliers, positive on active upper sides and negative on active lower sides
  /// (so that H w + g + [A' pi_k - pi_{k-1}; B' pi_k] + E' y_b + C' y_g = 0).
  const std::vector<Eigen::VectorXd>& y_bounds() const { return yb_; }
  const std::vector<Eigen::VectorXd>& y_general() const { return yg_; }
  /// Dynamics multipliers pi_k of x_{k+1} = A_k x_k + B_k u_k + b_k (N vectors).
  const std::vector<Eigen::VectorXd>& pi() const { return pi_; }
  const char* last_message() const { return message_; }
  const RiccatiIpmOptions& options() const { return opt_; }
  void set_options(const RiccatiIpmOptions& o) { opt_ = o; }

 private:
  struct Stage;
  OcpQpDims dims_;
  RiccatiIpmOptions opt_;
  std::vector<Stage> st_;
  std::vector<Eigen::VectorXd> w_, wn_, yb_, yg_, pi_, pin_;
  Eigen::VectorXd tnx_, tnx2_, dx0_;
  char message_[160] = {0};

  QpStatus solve_from(const OcpQp& qp, const Eigen::Ref<const Eigen::VectorXd>& x0, QpInfo* info, bool warm,
                      int max_it);  // one interior point run, warm or cold start
  bool factorize();                 // barrier Hessians -> Riccati factors
  void sweep(const Eigen::Ref<const Eigen::VectorXd>& x0);  // barrier gradients -> wn_, pin_
  void barrier_gradient(double tau_scale, bool corrector, double sigma_mu);
  double stationarity(const OcpQp& qp);
  void save_best();
  void restore_best();
  const OcpQp* qp_ = nullptr;
  double gscale_ = 0;
  bool have_warm_ = false;  // the last solve ended OPTIMAL: its multipliers are a warm start
  int ldx_ = 8, ldw_ = 8;  // padded leading dimensions (multiples of 8) of nx and nx + nu
  // Per-solve scratch shared by the stages (small per-stage data stays in cache
  // for long horizons): P_{k+1} [A B] (ldx x nw), [A B]' P [A B] (ldw x nw),
  // (L^{-1} M_ux)' (nx x nu), padded vectors (ldx, ldw, ldx, ldx).
  Eigen::MatrixXd wPBA_, wW_, wM_, wVt_;  // wM_: nw x nw, the stage's M
  Eigen::VectorXd wtp_, wmp_, wxp_, wpp_;
};

}  // namespace liftmpc
