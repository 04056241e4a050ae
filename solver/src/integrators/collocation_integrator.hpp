// Private: the workspace and the building blocks shared by the five schemes.
//
// Notation (seed paper, Section 2.3, with h = Ts / Ns the length of one
// integration step): for step j (0-based here) and stage r,
//   k_r = xdot at the stage, Z_r = z at the stage,
//   x_r = x^{j-1} + h sum_s a_rs k_s,          (stage state)
//   g^j_r = f(k_r, x_r, Z_r, u, p) = 0,        (eq. 5)
//   x^j = x^{j-1} + h sum_r b_r k_r,           (eq. 6), phi = x^{Ns}.
// K of one step is [k_1; Z_1; ...; k_S; Z_S] (S nk values).
//
// The model Jacobian of stage r is stored re-ordered as [H_r | Fx_r | Fu_r]
// with H_r = [df/dxdot, df/dz] (nk x nk), Fx_r = df/dx (nk x nx) and
// Fu_r = df/du (nk x nu), so that dg^j/dK^j has the blocks
//   (r, s) = delta_rs H_r + h a_rs [Fx_r, 0]          (eq. 14)
// and the coupling of step j to the earlier steps is Fx_r dx^{j-1}.
#pragma once

#include <Eigen/Dense>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <memory>
#include <vector>

#include "liftmpc/collocation.hpp"
#include "liftmpc/integrator.hpp"

namespace liftmpc::detail {

/// True if the LU factors have no (numerically) zero pivot: every |U_ii| is
/// finite and larger than 1e-13 times the largest one. (Not the determinant:
/// for the delta robot it is ~1e-15 even when the matrix is well conditioned.)
template <class LU>
bool pivots_ok(const LU& lu) {
  const auto& m = lu.matrixLU();
  double mx = 0.0, mn = INFINITY;
  for (Eigen::Index i = 0; i < m.rows(); ++i) {
    const double a = std::abs(m(i, i));
    if (!std::isfinite(a)) return false;
    mx = std::max(mx, a);
    mn = std::min(mn, a);
  }
  return m.rows() == 0 || (mx > 0.0 && mn > 1e-13 * mx);
}

/// In-place inverse of the n x n column-major matrix A (leading dimension lda)
/// by Gauss-Jordan elimination with row partial pivoting; piv (n ints) and
/// col (n doubles) are scratch. The pivots are those of LU with partial
/// pivoting (U_kk), tested as in pivots_ok; false (A destroyed) if one is zero.
/// For the small nk x nk matrices of the Simplified / Single Newton schemes
/// this is several times faster than Eigen's PartialPivLU + solve(I) (~1 us
/// vs ~6.5 us for 21 x 21, measured in one run; the triangular solves of
/// dynamic-size Eigen are slow at these sizes), and applying the inverse is one GEMM.
bool gauss_jordan_inverse(int n, double* A, int lda, int* piv, double* col);
/// The same for the complex matrix Ar + i Ai (split storage, both lda).
bool gauss_jordan_inverse_complex(int n, double* Ar, double* Ai, int lda, int* piv,
                                  double* colr, double* coli);

/// No NaN / Inf in v[0..n): the exponent bits of every value are tested with
/// integer operations (a branch-free OR reduction the compiler vectorizes;
/// std::isfinite in a loop stays scalar).
inline bool all_finite(const double* v, int n) {
  std::uint64_t bad = 0;
  for (int i = 0; i < n; ++i) {
    std::uint64_t b;
    std::memcpy(&b, v + i, sizeof b);
    bad |= ~b & 0x7ff0000000000000ULL ? 0 : 1;
  }
  return bad == 0;
}

class CollocationIntegrator : public Integrator {
 public:
  CollocationIntegrator(const Model& model, const IntegratorSettings& s, double Ts,
                        CollocationTableau tab);

