// Delta robot (seed paper Section 6.1) as an implicit index-1 DAE, exactly as
// specified in the project's delta-robot model spec (which corrects the paper's
// two sign slips; see docs/models.md).
//
// x = [theta (3), p (3), thetadot (3), pdot (3), T (3), I (3)]   nx = 18
// z = constraint forces (3), u = torque rates (3)
// parameters: l, l_arm, m, J, g (PHYSICAL), p_ref_x, p_ref_y, p_ref_z (ONLINE)
//
// Residual rows (21):
//   f[0:6]   = qdot - v
//   f[6:9]   = (J thetaddot + G_theta z - T) / J        (Lagrange rows divided by J)
//   f[9:12]  = (m pddot + G_p z - [0,0,-m g]) / m       (Lagrange rows divided by m)
//   f[12:15] = G^T vddot + h(q, v)                       (c'' = 0)
//   f[15:18] = Tdot - u
//   f[18:21] = Idot - (p - p_ref)
// The division of the six Lagrange rows is a row scaling: the same DAE, with the
// same solution (in particular the same z), but a better-scaled Newton matrix
// (spec, "Scaling").
#pragma once

#include <array>
#include <cmath>
#include <span>
#include <string>
#include <vector>

#include "liftmpc/model.hpp"

namespace liftmpc {

namespace delta_robot_detail {
// alpha_k = 0, 2 pi/3, 4 pi/3 (spec, "Symbols"): cosines and sines.
inline constexpr double kCosAlpha[3] = {1.0, -0.5, -0.5};
inline constexpr double kSinAlpha[3] = {0.0, 0.86602540378443864676, -0.86602540378443864676};
}  // namespace delta_robot_detail

struct DeltaRobot {
  enum Param { L = 0, L_ARM, MASS, INERTIA, GRAVITY, PREF_X, PREF_Y, PREF_Z, NP };
  static constexpr int kNx = 18, kNz = 3, kNu = 3;

  static ModelInfo make_info(const double* p = nullptr);
  explicit DeltaRobot(const double* /*p*/ = nullptr) {}

  /// Per arm k: R_k a_k (ra), R_k a_k' (rap), d = p - R a, dd = pdot - R a' thetadot_k,
  /// gth = dc_k/dtheta_k = -2 d^T R a', dra = d^T R a and h_k (residual's c'' terms).
  template <class T>
  struct Arm {
    T ra[3], rap[3], d[3], dd[3], gth, dra, h;
  };

  /// f and the arms' intermediate values (shared by residual and residual_tangent).
  template <class T, class P>
  static void values(const T* xd, const T* x, const T* z, const T* u, const P* p, T* f,
                     Arm<T>* arm) {
    using std::cos;
    using std::sin;
    using namespace delta_robot_detail;
    const P& l_arm = p[L_ARM];
    const P& m = p[MASS];
    const P& J = p[INERTIA];
    const P& g = p[GRAVITY];
    const T* th = x;
    const T* pos = x + 3;
    const T* thd = x + 6;
    const T* pd = x + 9;
    const T* tq = x + 12;
    const T* thdd = xd + 6;
    const T* pdd = xd + 9;
    // kinematics
    for (int i = 0; i < 6; ++i) f[i] = xd[i] - x[6 + i];
    // Position Lagrange rows accumulate G_p z; angle rows are per arm.
    T gpz[3] = {T(0.0), T(0.0), T(0.0)};
    for (int k = 0; k < 3; ++k) {
      Arm<T>& a = arm[k];
      const T ct = cos(th[k]), st = sin(th[k]);
      a.ra[0] = l_arm * (kCosAlpha[k] * ct), a.ra[1] = l_arm * (kSinAlpha[k] * ct), a.ra[2] = l_arm * st;
      a.rap[0] = l_arm * (-kCosAlpha[k] * st), a.rap[1] = l_arm * (-kSinAlpha[k] * st), a.rap[2] = l_arm * ct;
      for (int i = 0; i < 3; ++i) a.d[i] = pos[i] - a.ra[i], a.dd[i] = pd[i] - a.rap[i] * thd[k];
      a.gth = -2.0 * (a.d[0] * a.rap[0] + a.d[1] * a.rap[1] + a.d[2] * a.rap[2]);
      a.dra = a.d[0] * a.ra[0] + a.d[1] * a.ra[1] + a.d[2] * a.ra[2];
      // G_k^T qddot + h_k
      a.h = 2.0 * (a.dd[0] * a.dd[0] + a.dd[1] * a.dd[1] + a.dd[2] * a.dd[2]) + 2.0 * thd[k] * thd[k] * a.dra;
      f[12 + k] = a.gth * thdd[k] + 2.0 * (a.d[0] * pdd[0] + a.d[1] * pdd[1] + a.d[2] * pdd[2]) + a.h;
      f[6 + k] = thdd[k] + (a.gth * z[k] - tq[k]) / J;
      for (int i = 0; i < 3; ++i) gpz[i] += 2.0 * a.d[i] * z[k];
    }
    f[9] = pdd[0] + gpz[0] / m;
    f[10] = pdd[1] + gpz[1] / m;
    f[11] = pdd[2] + gpz[2] / m + g;
    for (int i = 0; i < 3; ++i) f[15 + i] = xd[12 + i] - u[i];
    for (int i = 0; i < 3; ++i) f[18 + i] = xd[15 + i] - (pos[i] - p[PREF_X + i]);
  }

