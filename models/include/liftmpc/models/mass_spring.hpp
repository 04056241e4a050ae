// Mass-spring-damper: a linear time-invariant ODE, for tests with closed-form
// answers (LQR). x = [position, velocity], u = [force], nz = 0.
//   f0 = posdot - vel
//   f1 = m veldot + k pos + c vel - F
// Parameters: m, k, c (PHYSICAL). Outputs: "pos", "vel" (x only).
#pragma once

#include "liftmpc/model.hpp"

namespace liftmpc {

struct MassSpring {
  enum Param { MASS = 0, STIFFNESS, DAMPING, NP };
  static constexpr int kNx = 2, kNz = 0, kNu = 1;

  static ModelInfo make_info(const double* /*p*/ = nullptr) {
    ModelInfo info;
    info.name = "mass_spring";
    info.nx = kNx;
    info.nz = kNz;
    info.nu = kNu;
    info.parameters = {
        {"m", 1.0, ParameterKind::PHYSICAL, "mass [kg]", 1e-8, 1e8},
        {"k", 2.0, ParameterKind::PHYSICAL, "stiffness [N/m]", -1e8, 1e8},
        {"c", 0.5, ParameterKind::PHYSICAL, "damping [N s/m]", -1e8, 1e8},
    };
    info.state_names = {"pos", "vel"};
    info.control_names = {"F"};
    info.output_names = {"pos", "vel"};
    info.output_uses_u = {false, false};
    return info;
  }
  explicit MassSpring(const double* /*p*/ = nullptr) {}

  template <class T, class P>
  void residual(const T* xd, const T* x, const T* /*z*/, const T* u, const P* p, T* f) const {
    f[0] = xd[0] - x[1];
    f[1] = p[MASS] * xd[1] + p[STIFFNESS] * x[0] + p[DAMPING] * x[1] - u[0];
  }

  template <class T, class P>
  void outputs(const T* x, const T* /*u*/, const P* /*p*/, T* y) const {
    y[0] = x[0];
    y[1] = x[1];
  }
};

}  // namespace liftmpc
