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
#include <memory>
#include <vector>

#include "liftmpc/qp.hpp"

namespace liftmpc {

namespace qp_detail {
class RiccatiRecursion;  // solver/src/qp/riccati_recursion.hpp (private)
}

struct OcpQpDims {
  int N = 0, nx = 0, nu = 0;
  /// N + 1 lists: the bounded components of w_k (indices into [x; u], stage N: into x).
  std::vector<std::vector<int>> idxb;
  /// N + 1 counts of general rows.
  std::vector<int> ng;
  /// Convenience: the same bounds / row count at every stage (resized to N + 1).
  static OcpQpDims uniform(int N, int nx, int nu);
};

/// A stage matrix of OcpQp: a view of column-major storage (fixed size; assigning
/// to it copies into that storage).
using OcpQpMatrix = Eigen::Map<Eigen::MatrixXd>;

/// The data of one QP; sized by the constructor, filled by the caller.
///
/// BA and H view one stage-ordered array owned by the OcpQp (k = 0..N: [A B]_k, then
/// H_k), unless bind_BA() / bind_H() point a stage at the caller's storage (e.g. the
/// RTI solver's linearization, or one Hessian shared by every stage): no copy. The
/// solvers only read through the views. Copies are deep (a copy owns its data).
struct OcpQp {
  explicit OcpQp(const OcpQpDims& dims);
  OcpQp(const OcpQp& other);
  OcpQp(OcpQp&&) noexcept = default;
  OcpQp& operator=(const OcpQp&) = delete;
  OcpQp& operator=(OcpQp&&) = delete;
  OcpQpDims dims;
  std::vector<OcpQpMatrix> BA;      ///< N: nx x nw, [A_k B_k]
  std::vector<Eigen::VectorXd> b;   ///< N: nx
  std::vector<OcpQpMatrix> H;       ///< N + 1: nw x nw (stage N: nx x nx), symmetric
  std::vector<Eigen::VectorXd> g;   ///< N + 1
  std::vector<Eigen::VectorXd> lb, ub;  ///< N + 1: one entry per idxb[k]
  std::vector<Eigen::MatrixXd> C;   ///< N + 1: ng[k] x nw (stage N: ng[N] x nx)
  std::vector<Eigen::VectorXd> lg, ug;

  /// Stage k's [A B] (nx x nw, column-major) / H (n_k x n_k) read from `data`, which
  /// must stay alive and unchanged while a solver uses this QP; nullptr: the own array.
  void bind_BA(int k, const double* data);
  void bind_H(int k, const double* data);

 private:
  std::vector<double> store_;  // [A B]_0..N-1, then H_0..N, stage-ordered
  std::size_t ba_offset(int k) const;
  std::size_t h_offset(int k) const;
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
  std::unique_ptr<qp_detail::RiccatiRecursion> rec_;  // the factorization, sweeps and dynamics products (shared code)
};


/// Options of RiccatiActiveSetSolver.
struct RiccatiActiveSetOptions {
  /// Working-set changes (primal-dual active set iterations) per prepare() / solve().
  int max_changes = 30;
  /// Refinement sweeps per working set (augmented Lagrangian / iterative refinement).
  int max_refinements = 12;
  /// Relative stationarity, dynamics and active-constraint residuals at the answer.
  double tolerance = 1e-11;
  /// Penalty of an active constraint: penalty x (largest diagonal entry of the H_k) / |c_i|^2.
  double penalty = 1e8;
};

/// A primal-dual active-set solver for the same stage-wise QP, built for RTI:
/// every matrix factorization happens in prepare(), the feedback solve() at the
/// actual x0 usually costs one forward sweep (O(N nx (nx + nu))).
///
/// The active constraints of a working set are held as equalities by an
/// augmented Lagrangian: the Riccati recursion factorizes
/// H_k + sum_active sigma_i c_i c_i' (linear in N); iterative refinement on the
/// residuals of the equality-constrained QP (stationarity, dynamics, active
/// constraints, x_0) makes the answer exact to the tolerance; the working set
/// then changes by the primal-dual active set rule (drop a wrong-sign
/// multiplier, add a violated constraint; all at once) and the recursion is
/// refactorized only from the last changed stage down to stage 0. The answer
/// satisfies the KKT conditions to the tolerance (no wrong OPTIMAL); when the
/// rule has not settled after max_changes, MAX_ITERATIONS (the RTI path falls
/// back to RiccatiIpmSolver then).
///
/// prepare(qp, x0_guess) solves the QP at a predicted x_0 (the RTI path: the
/// linearization point, i.e. a zero step) from the previous call's working set and keeps
/// the factorization; solve(x0) moves the prepared solution to the actual x0
/// along the prepared recursion (exact while the working set stays optimal),
/// checks feasibility and the multipliers' signs, and only when they fail
/// continues with refinement and working-set changes. The QP passed to
/// prepare() must stay alive and unchanged until solve() returns.
/// No allocation after construction. Thread safety: one solver per thread.
class RiccatiActiveSetSolver {
 public:
  explicit RiccatiActiveSetSolver(const OcpQpDims& dims, const RiccatiActiveSetOptions& options = {});
  ~RiccatiActiveSetSolver();
  RiccatiActiveSetSolver(const RiccatiActiveSetSolver&) = delete;
  RiccatiActiveSetSolver& operator=(const RiccatiActiveSetSolver&) = delete;

