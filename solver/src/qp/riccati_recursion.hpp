// Private: the Riccati recursion of the stage-wise QP (liftmpc/ocp_qp.hpp), shared by
// RiccatiIpmSolver (barrier Hessians) and RiccatiActiveSetSolver (active constraints as
// penalties): one stage factorization, the backward vector sweep and the forward sweep.
//
// For the LQ problem with stage Hessians M_k (H_k plus the caller's terms), gradients gt_k
// and dynamics dx_{k+1} = [A B]_k dw_k + re_k:
//   M_k     = H_k (+ terms) + [A B]' P_{k+1} [A B]           (stage_hessian + the caller's terms)
//   L L'    = M_uu,  K = -M_uu^{-1} M_ux,  P_k = M_xx - M_xu M_uu^{-1} M_ux   (factor_stage)
//   p_k     = m_x + M_xu kff,  kff = -M_uu^{-1} m_u,  m = gt + [A B]' (P_{k+1} re + p_{k+1})   (backward)
//   dw_k    = [dx_k; kff + K dx_k],  dx_{k+1} = [A B] dw_k + re_k,  pi_k = P_{k+1} dx_{k+1} + p_{k+1}   (forward)
// The products run on the integrators' register-blocked kernels (small_kernels.hpp) on
// padded column-major storage: ldx = pad8(nx), ldw = pad8(nx + nu) rows, padding rows zero.
// No allocation after init(). Thread safety: one object per solver.
#pragma once

#include <Eigen/Dense>
#include <algorithm>
#include <cstddef>
#include <vector>

#include "liftmpc/ocp_qp.hpp"

namespace liftmpc::qp_detail {

/// The Riccati data of one stage (stages 0..N; the dynamics and gains only for k < N):
/// views of one contiguous, stage-ordered array owned by the RiccatiRecursion (stage k's
/// block [A B]', P, K', M_xu, L, p, kff, gt, re, each starting on 64 bytes), so that
/// the sweeps walk memory forwards / backwards linearly.
struct RiccatiStage {
  using MatMap = Eigen::Map<Eigen::MatrixXd>;
  using VecMap = Eigen::Map<Eigen::VectorXd>;
  int n = 0, nb = 0, ng = 0, nc = 0;  ///< w_k's size (nx + nu, stage N: nx), bounds, general rows, nb + ng
  MatMap P{nullptr, 0, 0};     ///< ldx x nx cost-to-go (stages 1..N)
  VecMap p{nullptr, 0};        ///< nx
  MatMap BAt{nullptr, 0, 0};   ///< ldw x nx: [A B]' padded (k < N), set per solve
  MatMap L{nullptr, 0, 0};     ///< nu x nu Cholesky factor of M_uu
  MatMap Kt{nullptr, 0, 0};    ///< nx x nu: K' (K = -M_uu^{-1} M_ux, the feedback)
  MatMap Mxu{nullptr, 0, 0};   ///< nx x nu: M_xu
  VecMap kff{nullptr, 0};      ///< nu feedforward
  VecMap gt{nullptr, 0};       ///< n: the gradient of the LQ problem (set by the solver)
  VecMap re{nullptr, 0};       ///< nx: the dynamics residual (k < N; set by the solver)
};

class RiccatiRecursion {
 public:
  /// Sizes st (N + 1 stages: n, nb, ng, nc and the Riccati data), the solution vectors
  /// w (n), yb (nb), yg (ng), pi (N x nx) and the scratch.
  template <class Stage>
  void init(const OcpQpDims& d, std::vector<Stage>& st, std::vector<Eigen::VectorXd>& w,
            std::vector<Eigen::VectorXd>& yb, std::vector<Eigen::VectorXd>& yg,
            std::vector<Eigen::VectorXd>& pi);

