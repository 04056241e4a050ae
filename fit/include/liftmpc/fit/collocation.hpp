// Offline Gauss-Legendre collocation with forward sensitivities, for liftmpc-fit.
//
// This is deliberately independent of the online integrators in solver/: it
// solves every collocation step to convergence by full Newton's method on
// doubles and then propagates derivatives with the implicit function theorem,
//
//   G(K, x, u, p) = 0   =>   dK = -(dG/dK)^{-1} (G_x dx + G_u du + G_p dp),
//
// with the model's Jacobians computed by ceres::Jet (T = P = Jet, so parameter
// derivatives are included). Derivatives are propagated along "seed"
// directions: the caller gives dx0/dtheta, du/dtheta and dp/dtheta for nd
// directions theta, and gets d x(t) / dtheta back. The verification tool uses
// nd = nx + nu with identity seeds (dphi/d(x, u)); the fit uses the segment
// start unknowns and the estimated parameters.
//
// Thread safety: an Integrator object holds its scratch memory; use one per
// thread. Setup allocates; integrate() does not (after the first call with a
// given nd).
#pragma once

#include <ceres/jet.h>

#include <Eigen/Core>
#include <Eigen/LU>
#include <algorithm>
#include <cmath>
#include <string>
#include <vector>

namespace liftmpc::fit {

/// Butcher tableau of the S-stage Gauss-Legendre method on [0, 1].
struct GaussLegendreTableau {
  int S = 0;
  Eigen::VectorXd c, b;
  Eigen::MatrixXd A;
};

/// Nodes: eigenvalues of the Legendre Jacobi matrix (Golub-Welsch), shifted to
/// [0, 1]; A and b from the collocation conditions sum_j A_ij c_j^q = c_i^(q+1)/(q+1),
/// sum_j b_j c_j^q = 1/(q+1), q = 0..S-1. False and *error for S outside 1..8.
bool gauss_legendre_tableau(int S, GaussLegendreTableau* out, std::string* error);

/// The functor interface of liftmpc models (see models/include/liftmpc/model.hpp):
/// Either F::residual<T, P>(xdot, x, z, u, p, f) (Jacobians by ceres::Jet), or
/// F::residual_jacobian_full(xdot, x, z, u, p, f, jac) giving f and its exact
/// Jacobian over [xdot | x | z | u | p], nk x (2 nx + nz + nu + np), column-major.
template <class F>
class SensitivityIntegrator {
 public:
  static constexpr int kStride = 8;
  using Jet = ceres::Jet<double, kStride>;
  static constexpr bool kHasFullJacobian = requires(const F& f, const double* c, double* o) {
    f.residual_jacobian_full(c, c, c, c, c, o, o);
  };

  /// steps: integration steps per integrate() call (each of length dt / steps).
  SensitivityIntegrator(const F& f, int nx, int nz, int nu, int np, const GaussLegendreTableau& tab,
                        int steps)
      : f_(f), nx_(nx), nz_(nz), nu_(nu), np_(np), nk_(nx + nz), S_(tab.S), steps_(steps), tab_(tab) {
    const int n = S_ * nk_;
    K_ = Eigen::VectorXd::Zero(n);
    G_.resize(n);
    dK_.resize(n);
    M_.resize(n, n);
    lu_ = Eigen::PartialPivLU<Eigen::MatrixXd>(n);
    nin_ = 2 * nx_ + nz_ + nu_ + np_;
    jin_.resize(nin_);
    jout_.resize(nk_);
    Jf_.resize(S_, Eigen::MatrixXd(nk_, nin_));
    xs_.resize(nx_);
    xr_.resize(nx_);
  }