 protected:
  using Mat = Eigen::MatrixXd;
  using Vec = Eigen::VectorXd;
  using MapC = Eigen::Map<const Vec>;

  /// Checks sizes of mem and finiteness of x, u, p; p == nullptr means the
  /// model's own parameters (replaced in *p).
  IntegratorResult check_inputs(const double* x, const double* u, const double*& p,
                                const IntervalMemory& mem, bool needs_kw) const;

  /// Residuals (into f_, S nk) and, with_jac, the re-ordered Jacobians of all
  /// stages of one step, at the stage values given by xprev and Kj.
  void eval_stages(const double* xprev, const double* Kj, const double* u, const double* p,
                   bool with_jac);
  /// xs_ = stage state of stage r: xprev + h sum_s a_rs k_s.
  void stage_state(const double* xprev, const double* Kj, int r);
  /// Residual of stage r at (k_r, xs_, Z_r) into f_ and, with_jac, its re-ordered Jacobian.
  void eval_stage(const double* Kj, int r, const double* u, const double* p, bool with_jac);

  // Blocks of the re-ordered stage Jacobian.
  auto H(int r) { return jac_.block(0, r * nc_, nk_, nk_); }
  auto Fx(int r) { return jac_.block(0, r * nc_ + nk_, nk_, nx_); }
  auto Fu(int r) { return jac_.block(0, r * nc_ + nk_ + nx_, nk_, nu_); }

  /// D_ = dg^j/dK^j (eq. 14) from the current stage Jacobians (block-padded).
  void assemble_exact();
  /// The same into D (leading dimension ld) with block row r at row r rb.
  void assemble_exact(double* D, std::ptrdiff_t ld, int rb);
  /// Factorizes D_ (overwritten); false if a pivot is zero. Block LU over the
  /// S x S stage blocks (nk x nk) with Gauss-Jordan inverses (partial pivoting
  /// inside) of the diagonal Schur-complement blocks, all updates as small
  /// register-blocked products (small_kernels.hpp) on the block-padded D_; if a
  /// diagonal block has a zero pivot, the matrix is re-assembled into Dlu_ and
  /// factorized by Eigen's PartialPivLU (pivoting across blocks) instead.
  bool factorize_exact();
  /// x = D^{-1} b for m columns (column-major, leading dimensions ldb / ldx; x may be b).
  void solve_exact(const double* b, int ldb, double* x, int ldx, int m);
  /// Yp_ = D^{-1} Xp_ for m columns in the block-padded layout (ld S nkp, stage block r
  /// at row r nkp; Xp_ is overwritten): no copies in or out.
  void solve_exact_padded(int m);
  /// Block (i, k), i > k, of the block LU's unit lower triangle (padded nkp x nk).
  double* Lblk(int i, int k) {
    return Lp_.data() + (static_cast<std::ptrdiff_t>(i) * S_ + k) * nkp_ * nk_;
  }