  /// The padded transpose [A B]_k' (constant during a solve; [A B] itself is read from BA).
  void load_dynamics(RiccatiStage& s, const OcpQpMatrix& BA) const;
  /// M = H + [A B]' P_{k+1} [A B] (nw x nw, full symmetric); the caller adds its terms
  /// to the returned matrix before factor_stage().
  Eigen::MatrixXd& stage_hessian(const RiccatiStage& s, const RiccatiStage& s1, const OcpQpMatrix& BA,
                                 const OcpQpMatrix& H);
  /// From the matrix of stage_hessian(): L, Mxu, Kt and (with_P, k >= 1) P_k. False if
  /// M_uu is not positive definite (then message names stage k).
  bool factor_stage(RiccatiStage& s, int k, bool with_P, char* message, std::size_t size);
  /// [A B]_k' pi (the dynamics term of the stationarity of w_k): s.n values, valid
  /// until the next call.
  const double* dynamics_transpose_times(const RiccatiStage& s, const Eigen::VectorXd& pi);
  /// s.re = [A B]_k w_k + b_k - x_{k+1} (x_{k+1} = the first nx entries of w_next).
  void dynamics_residual(RiccatiStage& s, const Eigen::VectorXd& b, const Eigen::VectorXd& w,
                         const Eigen::VectorXd& w_next);
  /// The backward vector sweep over N - 1..0: p_N = gt_N, then kff and p of every stage.
  template <class Stage>
  void backward(std::vector<Stage>& st, int N);
  /// The forward sweep from dx_0 = dx0 (homogeneous: without kff, re and p, the response to
  /// dx0 alone): w(k) = dw_k (nw; w(N) = dx_N, nx), pi(k) = pi_k (k < N; with_pi false:
  /// not computed, P not read; homogeneous_pi() gives them later).
  template <class Stage, class W, class Pi>
  void forward(std::vector<Stage>& st, int N, const Eigen::Ref<const Eigen::VectorXd>& dx0,
               bool homogeneous, W&& w, Pi&& pi, bool with_pi = true);
  /// pi = P_{k+1} dx_{k+1} (the homogeneous sweep's multiplier from its dx_{k+1}).
  void homogeneous_pi(const RiccatiStage& s1, const double* dx1, Eigen::VectorXd& pi);

 private:
  int nx_ = 0, nu_ = 0, ldx_ = 8, ldw_ = 8;
  // Per-solve scratch shared by the stages (the per-stage data stays small):
  // P_{k+1} [A B] (ldx x nw), [A B]' P [A B] (ldw x nw), M (nw x nw), (L^{-1} M_ux)' (nx x nu),
  // padded vectors (ldx, ldw, ldx, ldx) and dx (nx).
  Eigen::MatrixXd wPBA_, wW_, wM_, wVt_;
  Eigen::VectorXd wtp_, wmp_, wxp_, wpp_, wwp_, dx_;
  std::vector<double> arena_;  // the stages' data (RiccatiStage), 64-byte aligned blocks

  void backward_stage(RiccatiStage& s, const RiccatiStage& s1, bool with_p);
  void forward_stage(const RiccatiStage& s, const RiccatiStage& s1, bool homogeneous, Eigen::VectorXd& w,
                     Eigen::VectorXd* pi);
  std::size_t stage_doubles(const OcpQpDims& d, int k) const;
  void init_stage(RiccatiStage& s, const OcpQpDims& d, int k, double* block);
  void init_scratch();
  double* arena_begin(std::size_t total);
};

template <class Stage>
void RiccatiRecursion::init(const OcpQpDims& d, std::vector<Stage>& st, std::vector<Eigen::VectorXd>& w,
                            std::vector<Eigen::VectorXd>& yb, std::vector<Eigen::VectorXd>& yg,
                            std::vector<Eigen::VectorXd>& pi) {
  nx_ = d.nx;
  nu_ = d.nu;
  ldx_ = (std::max(nx_, 1) + 7) & ~7;
  ldw_ = (std::max(nx_ + nu_, 1) + 7) & ~7;
  st.resize(d.N + 1);
  w.resize(d.N + 1);
  yb.resize(d.N + 1);
  yg.resize(d.N + 1);
  pi.assign(d.N, Eigen::VectorXd::Zero(nx_));
  std::size_t total = 0;
  for (int k = 0; k <= d.N; ++k) total += stage_doubles(d, k);
  double* block = arena_begin(total);
  for (int k = 0; k <= d.N; ++k) {
    init_stage(st[k], d, k, block);
    block += stage_doubles(d, k);
    w[k].setZero(st[k].n);
    yb[k].setZero(st[k].nb);
    yg[k].setZero(st[k].ng);
  }
  init_scratch();
}

template <class Stage>
void RiccatiRecursion::backward(std::vector<Stage>& st, int N) {
  st[N].p = st[N].gt;
  for (int k = N - 1; k >= 0; --k) backward_stage(st[k], st[k + 1], k >= 1);
}

template <class Stage, class W, class Pi>
void RiccatiRecursion::forward(std::vector<Stage>& st, int N, const Eigen::Ref<const Eigen::VectorXd>& dx0,
                               bool homogeneous, W&& w, Pi&& pi, bool with_pi) {
  dx_ = dx0;
  for (int k = 0; k < N; ++k) forward_stage(st[k], st[k + 1], homogeneous, w(k), with_pi ? &pi(k) : nullptr);
  w(N) = dx_;
}

}  // namespace liftmpc::qp_detail