  int nx() const { return nx_; }
  int nz() const { return nz_; }
  /// Algebraic states at the last stage of the last step (after integrate()).
  Eigen::VectorXd last_z() const { return K_.segment((S_ - 1) * nk_ + nx_, nz_); }
  /// Newton settings: stop when |dK|_inf <= tol * (1 + |K|_inf).
  void set_newton(double tol, int max_iterations) { tol_ = tol; max_it_ = max_iterations; }
  /// Forget the warm start (next step starts from K = 0, i.e. xdot = 0, z = 0).
  void reset_guess() { K_.setZero(); }

  /// Integrates x over dt with constant u and p. If Sx != nullptr, the seeds are
  /// Sx (nx x nd, dx/dtheta, updated in place to d x(t+dt)/dtheta), Su (nu x nd or
  /// nullptr = 0) and Sp (np x nd or nullptr = 0). Returns false with *error on a
  /// singular Newton matrix, non-convergence or non-finite values.
  bool integrate(const double* x, const double* u, const double* p, double dt, double* x_next,
                 Eigen::MatrixXd* Sx, const Eigen::MatrixXd* Su, const Eigen::MatrixXd* Sp,
                 std::string* error) {
    const double h = dt / steps_;
    xs_ = Eigen::Map<const Eigen::VectorXd>(x, nx_);
    const bool sens = Sx != nullptr;
    const int nd = sens ? static_cast<int>(Sx->cols()) : 0;
    for (int step = 0; step < steps_; ++step) {
      if (!newton(xs_.data(), u, p, h, sens, error)) return false;
      if (sens) {
        // RHS = G_x Sx + G_u Su + G_p Sp, stage by stage.
        R_.resize(S_ * nk_, nd);
        for (int r = 0; r < S_; ++r) {
          const Eigen::MatrixXd& J = Jf_[r];
          auto blk = R_.middleRows(r * nk_, nk_);
          blk.noalias() = J.middleCols(nx_, nx_) * (*Sx);
          if (Su) blk.noalias() += J.middleCols(2 * nx_ + nz_, nu_) * (*Su);
          if (Sp) blk.noalias() += J.middleCols(2 * nx_ + nz_ + nu_, np_) * (*Sp);
        }
        R_ = lu_.solve(R_);  // = -dK/dtheta
        for (int r = 0; r < S_; ++r) Sx->noalias() -= (h * tab_.b(r)) * R_.middleRows(r * nk_, nx_);
      }
      for (int r = 0; r < S_; ++r) xs_ += (h * tab_.b(r)) * K_.segment(r * nk_, nx_);
    }
    if (!xs_.allFinite() || (sens && !Sx->allFinite())) {
      if (error) *error = "integrator: non-finite result";
      return false;
    }
    Eigen::Map<Eigen::VectorXd>(x_next, nx_) = xs_;
    return true;
  }

 private:
  // Stage state x_r = xs + h sum_j A_rj k_j.
  void stage_state(const double* xs, double h, int r) {
    xr_ = Eigen::Map<const Eigen::VectorXd>(xs, nx_);
    for (int j = 0; j < S_; ++j) xr_ += (h * tab_.A(r, j)) * K_.segment(j * nk_, nx_);
  }