  int S_, Ns_, nx_, nz_, nu_, nk_, nw_, n_, nc_;
  int nkp_;  ///< nk rounded up to a multiple of 8: leading dimension of padded blocks
  int mr_;   ///< nkp / 8 (whole vectors per padded column, small_kernels.hpp)
  double h_;
  CollocationTableau tab_;
  Mat hA_;  ///< h A
  Vec hb_;  ///< h b
  std::unique_ptr<ModelWorkspace> ws_;
  Mat jac_raw_;  ///< nk x (2nx + nz + nu), the model's column order
  Mat jac_;      ///< nk x S (nk + nx + nu): [H_r | Fx_r | Fu_r] per stage
  Vec f_;        ///< S nk residuals of the current step
  Vec xs_;       ///< nx stage state
  Mat D_;        ///< S nkp x S nk: dg/dK, block-padded (block row r at row r nkp), then its block LU
  Mat Dlu_;      ///< S nk x S nk: the same unpadded, for the fallback LU only
  Eigen::PartialPivLU<Mat> lu_;  ///< fallback factorization (use_lu_)
  bool use_lu_ = false;
  std::vector<Vec> Dinv_;        ///< inverses of the diagonal blocks (padded nkp x nk)
  Vec Xp_;                       ///< solve_exact's block-padded S nkp x (1 + nw) right-hand side
  Vec Yp_;                       ///< and its solution (same layout)
  Vec Lp_;                       ///< S x S blocks (padded nkp x nk): L_ik of the block LU, i > k
  Vec Fp_;                       ///< Fx_r padded (nkp x nx): the exact step's right-hand side
  std::vector<int> piv_;         ///< Gauss-Jordan scratch
  Vec col_, col2_;               ///< Gauss-Jordan scratch
  Vec xprev_;    ///< x^{j-1}
  Mat Xw_;       ///< nx x nw: d x^{j-1} / dw
  Mat rhs_;      ///< S nk x (1 + nw)
  Mat sol_;      ///< S nk x (1 + nw)
};

/// The four lifted schemes (Algorithm 2): one Newton-type step on the whole
/// system G(w, K) = 0 of all Ns steps per call, by forward substitution over
/// the steps (the exact Jacobian is block lower triangular; the inexact
/// schemes keep its exact off-diagonal coupling Fx_r dx^{j-1} and replace
/// the diagonal blocks by M, eq. 12).
class LiftedIntegrator : public CollocationIntegrator {
 public:
  LiftedIntegrator(const Model& model, const IntegratorSettings& s, double Ts,
                   CollocationTableau tab)
      : CollocationIntegrator(model, s, Ts, std::move(tab)) {
    dx_.setZero(nx_);
    // Seeds of the directional derivatives of (12b): direction 0 is (0, dx^{j-1}, 0, 0),
    // directions 1..nw are (k^w_r, X^w_r, Z^w_r, [0 I]); the u seeds are constant.
    sk_.setZero(nx_, 1 + nw_);
    sxs_.setZero(static_cast<Eigen::Index>(S_) * nx_ * (1 + nw_));
    sz_.setZero(nz_, 1 + nw_);
    su_.setZero(nu_, 1 + nw_);
    for (int i = 0; i < nu_; ++i) su_(i, 1 + nx_ + i) = 1.0;
    df_.setZero(nk_, 1 + nw_);
    // + 8: the stage transformations read whole vectors of 8 from the unpadded rhsb_.
    rhsb_.setZero(n_ * (1 + nw_) + 8);
    solb_.setZero(static_cast<Eigen::Index>(S_) * nkp_ * (1 + nw_));
  }
  IntegratorResult integrate(const double* x, const double* u, const double* p,
                             IntervalMemory& mem, double* phi, double* dphi_dw) final;

 protected:
  /// 64-byte aligned storage of 8 doubles (one lane vector).
  struct alignas(64) Lane8 {
    double v[8];
  };
  using LaneBuf = std::vector<Lane8>;
  static double* lanes(LaneBuf& b) { return reinterpret_cast<double*>(b.data()); }

  /// The lane layout path (small_kernels.hpp, "Lane layout"), for the inexact calls of
  /// a scheme that implements solve_approx_lanes() with a model that implements
  /// Model::residual_directional_lanes: the 1 + nw directions of every stage stay
  /// interleaved (8 per vector) from the seeds through the model's tangent, the
  /// Newton-type solve and the K^w update; mem.Kw (column-major, the public layout)
  /// is transposed in once at the start and out once at the end. Called by the
  /// scheme's constructor; a no-op if the model has no lane layout.
  void enable_lanes();
  bool lanes_ = false;
  int C_ = 0;                ///< chunks of 8 directions: ceil((1 + nw) / 8)
  std::ptrdiff_t bl_ = 0;    ///< doubles per stage block in lanes: C nk 8
  LaneBuf Kl_;               ///< K^w of every step and stage in lanes (lane 0 = 0, lane d = column d - 1)
  LaneBuf Xl_;               ///< [dx^{j-1} | X^w_{j-1}] in lanes (nx rows)
  LaneBuf sl_;               ///< the seeds of one stage, [xdot | x | z | u] per chunk (u constant)
  LaneBuf rl_, soll_;        ///< S stage blocks: right-hand side (12b) and the solution
  /// soll_ = M^{-1} rl_ in lanes (every stage block; the scheme's own scratch).
  virtual void solve_approx_lanes() {}
  IntegratorResult integrate_lanes(const double* x, const double* u, const double* p, IntervalMemory& mem,
                                   double* phi, double* dphi_dw);

