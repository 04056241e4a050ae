#include "liftmpc/models/delta_robot.hpp"

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <numbers>

namespace liftmpc {

using namespace delta_robot_detail;

ModelInfo DeltaRobot::make_info(const double* /*p*/) {
  ModelInfo info;
  info.name = "delta_robot";
  info.nx = kNx;
  info.nz = kNz;
  info.nu = kNu;
  // Defaults: spec delta-robot.md, "Symbols and default parameters"; the default
  // reference is the central equilibrium p = (0, 0, -sqrt(l^2 - l_arm^2)).
  info.parameters = {
      {"l", 0.6, ParameterKind::PHYSICAL, "parallelogram length (elbow to nacelle) [m]", 1e-3, 10.0},
      {"l_arm", 0.2, ParameterKind::PHYSICAL, "motor arm length [m]", 1e-3, 10.0},
      {"m", 0.05, ParameterKind::PHYSICAL, "nacelle mass [kg]", 1e-6, 1e3},
      {"J", 0.1, ParameterKind::PHYSICAL, "inertia of one motor with its arm [kg m^2]", 1e-8, 1e3},
      {"g", 9.81, ParameterKind::PHYSICAL, "gravity [m/s^2]", 0.0, 100.0},
      {"p_ref_x", 0.0, ParameterKind::ONLINE, "position reference x [m]", -100.0, 100.0},
      {"p_ref_y", 0.0, ParameterKind::ONLINE, "position reference y [m]", -100.0, 100.0},
      {"p_ref_z", -0.565685424949238, ParameterKind::ONLINE, "position reference z [m]", -100.0,
       100.0},
  };
  info.state_names = {"theta1", "theta2", "theta3", "px",  "py",  "pz",
                      "dtheta1", "dtheta2", "dtheta3", "vx", "vy", "vz",
                      "T1", "T2", "T3", "I1", "I2", "I3"};
  info.algebraic_names = {"z1", "z2", "z3"};
  info.control_names = {"dT1", "dT2", "dT3"};
  info.output_names = {"theta1", "theta2", "theta3", "px", "py", "pz", "c1", "c2", "c3"};
  info.output_uses_u.assign(info.output_names.size(), false);
  return info;
}

namespace {

const double kDefaults[DeltaRobot::NP] = {0.6, 0.2, 0.05, 0.1, 9.81, 0.0, 0.0, -0.565685424949238};

// Returns a pointer to >= 5 parameter values (the given ones or the defaults).
const double* params_or_defaults(std::span<const double> params, std::string* error) {
  if (params.empty()) return kDefaults;
  if (params.size() < 5) {
    if (error)
      *error = "params: expected at least 5 delta_robot parameters (l, l_arm, m, J, g), got " +
               std::to_string(params.size());
    return nullptr;
  }
  return params.data();
}

void set_error(std::string* error, const std::string& msg) {
  if (error) *error = msg;
}

// G(q) (6 x 3) and h(q, v) (3).
void gradient_and_h(const double* x, const double* prm, Eigen::Matrix<double, 6, 3>& G,
                    Eigen::Vector3d& h) {
  const double l_arm = prm[DeltaRobot::L_ARM];
  G.setZero();
  for (int k = 0; k < 3; ++k) {
    const double ct = std::cos(x[k]), st = std::sin(x[k]);
    const Eigen::Vector3d ra(l_arm * kCosAlpha[k] * ct, l_arm * kSinAlpha[k] * ct, l_arm * st);
    const Eigen::Vector3d rap(-l_arm * kCosAlpha[k] * st, -l_arm * kSinAlpha[k] * st, l_arm * ct);
    const Eigen::Vector3d d = Eigen::Vector3d(x[3], x[4], x[5]) - ra;
    const Eigen::Vector3d dd = Eigen::Vector3d(x[9], x[10], x[11]) - rap * x[6 + k];
    G(k, k) = -2.0 * d.dot(rap);
    G.block<3, 1>(3, k) = 2.0 * d;
    h[k] = 2.0 * dd.squaredNorm() + 2.0 * x[6 + k] * x[6 + k] * d.dot(ra);
  }
}

}  // namespace

std::array<double, 3> delta_robot_constraints(const double* x, std::span<const double> params) {
  const double* prm = params_or_defaults(params, nullptr);
  std::array<double, 3> c{NAN, NAN, NAN};
  if (!prm) return c;
  const double l = prm[DeltaRobot::L], l_arm = prm[DeltaRobot::L_ARM];
  for (int k = 0; k < 3; ++k) {
    const double ct = std::cos(x[k]), st = std::sin(x[k]);
    const double d0 = x[3] - l_arm * kCosAlpha[k] * ct, d1 = x[4] - l_arm * kSinAlpha[k] * ct,
                 d2 = x[5] - l_arm * st;
    c[k] = d0 * d0 + d1 * d1 + d2 * d2 - l * l;
  }
  return c;
}

bool delta_robot_ik(const std::array<double, 3>& p, std::span<const double> params,
                    std::array<double, 3>& theta, std::string* error) {
  const double* prm = params_or_defaults(params, error);
  if (!prm) return false;
  for (int i = 0; i < 3; ++i) {
    if (!std::isfinite(p[i])) {
      set_error(error, "p[" + std::to_string(i) + "]: must be finite");
      return false;
    }
  }
  const double l = prm[DeltaRobot::L], l_arm = prm[DeltaRobot::L_ARM];
  for (int k = 0; k < 3; ++k) {
    // Arm frame p' = R_k^T p; solve A cos(theta) + B sin(theta) = C with
    // A = p'_x, B = p'_z, C = (|p'|^2 + l_arm^2 - l^2) / (2 l_arm)  (spec, "Check values").
    const double px = kCosAlpha[k] * p[0] + kSinAlpha[k] * p[1];
    const double py = -kSinAlpha[k] * p[0] + kCosAlpha[k] * p[1];
    const double pz = p[2];
    const double A = px, B = pz;
    const double C = (px * px + py * py + pz * pz + l_arm * l_arm - l * l) / (2.0 * l_arm);
    const double R = std::hypot(A, B);
    if (!(R > 0.0) || std::abs(C) > R) {
      set_error(error, "p: position (" + std::to_string(p[0]) + ", " + std::to_string(p[1]) +
                           ", " + std::to_string(p[2]) + ") is out of reach of arm " +
                           std::to_string(k + 1));
      return false;
    }
    // R cos(theta - phi) = C
    const double phi = std::atan2(B, A);
    const double a = std::acos(std::clamp(C / R, -1.0, 1.0));
    auto wrap = [](double t) {
      return std::remainder(t, 2.0 * std::numbers::pi);  // into [-pi, pi]
    };
    const double t1 = wrap(phi + a), t2 = wrap(phi - a);
    theta[k] = std::abs(t1) <= std::abs(t2) ? t1 : t2;
  }
  return true;
}

double delta_robot_T_eq(std::span<const double> params) {
  const double* prm = params_or_defaults(params, nullptr);
  if (!prm) return NAN;
  return prm[DeltaRobot::MASS] * prm[DeltaRobot::GRAVITY] * prm[DeltaRobot::L_ARM] / 3.0;
}

bool delta_robot_static_forces(const std::array<double, 3>& theta, const std::array<double, 3>& p,
                               std::span<const double> params, std::array<double, 3>& torque,
                               std::array<double, 3>& z, std::string* error) {
  const double* prm = params_or_defaults(params, error);
  if (!prm) return false;
  double x[18] = {};
  for (int i = 0; i < 3; ++i) x[i] = theta[i], x[3 + i] = p[i];
  Eigen::Matrix<double, 6, 3> G;
  Eigen::Vector3d h;
  gradient_and_h(x, prm, G, h);
  // vdot = 0: position rows G_p z = [0, 0, -m g], then angle rows T_k = G_kk z_k.
  const Eigen::Matrix3d Gp = G.bottomRows<3>();
  Eigen::FullPivLU<Eigen::Matrix3d> lu(Gp);
  if (lu.rank() < 3) {
    set_error(error, "q: singular pose (position gradient of the constraints is rank deficient)");
    return false;
  }
  const Eigen::Vector3d zz =
      lu.solve(Eigen::Vector3d(0.0, 0.0, -prm[DeltaRobot::MASS] * prm[DeltaRobot::GRAVITY]));
  for (int k = 0; k < 3; ++k) {
    z[k] = zz[k];
    torque[k] = G(k, k) * zz[k];
  }
  return true;
}

bool delta_robot_consistent_z(const double* x, std::span<const double> params,
                              std::array<double, 3>& z, std::array<double, 6>* vdot,
                              std::string* error) {
  const double* prm = params_or_defaults(params, error);
  if (!prm) return false;
  Eigen::Matrix<double, 6, 3> G;
  Eigen::Vector3d h;
  gradient_and_h(x, prm, G, h);
  Eigen::Matrix<double, 9, 9> K = Eigen::Matrix<double, 9, 9>::Zero();
  const double J = prm[DeltaRobot::INERTIA], m = prm[DeltaRobot::MASS];
  for (int i = 0; i < 3; ++i) K(i, i) = J, K(3 + i, 3 + i) = m;
  K.block<6, 3>(0, 6) = G;
  K.block<3, 6>(6, 0) = G.transpose();
  Eigen::Matrix<double, 9, 1> rhs;
  rhs << x[12], x[13], x[14], 0.0, 0.0, -m * prm[DeltaRobot::GRAVITY], -h;
  Eigen::FullPivLU<Eigen::Matrix<double, 9, 9>> lu(K);
  if (lu.rank() < 9) {
    set_error(error, "x: singular pose (G(q) is rank deficient), no consistent z");
    return false;
  }
  const Eigen::Matrix<double, 9, 1> s = lu.solve(rhs);
  for (int k = 0; k < 3; ++k) z[k] = s[6 + k];
  if (vdot)
    for (int i = 0; i < 6; ++i) (*vdot)[i] = s[i];
  return true;
}

bool delta_robot_consistent_state(const std::array<double, 3>& p, std::span<const double> params,
                                  std::vector<double>& x, std::array<double, 3>* z,
                                  bool holding_torque, std::string* error) {
  const double* prm = params_or_defaults(params, error);
  if (!prm) return false;
  std::array<double, 3> theta{};
  if (!delta_robot_ik(p, params, theta, error)) return false;
  x.assign(DeltaRobot::kNx, 0.0);
  for (int i = 0; i < 3; ++i) x[i] = theta[i], x[3 + i] = p[i];
  if (holding_torque) {
    std::array<double, 3> tq{}, zz{};
    if (!delta_robot_static_forces(theta, p, params, tq, zz, error)) return false;
    for (int i = 0; i < 3; ++i) x[12 + i] = tq[i];
  } else {
    const double teq = delta_robot_T_eq(params);
    for (int i = 0; i < 3; ++i) x[12 + i] = teq;
  }
  if (z) return delta_robot_consistent_z(x.data(), params, *z, nullptr, error);
  return true;
}

}  // namespace liftmpc
