// Private to liftmpc_qp: data shared by the two QP methods and their workspaces.
// Every Eigen object here is sized in the constructors; the solve paths use
// only noalias products, in-place solves and block views (no allocation).
#pragma once

#include <Eigen/Core>
#include <cmath>
#include <cstdio>
#include <vector>

#include "liftmpc/limits.hpp"
#include "liftmpc/qp.hpp"

namespace liftmpc::qp_detail {

/// A side of a constraint at or beyond kNoBound (or infinite) is absent.
inline bool has_lower(double lb) { return lb > -kNoBound; }
inline bool has_upper(double ub) { return ub < kNoBound; }

/// Problem data that depends only on H and A (the preparation phase).
struct QpData {
  int n = 0, m = 0;
  Eigen::MatrixXd H;   ///< n x n, symmetric (lower triangle used for the factorization)
  Eigen::MatrixXd L;   ///< Cholesky factor, H = L L' (lower)
  Eigen::MatrixXd J0;  ///< L^{-T} (upper triangular): J0 J0' = H^{-1}
  Eigen::MatrixXd A;   ///< m x n
  Eigen::MatrixXd At;  ///< n x m, A' (column k = row k of A, contiguous)
  Eigen::VectorXd anorm;  ///< 2-norms of the rows of A
  Eigen::VectorXd rdiag;  ///< n: 1 / L_kk (scratch of J0's substitution)
  bool hessian_ok = false;
  bool constraints_ok = false;

  void resize(int n_, int m_) {
    n = n_;
    m = m_;
    H.setZero(n, n);
    L.setZero(n, n);
    J0.setZero(n, n);
    A.setZero(m, n);
    At.setZero(n, m);
    anorm.setZero(m);
    rdiag.setZero(n);
  }
};

/// In-place right-looking Cholesky of the lower triangle of K (column axpys,
/// vectorized by Eigen). Returns false if a pivot is not positive (relative to
/// the largest diagonal entry) or not finite. Upper triangle left untouched.
inline bool cholesky_in_place(Eigen::Ref<Eigen::MatrixXd> K, double rel_pivot_tol = 1e-15) {
  const Eigen::Index n = K.rows();
  double dmax = 0;
  for (Eigen::Index j = 0; j < n; ++j) dmax = std::max(dmax, std::abs(K(j, j)));
  const double tol = rel_pivot_tol * dmax;
  for (Eigen::Index j = 0; j < n; ++j) {
    const double d = K(j, j);
    if (!(d > tol) || !std::isfinite(d)) return false;
    const double l = std::sqrt(d);
    K(j, j) = l;
    const Eigen::Index t = n - j - 1;
    if (t == 0) break;
    K.col(j).tail(t) /= l;
    for (Eigen::Index k = j + 1; k < n; ++k) {
      K.col(k).tail(n - k).noalias() -= K(k, j) * K.col(j).tail(n - k);
    }
  }
  return true;
}

/// Bounds passed to solve(), checked and classified.
struct QpBounds {
  const double* g;
  const double* lb;
  const double* ub;
  const double* lbA;
  const double* ubA;
  /// lower / upper side of constraint k in [0, n+m) (bounds first, then rows of A)
  double lo(int k, int n) const { return k < n ? lb[k] : lbA[k - n]; }
  double up(int k, int n) const { return k < n ? ub[k] : ubA[k - n]; }
};

/// qp_kkt_residual() with caller-provided scratch wn (n), wm (m): allocation free (dense_qp.cpp).
double kkt_residual_ws(const Eigen::Ref<const Eigen::MatrixXd>& H, const Eigen::Ref<const Eigen::VectorXd>& g,
                       const Eigen::Ref<const Eigen::MatrixXd>& A, const Eigen::Ref<const Eigen::VectorXd>& lb,
                       const Eigen::Ref<const Eigen::VectorXd>& ub, const Eigen::Ref<const Eigen::VectorXd>& lbA,
                       const Eigen::Ref<const Eigen::VectorXd>& ubA, const Eigen::Ref<const Eigen::VectorXd>& z,
                       const Eigen::Ref<const Eigen::VectorXd>& y_b, const Eigen::Ref<const Eigen::VectorXd>& y_A,
                       Eigen::VectorXd& wn, Eigen::VectorXd& wm);

/// Goldfarb-Idnani dual active-set method (active_set.cpp).
class ActiveSetSolver {
 public:
  void resize(int n, int m);
  QpStatus solve(const QpData& data, const QpBounds& b, const QpOptions& opt, Eigen::VectorXd& z,
                 Eigen::VectorXd& yb, Eigen::VectorXd& yA, QpInfo& info);
  /// Preparation for a warm start: factorize the previous solve's final active
  /// set with the current H and A (so that solve() starts from it).
  void prepare_warm(const QpData& data);
  void invalidate_warm() { warm_prepared_ = false; }
  void forget_warm() {
    warm_prepared_ = false;
    warm_q_ = 0;
  }