  // Residual of stage r and its Jacobian w.r.t. the first ncols inputs
  // [xdot | x | z | u | p] into Jf_[r] (columns beyond ncols untouched).
  void eval_stage(int r, const double* u, const double* p, int ncols) {
    const double* kr = K_.data() + r * nk_;
    if constexpr (kHasFullJacobian) {
      // A runtime model with exact full Jacobians (e.g. an ExpressionModel): all columns at once.
      (void)ncols;
      f_.residual_jacobian_full(kr, xr_.data(), kr + nx_, u, p, G_.data() + r * nk_, Jf_[r].data());
    } else {
      Jet* in = jin_.data();
      for (int i = 0; i < nx_; ++i) in[i] = Jet(kr[i]);
      for (int i = 0; i < nx_; ++i) in[nx_ + i] = Jet(xr_[i]);
      for (int i = 0; i < nz_; ++i) in[2 * nx_ + i] = Jet(kr[nx_ + i]);
      for (int i = 0; i < nu_; ++i) in[2 * nx_ + nz_ + i] = Jet(u[i]);
      for (int i = 0; i < np_; ++i) in[2 * nx_ + nz_ + nu_ + i] = Jet(p[i]);
      Eigen::MatrixXd& J = Jf_[r];
      for (int c0 = 0; c0 < ncols; c0 += kStride) {
        const int cn = std::min(kStride, ncols - c0);
        for (int j = 0; j < cn; ++j) in[c0 + j].v[j] = 1.0;
        f_.residual(in, in + nx_, in + 2 * nx_, in + 2 * nx_ + nz_, in + 2 * nx_ + nz_ + nu_, jout_.data());
        for (int j = 0; j < cn; ++j) {
          in[c0 + j].v[j] = 0.0;
          for (int i = 0; i < nk_; ++i) J(i, c0 + j) = jout_[i].v[j];
        }
      }
      for (int i = 0; i < nk_; ++i) G_[r * nk_ + i] = jout_[i].a;
    }
  }

  // Newton matrix dG/dK from Jf_.
  void assemble() {
    M_.setZero();
    for (int r = 0; r < S_; ++r) {
      const Eigen::MatrixXd& J = Jf_[r];
      for (int j = 0; j < S_; ++j) {
        auto blk = M_.block(r * nk_, j * nk_, nk_, nk_);
        blk.leftCols(nx_) = (h_ * tab_.A(r, j)) * J.middleCols(nx_, nx_);
        if (r == j) {
          blk.leftCols(nx_) += J.leftCols(nx_);
          blk.rightCols(nz_) = J.middleCols(2 * nx_, nz_);
        }
      }
    }
  }

  bool factor(std::string* error) {
    lu_.compute(M_);
    const double rc = lu_.rcond();
    if (!(rc > 1e-15)) {
      if (error) *error = "integrator: singular Newton matrix (rcond " + std::to_string(rc) + ")";
      return false;
    }
    return true;
  }

  bool newton(const double* xs, const double* u, const double* p, double h, bool sens,
              std::string* error) {
    h_ = h;
    const int nnewton = 2 * nx_ + nz_;
    bool converged = false;
    for (int it = 0; it < max_it_; ++it) {
      for (int r = 0; r < S_; ++r) {
        stage_state(xs, h, r);
        eval_stage(r, u, p, nnewton);
      }
      if (!G_.allFinite()) {
        if (error) *error = "integrator: non-finite model residual";
        return false;
      }
      assemble();
      if (!factor(error)) return false;
      dK_ = lu_.solve(G_);
      K_ -= dK_;
      if (dK_.lpNorm<Eigen::Infinity>() <= tol_ * (1.0 + K_.lpNorm<Eigen::Infinity>())) {
        converged = true;
        break;
      }
    }
    if (!converged) {
      if (error) *error = "integrator: Newton did not converge in " + std::to_string(max_it_) + " iterations";
      return false;
    }
    if (sens) {
      // Jacobians (all columns) and the Newton matrix at the converged K.
      for (int r = 0; r < S_; ++r) {
        stage_state(xs, h, r);
        eval_stage(r, u, p, nin_);
      }
      assemble();
      if (!factor(error)) return false;
    }
    return true;
  }

  F f_;
  int nx_, nz_, nu_, np_, nk_, S_, steps_;
  GaussLegendreTableau tab_;
  int nin_ = 0;
  double h_ = 0.0;
  double tol_ = 1e-13;
  int max_it_ = 30;
  Eigen::VectorXd K_, G_, dK_, xs_, xr_;
  Eigen::MatrixXd M_, R_;
  Eigen::PartialPivLU<Eigen::MatrixXd> lu_;
  std::vector<Jet> jin_, jout_;
  std::vector<Eigen::MatrixXd> Jf_;
};

}  // namespace liftmpc::fit