  /// Preparation: the solution at x_0 = x0_guess (statuses as solve()).
  QpStatus prepare(const OcpQp& qp, const Eigen::Ref<const Eigen::VectorXd>& x0_guess, QpInfo* info = nullptr);
  /// Feedback: the solution at x_0 = x0 of the prepared QP. OPTIMAL, MAX_ITERATIONS,
  /// INFEASIBLE (lower > upper), NOT_CONVEX (a Riccati block not positive definite),
  /// NUMERICAL_ERROR (non-finite data, no prepared QP, or refinement breakdown).
  QpStatus solve(const Eigen::Ref<const Eigen::VectorXd>& x0, QpInfo* info = nullptr);
  /// prepare(qp, x0) + solve(x0).
  QpStatus solve(const OcpQp& qp, const Eigen::Ref<const Eigen::VectorXd>& x0, QpInfo* info = nullptr);

  /// Start the next prepare() from this working set: the sides with a nonzero
  /// multiplier (the dense convention, e.g. RiccatiIpmSolver's y where |y| > threshold).
  void set_working_set(const std::vector<Eigen::VectorXd>& y_bounds, const std::vector<Eigen::VectorXd>& y_general,
                       double threshold);
  /// Move the working set (and its multipliers) one stage forward, as an RTI
  /// shift moves the trajectory: stage k takes stage k + 1's sides where the
  /// two stages have the same side (same bounded component / row); stages
  /// N - 1 and N keep theirs.
  void shift_working_set();
  /// Forget the working set (the next prepare() starts with no active constraint).
  void clear_working_set();

  const std::vector<Eigen::VectorXd>& w() const { return w_; }
  const std::vector<Eigen::VectorXd>& y_bounds() const { return yb_; }
  const std::vector<Eigen::VectorXd>& y_general() const { return yg_; }
  /// Dynamics multipliers (after a one-sweep solve() computed on first access).
  const std::vector<Eigen::VectorXd>& pi() const;
  const char* last_message() const { return message_; }
  const RiccatiActiveSetOptions& options() const { return opt_; }
  void set_options(const RiccatiActiveSetOptions& o) { opt_ = o; }
  /// The last call's work: factorizations (stages refactorized / N + 1, summed),
  /// refinement sweeps and working-set changes.
  double last_factorizations() const { return n_fact_; }
  int last_refinements() const { return n_ref_; }
  int last_changes() const { return n_chg_; }

 private:
  struct Stage;
  OcpQpDims dims_;
  RiccatiActiveSetOptions opt_;
  std::vector<Stage> st_;
  std::vector<Eigen::VectorXd> w_, yb_, yg_;
  mutable std::vector<Eigen::VectorXd> pi_, dpi_;
  Eigen::VectorXd dx0_;
  const OcpQp* qp_ = nullptr;
  bool prepared_ = false;
  // solve()'s one-sweep path leaves pi_ without its step P_{k+1} dx_{k+1} (not needed
  // for u0: the feedback does not read P); settle_pi() adds it from the stages' dw.
  mutable bool pi_stale_ = false;
  void settle_pi() const;
  bool dynamics_loaded_ = false;  // the recursion's padded [A B]' are those of qp_
  bool at_zero_ = false;  // w = 0, pi = 0: the next residuals() skips the products
  double hscale_ = 1, bscale_ = 0, gscale_ = 0;
  double n_fact_ = 0;
  int n_ref_ = 0, n_chg_ = 0;
  std::unique_ptr<qp_detail::RiccatiRecursion> rec_;  // the factorization, sweeps and dynamics products (shared code)
  char message_[160] = {0};

  bool load(const OcpQp& qp);            // checks, bounds, scales, padded dynamics
  bool factorize(int from_stage);        // Riccati factors for the working set, stages from_stage..0
  void backward();                       // gt, re -> p, kff
  void forward(const Eigen::Ref<const Eigen::VectorXd>& dx0, bool homogeneous);  // -> dw (st.dw), dpi_
  double residuals(const Eigen::Ref<const Eigen::VectorXd>& x0, double* rp);  // relative stationarity; *rp primal
  void refine_step();                    // one correction from the residuals
  int update_working_set(bool* changed, bool single_add);  // returns the last changed stage (-1 none)
  void polish_bound_multipliers();
  int drop_wrong_signs();               // at a stalled point; returns the last stage changed (-1 none)
  void save_point();
  int restore_point();                   // returns the last stage whose working set differs
  QpStatus iterate(const Eigen::Ref<const Eigen::VectorXd>& x0, QpInfo* info, bool refine_first);
  void publish();                        // y -> yb_, yg_
};

}  // namespace liftmpc
