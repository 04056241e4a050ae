#include "liftmpc/models/pendulum.hpp"

#include <cmath>

namespace liftmpc {

ModelInfo Pendulum::make_info(const double* /*p*/) {
  ModelInfo info;
  info.name = "pendulum";
  info.nx = kNx;
  info.nz = kNz;
  info.nu = kNu;
  info.parameters = {
      {"m", 1.0, ParameterKind::PHYSICAL, "mass [kg]", 1e-8, 1e6},
      {"L", 1.0, ParameterKind::PHYSICAL, "rod length [m]", 1e-6, 1e3},
      {"g", 9.81, ParameterKind::PHYSICAL, "gravity [m/s^2]", 0.0, 100.0},
  };
  info.state_names = {"px", "py", "vx", "vy"};
  info.algebraic_names = {"lambda"};
  info.control_names = {"F"};
  info.output_names = {"px", "py", "F"};
  info.output_uses_u = {false, false, true};
  return info;
}

bool pendulum_consistent_state(double angle, double omega, double u,
                               std::span<const double> params, std::array<double, 4>& x,
                               double& z, std::string* error) {
  static constexpr double kDefaults[Pendulum::NP] = {1.0, 1.0, 9.81};
  const double* p = kDefaults;
  if (!params.empty()) {
    if (params.size() != Pendulum::NP) {
      if (error)
        *error = "params: expected 3 pendulum parameters (m, L, g), got " +
                 std::to_string(params.size());
      return false;
    }
    p = params.data();
  }
  if (!std::isfinite(angle) || !std::isfinite(omega) || !std::isfinite(u)) {
    if (error) *error = "angle/omega/u: must be finite";
    return false;
  }
  const double m = p[Pendulum::MASS], L = p[Pendulum::LENGTH], g = p[Pendulum::GRAVITY];
  const double s = std::sin(angle), c = std::cos(angle);
  x = {L * s, -L * c, omega * L * c, omega * L * s};
  // p . vdot = -|v|^2 with m vdot = [u, -m g] - 2 lambda p:
  // lambda = (u px - m g py + m |v|^2) / (2 L^2).
  const double v2 = x[2] * x[2] + x[3] * x[3];
  z = (u * x[0] - m * g * x[1] + m * v2) / (2.0 * L * L);
  return true;
}

}  // namespace liftmpc