 private:
  int n_ = 0, m_ = 0;
  // Factorization: J' N = [R; 0] for the active normals N (q columns), J J' = H^{-1}.
  Eigen::MatrixXd J_, R_;
  Eigen::VectorXd d_, zstep_, r_, u_, Az_, tmp_, tmp2_;
  std::vector<int> act_;    ///< constraint index (0..n+m) of active entry j
  std::vector<int> sgn_;    ///< +1: lower side (a'z >= lb), -1: upper side (a'z <= ub)
  std::vector<char> iseq_;  ///< equality (never dropped, multiplier free)
  std::vector<char> state_; ///< per constraint: 0 free, 1 active, 2 skipped (redundant equality)
  int q_ = 0;
  // Warm start: the active set of the last solve and whether J_/R_ hold its factorization.
  std::vector<int> warm_act_, warm_sgn_;
  int warm_q_ = 0;
  bool warm_prepared_ = false;

  void reset_factor(const QpData& data);
  void compute_d(const QpData& data, int k, int sign);          ///< d = J' n_p
  void compute_step();                                        ///< zstep = J2 d2, r = R^{-1} d1
  bool add_active(int k, int sign, bool eq);                  ///< uses d_; false if dependent
  void drop_active(int j);
  double normal_dot(const QpData& data, int k, const Eigen::VectorXd& v) const;
  void polish(const QpData& data, const QpBounds& b, Eigen::VectorXd& z);  ///< z, u from the factorization
  double bvalue(const QpBounds& b, int j) const {
    const int k = act_[j];
    return sgn_[j] > 0 ? b.lo(k, n_) : -b.up(k, n_);
  }
};

/// Mehrotra predictor-corrector interior point method (interior_point.cpp).
class InteriorPointSolver {
 public:
  void resize(int n, int m);
  QpStatus solve(const QpData& data, const QpBounds& b, const QpOptions& opt, Eigen::VectorXd& z,
                 Eigen::VectorXd& yb, Eigen::VectorXd& yA, QpInfo& info);

 private:
  int n_ = 0, m_ = 0;
  int p_ = 0, ne_ = 0;  // inequality sides / equality rows of the current problem
  std::vector<int> ik_, isg_;  // inequality i: constraint index, sign (+1 lower, -1 upper)
  std::vector<int> ek_;        // equality e: constraint index
  Eigen::VectorXd ib_, s_, lam_, ds_, dlam_, ds_aff_, dlam_aff_, rp_, rc_, v_;
  Eigen::VectorXd eb_, nu_, dnu_, re_;
  Eigen::VectorXd rd_, rhs_, dz_, Gz_, Az_, drow_, wrow_, tmpn_, tmpe_;
  Eigen::MatrixXd K_, E_, M_, S_;
  // Polishing (active set guessed from the interior point: lam_i > s_i).
  Eigen::MatrixXd P_;  ///< rows c_k' J0 of the guessed active set
  Eigen::VectorXd zbest_, lambest_, nubest_, sbest_, pz_, pyb_, pyA_, py_, pw_, pwm_;
  std::vector<int> pk_;

  /// Equality-constrained solve on the active set guessed from (s, lam); writes
  /// z, yb, yA and returns true if the result is primal and dual feasible with a
  /// KKT residual <= tol.
  bool polish(const QpData& data, const QpBounds& b, Eigen::VectorXd& z, Eigen::VectorXd& yb,
              Eigen::VectorXd& yA, double tol);

  void apply_Gt(const QpData& data, const Eigen::VectorXd& v, Eigen::VectorXd& out);  ///< out -= G' v
  void compute_G(const QpData& data, const Eigen::VectorXd& x, Eigen::VectorXd& out);   ///< out = G x (no -b)
  bool factorize(const QpData& data);
  void solve_newton(const QpData& data);  ///< from rd_, rp_, re_, rc_ -> dz_, ds_, dlam_, dnu_
};

}  // namespace liftmpc::qp_detail