  using StageMap = Eigen::Map<Mat, 0, Eigen::OuterStride<>>;
  /// false: right-hand side and solution in rhs_ / sol_ (S nk x (1 + nw), as
  /// the exact LU needs). true (set in the constructor of the Simplified and
  /// Single schemes): stage-blocked buffers, rhsb_ holding S contiguous
  /// nk x (1 + nw) matrices (as the model writes them) and solb_ S contiguous
  /// padded nkp x (1 + nw) matrices (the small kernels' layout), so that the
  /// stage transformations (T (x) I) are one pass each. The first (exact) call
  /// always uses rhs_ / sol_.
  bool blocked_ = false;
  Vec rhsb_, solb_;
  StageMap rhs_stage(bool blocked, int r) {
    return blocked ? StageMap(rhsb_.data() + r * nk_ * (1 + nw_), nk_, 1 + nw_, Eigen::OuterStride<>(nk_))
                   : StageMap(rhs_.data() + r * nk_, nk_, 1 + nw_, Eigen::OuterStride<>(n_));
  }
  StageMap sol_stage(bool blocked, int r) {
    return blocked ? StageMap(solb_.data() + r * nkp_ * (1 + nw_), nk_, 1 + nw_, Eigen::OuterStride<>(nkp_))
                   : StageMap(sol_.data() + r * nk_, nk_, 1 + nw_, Eigen::OuterStride<>(n_));
  }

  /// true: eq. (9) (EXACT_LIFTED); false: eq. (12) with factorize_approx/solve_approx.
  virtual bool exact_scheme() const { return false; }
  /// Factorizes the scheme's M from the stage Jacobians of step 1 (in jac_).
  virtual bool factorize_approx() { return false; }
  /// sol_ = M^{-1} rhs_ (all 1 + nw columns).
  virtual void solve_approx() {}
  /// Stages of step 1 whose full Jacobian factorize_approx() needs (the first ones):
  /// INEXACT_REUSE all S, Simplified / Single Newton only stage 1. The inexact
  /// right-hand sides (12b) never need Jacobians (directional derivatives).
  virtual int jacobian_stages_step1() const { return S_; }

 private:
  Vec dx_;  ///< x^{j-1}(K~) - x^{j-1}(K bar)
  Mat sk_, sz_, su_;  ///< seeds (xdot, z, u) x (1 + nw) of residual_directional
  Vec sxs_;           ///< the x seeds, nx x (1 + nw) per stage (S blocks)
  Mat df_;                 ///< nk x (1 + nw) directional derivatives (non-blocked layout)
};

// The factory of each scheme of the table (liftmpc/schemes.hpp), defined in its
// own file: make_<factory>(model, settings, Ts, tableau, error) returns null and
// sets *error when the scheme cannot be built for these settings.
#define LIFTMPC_SCHEME_FACTORY(e, value, name, factory, ...)                                     \
  std::unique_ptr<Integrator> make_##factory(const Model&, const IntegratorSettings&, double, \
                                             CollocationTableau, std::string* error);
LIFTMPC_INTEGRATOR_SCHEMES(LIFTMPC_SCHEME_FACTORY)
#undef LIFTMPC_SCHEME_FACTORY

}  // namespace liftmpc::detail