  template <class T, class P>
  void residual(const T* xd, const T* x, const T* z, const T* u, const P* p, T* f) const {
    Arm<T> arm[3];
    values(xd, x, z, u, p, f, arm);
  }

  /// Forward directional derivatives, hand-written (the tangent of residual()):
  /// f = residual(xd, x, z, u, p) and, for nchunk groups of directions, df_c =
  /// f_xdot dxd + f_x dx + f_z dz + f_u du. V is a vector of W doubles (one
  /// direction per lane, e.g. 8 with AVX-512); seeds + c ld holds chunk c's seeds
  /// in the order [dxd (nx) | dx (nx) | dz (nz) | du (nu)], df + c ldf its nk results.
  /// The value part (sin/cos, kinematics) is computed once for all chunks, which is
  /// what makes it cheaper than ceres::Jet passes (ModelAdapter uses it when present:
  /// residual_directional and residual_jacobian). f is computed by residual()'s own
  /// formulas; df equals the Jet derivatives up to rounding (tests/models/test_jacobians.cpp).
  template <class V>
  void residual_tangent(const double* xd, const double* x, const double* z, const double* u,
                        const double* p, int nchunk, const V* seeds, int ld, double* f, V* df,
                        int ldf) const {
    Arm<double> arm[3];
    values(xd, x, z, u, p, f, arm);
    const double* thd = x + 6;
    const double* thdd = xd + 6;
    const double* pdd = xd + 9;
    const double inv_J = 1.0 / p[INERTIA], inv_m = 1.0 / p[MASS];
    for (int c = 0; c < nchunk; ++c) {
      const V* Dxd = seeds + static_cast<std::ptrdiff_t>(c) * ld;
      const V* Dx = Dxd + kNx;
      const V* Dz = Dx + kNx;
      const V* Du = Dz + kNz;
      V* Df = df + static_cast<std::ptrdiff_t>(c) * ldf;
      const V* Dpos = Dx + 3;
      const V* Dpd = Dx + 9;
      const V* Dpdd = Dxd + 9;
      for (int i = 0; i < 6; ++i) Df[i] = Dxd[i] - Dx[6 + i];
      V Dgpz[3] = {Dpdd[0], Dpdd[1], Dpdd[2]};
      for (int k = 0; k < 3; ++k) {
        const Arm<double>& a = arm[k];
        const V Dth = Dx[k], Dthd = Dx[6 + k], Dthdd = Dxd[6 + k];
        V Dd[3], Ddd[3];
        for (int i = 0; i < 3; ++i) {
          Dd[i] = Dpos[i] - a.rap[i] * Dth;                                  // d(pos - R a)
          Ddd[i] = Dpd[i] + (a.ra[i] * thd[k]) * Dth - a.rap[i] * Dthd;    // d(pd - R a' thd)
        }
        // d gth = -2 (Dd . rap + d . D rap), D rap = -ra Dth
        const V Dgth = -2.0 * (Dd[0] * a.rap[0] + Dd[1] * a.rap[1] + Dd[2] * a.rap[2]) +
                       (2.0 * a.dra) * Dth;
        // d h = 4 dd . Ddd + 4 thd (d . ra) Dthd + 2 thd^2 (Dd . ra + (d . rap) Dth)
        const V Dh = 4.0 * (a.dd[0] * Ddd[0] + a.dd[1] * Ddd[1] + a.dd[2] * Ddd[2]) +
                     (4.0 * thd[k] * a.dra) * Dthd +
                     (2.0 * thd[k] * thd[k]) *
                         (Dd[0] * a.ra[0] + Dd[1] * a.ra[1] + Dd[2] * a.ra[2] + (-0.5 * a.gth) * Dth);
        Df[12 + k] = Dgth * thdd[k] + a.gth * Dthdd +
                     2.0 * (Dd[0] * pdd[0] + Dd[1] * pdd[1] + Dd[2] * pdd[2] +
                            a.d[0] * Dpdd[0] + a.d[1] * Dpdd[1] + a.d[2] * Dpdd[2]) +
                     Dh;
        Df[6 + k] = Dthdd + (Dgth * z[k] + a.gth * Dz[k] - Dx[12 + k]) * inv_J;
        for (int i = 0; i < 3; ++i) Dgpz[i] += (2.0 * inv_m) * (Dd[i] * z[k] + a.d[i] * Dz[k]);
      }
      for (int i = 0; i < 3; ++i) Df[9 + i] = Dgpz[i];
      for (int i = 0; i < 3; ++i) Df[15 + i] = Dxd[12 + i] - Du[i];
      for (int i = 0; i < 3; ++i) Df[18 + i] = Dxd[15 + i] - Dpos[i];
    }
  }

