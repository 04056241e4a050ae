// Pendulum in Cartesian coordinates: a small index-1 DAE for fast tests.
//
// x = [px, py, vx, vy] (y up, pivot at the origin), z = [lambda], u = [horizontal force F].
// parameters: m, L, g (PHYSICAL).
// The constraint px^2 + py^2 = L^2 is differentiated twice, so the DAE is index 1
// with respect to (xdot, z):
//   f0 = pxdot - vx
//   f1 = pydot - vy
//   f2 = m vxdot + 2 px lambda - F
//   f3 = m vydot + 2 py lambda + m g
//   f4 = px vxdot + py vydot + vx^2 + vy^2        (c''/2 = 0)
// Outputs: "px", "py" (x only) and "F" (= u, uses u).
#pragma once

#include <array>
#include <span>
#include <string>

#include "liftmpc/model.hpp"

namespace liftmpc {

struct Pendulum {
  enum Param { MASS = 0, LENGTH, GRAVITY, NP };
  static constexpr int kNx = 4, kNz = 1, kNu = 1;

  static ModelInfo make_info(const double* p = nullptr);
  explicit Pendulum(const double* /*p*/ = nullptr) {}

  template <class T, class P>
  void residual(const T* xd, const T* x, const T* z, const T* u, const P* p, T* f) const {
    const P& m = p[MASS];
    const P& g = p[GRAVITY];
    f[0] = xd[0] - x[2];
    f[1] = xd[1] - x[3];
    f[2] = m * xd[2] + 2.0 * x[0] * z[0] - u[0];
    f[3] = m * xd[3] + 2.0 * x[1] * z[0] + m * g;
    f[4] = x[0] * xd[2] + x[1] * xd[3] + x[2] * x[2] + x[3] * x[3];
  }

  template <class T, class P>
  void outputs(const T* x, const T* u, const P* /*p*/, T* y) const {
    y[0] = x[0];
    y[1] = x[1];
    y[2] = u[0];
  }
};

/// Consistent state for angle `angle` from the downward vertical (rad), angular
/// velocity `omega` (rad/s) and force u: p = L (sin a, -cos a), v = omega L (cos a, sin a),
/// and z = lambda solving f = 0 for (xdot, z). params: 3 values or empty (defaults).
/// Returns false (with *error) for bad parameters.
bool pendulum_consistent_state(double angle, double omega, double u,
                               std::span<const double> params, std::array<double, 4>& x,
                               double& z, std::string* error = nullptr);

}  // namespace liftmpc