  /// y = [theta1..3, px, py, pz, c1..c3] (x only).
  template <class T, class P>
  void outputs(const T* x, const T* /*u*/, const P* p, T* y) const {
    using std::cos;
    using std::sin;
    using namespace delta_robot_detail;
    for (int i = 0; i < 6; ++i) y[i] = x[i];
    const P& l = p[L];
    const P& l_arm = p[L_ARM];
    for (int k = 0; k < 3; ++k) {
      const T ct = cos(x[k]), st = sin(x[k]);
      const T d0 = x[3] - l_arm * (kCosAlpha[k] * ct);
      const T d1 = x[4] - l_arm * (kSinAlpha[k] * ct);
      const T d2 = x[5] - l_arm * st;
      y[6 + k] = d0 * d0 + d1 * d1 + d2 * d2 - l * l;
    }
  }
};

/// Constraint values c_k(q) = |p - e_k(theta_k)|^2 - l^2 for q = x[0:6].
std::array<double, 3> delta_robot_constraints(const double* x, std::span<const double> params);

/// Inverse kinematics: theta (3) such that c(theta, p) = 0, per arm in closed form,
/// the branch nearest to theta = 0 (elbows out). params: the model's parameter
/// vector (>= 5 values: l, l_arm, m, J, g) or empty for the defaults.
/// Returns false (and sets *error naming the arm) if p is out of reach or not finite.
bool delta_robot_ik(const std::array<double, 3>& p, std::span<const double> params,
                    std::array<double, 3>& theta, std::string* error = nullptr);

/// Equilibrium torque at the central pose theta = 0: T_eq = m g l_arm / 3 (spec, "Check values").
double delta_robot_T_eq(std::span<const double> params = {});

/// Static holding state at q = (theta, p): torques T (3) and constraint forces z (3) with
/// which x (v = 0) is an equilibrium (xdot = 0). Returns false if G(q) is singular.
bool delta_robot_static_forces(const std::array<double, 3>& theta, const std::array<double, 3>& p,
                               std::span<const double> params, std::array<double, 3>& torque,
                               std::array<double, 3>& z, std::string* error = nullptr);

/// Consistent algebraic state for any x: solves the 9 x 9 system
/// [M G; G^T 0] [vdot; z] = [F; -h] for (vdot, z). Returns false if singular.
bool delta_robot_consistent_z(const double* x, std::span<const double> params,
                              std::array<double, 3>& z, std::array<double, 6>* vdot = nullptr,
                              std::string* error = nullptr);

/// Consistent state at rest at nacelle position p: theta = IK(p), v = 0, I = 0 and
/// T = T_eq (default), or T = the static holding torque of that pose when
/// `holding_torque` (then x is an exact equilibrium, also away from theta = 0).
/// x gets 18 values and z (optional) the consistent constraint forces.
bool delta_robot_consistent_state(const std::array<double, 3>& p, std::span<const double> params,
                                  std::vector<double>& x, std::array<double, 3>* z = nullptr,
                                  bool holding_torque = false, std::string* error = nullptr);

}  // namespace liftmpc
