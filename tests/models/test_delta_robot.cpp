#include <gtest/gtest.h>

#include <Eigen/Dense>
#include <cmath>

#include "liftmpc/models/delta_robot.hpp"
#include "liftmpc/registry.hpp"

using namespace liftmpc;

namespace {
std::vector<double> defaults() { return DeltaRobot::make_info().default_parameters(); }

double max_abs(const double* v, int n) {
  double m = 0;
  for (int i = 0; i < n; ++i) m = std::max(m, std::abs(v[i]));
  return m;
}

// Central equilibrium: theta = 0, p = (0, 0, -sqrt(l^2 - l_arm^2)), v = 0, T = T, I = 0.
std::vector<double> central_state(double torque) {
  std::vector<double> x(18, 0.0);
  x[5] = -std::sqrt(0.6 * 0.6 - 0.2 * 0.2);
  for (int i = 0; i < 3; ++i) x[12 + i] = torque;
  return x;
}
}  // namespace

// Check values of the delta-robot spec ("Check values (exact, for tests)").
TEST(DeltaRobot, EquilibriumCheckValues) {
  const auto p = defaults();
  ASSERT_EQ(p.size(), 8u);
  const auto x = central_state(delta_robot_T_eq(p));
  EXPECT_NEAR(x[5], -0.565685424949238, 1e-14);
  EXPECT_NEAR(delta_robot_T_eq(p), 0.0327, 1e-15);
  EXPECT_NEAR(p[7], x[5], 1e-15);  // default reference = the central equilibrium

  std::array<double, 3> z{};
  std::array<double, 6> vdot{};
  ASSERT_TRUE(delta_robot_consistent_z(x.data(), p, z, &vdot));
  for (int k = 0; k < 3; ++k) EXPECT_NEAR(z[k], 0.144514948405001, 1e-12);
  EXPECT_LT(max_abs(vdot.data(), 6), 1e-12);

  // Static holding forces at theta = 0 are the same numbers.
  std::array<double, 3> tq{}, zs{};
  ASSERT_TRUE(delta_robot_static_forces({0, 0, 0}, {0, 0, x[5]}, p, tq, zs));
  for (int k = 0; k < 3; ++k) {
    EXPECT_NEAR(tq[k], 0.0327, 1e-14);
    EXPECT_NEAR(zs[k], 0.144514948405001, 1e-12);
  }

  // Residual vanishes at xdot = 0 with the spec's z (the row scaling does not change z).
  DeltaRobot f;
  const double zero[18] = {}, u[3] = {};
  double zk[3] = {0.144514948405001, 0.144514948405001, 0.144514948405001};
  double r[21];
  f.residual(zero, x.data(), zk, u, p.data(), r);
  EXPECT_LT(max_abs(r, 21), 1e-12);
}

// With any other torques, no z makes xdot = 0 a solution (f is affine in z: least squares).
TEST(DeltaRobot, NotAnEquilibriumWithOtherTorques) {
  const auto p = defaults();
  DeltaRobot f;
  const double zero[18] = {}, u[3] = {};
  for (double dT : {0.01, -0.005}) {
    for (int motor = 0; motor < 3; ++motor) {
      auto x = central_state(delta_robot_T_eq(p));
      x[12 + motor] += dT;
      double z0[3] = {0, 0, 0}, r0[21];
      f.residual(zero, x.data(), z0, u, p.data(), r0);
      Eigen::Matrix<double, 21, 3> A;
      for (int k = 0; k < 3; ++k) {
        double zk[3] = {0, 0, 0}, rk[21];
        zk[k] = 1.0;
        f.residual(zero, x.data(), zk, u, p.data(), rk);
        for (int i = 0; i < 21; ++i) A(i, k) = rk[i] - r0[i];
      }
      const Eigen::Map<Eigen::Matrix<double, 21, 1>> b(r0);
      const Eigen::Vector3d zls = A.colPivHouseholderQr().solve(-b);
      const double res = (A * zls + b).norm();
      EXPECT_GT(res, 1e-3 * std::abs(dT)) << "motor " << motor << " dT " << dT;
    }
  }
}

TEST(DeltaRobot, InverseKinematicsExample) {
  const auto p = defaults();
  std::array<double, 3> th{};
  std::string err;
  ASSERT_TRUE(delta_robot_ik({0.05, 0.05, -0.55}, p, th, &err)) << err;
  // Spec example (6 decimals).
  EXPECT_NEAR(th[0], 0.147275, 1e-6);
  EXPECT_NEAR(th[1], 0.090080, 1e-6);
  EXPECT_NEAR(th[2], -0.067137, 1e-6);
  double x[18] = {th[0], th[1], th[2], 0.05, 0.05, -0.55};
  const auto c = delta_robot_constraints(x, p);
  for (int k = 0; k < 3; ++k) EXPECT_LT(std::abs(c[k]), 1e-12);
  // The outputs c1..c3 agree.
  DeltaRobot f;
  double y[9], u[3] = {};
  f.outputs(x, u, p.data(), y);
  for (int k = 0; k < 3; ++k) EXPECT_NEAR(y[6 + k], c[k], 1e-15);
  for (int i = 0; i < 6; ++i) EXPECT_EQ(y[i], x[i]);
}

TEST(DeltaRobot, InverseKinematicsRoundTripAndBranch) {
  const auto p = defaults();
  for (double px : {-0.1, 0.0, 0.12})
    for (double py : {-0.08, 0.03})
      for (double pz : {-0.45, -0.6, -0.7}) {
        std::array<double, 3> th{};
        std::string err;
        ASSERT_TRUE(delta_robot_ik({px, py, pz}, p, th, &err)) << err;
        double x[18] = {th[0], th[1], th[2], px, py, pz};
        const auto c = delta_robot_constraints(x, p);
        for (int k = 0; k < 3; ++k) {
          EXPECT_LT(std::abs(c[k]), 1e-12);
          EXPECT_LT(std::abs(th[k]), 1.5);  // elbows-out branch, near 0
        }
      }
}

TEST(DeltaRobot, InverseKinematicsErrors) {
  const auto p = defaults();
  std::array<double, 3> th{};
  std::string err;
  EXPECT_FALSE(delta_robot_ik({0.0, 0.0, -2.0}, p, th, &err));
  EXPECT_NE(err.find("out of reach"), std::string::npos) << err;
  EXPECT_NE(err.find("arm"), std::string::npos) << err;
  err.clear();
  EXPECT_FALSE(delta_robot_ik({NAN, 0.0, -0.5}, p, th, &err));
  EXPECT_NE(err.find("p[0]"), std::string::npos) << err;
  err.clear();
  const std::vector<double> few = {0.6, 0.2};
  EXPECT_FALSE(delta_robot_ik({0.0, 0.0, -0.5}, few, th, &err));
  EXPECT_NE(err.find("params"), std::string::npos) << err;
}

// Consistent states: f(xdot, x, z, u) = 0 with the computed (vdot, z).
TEST(DeltaRobot, ConsistentStates) {
  auto p = defaults();
  p[5] = 0.05, p[6] = 0.05, p[7] = -0.55;
  DeltaRobot f;
  for (bool holding : {false, true}) {
    std::vector<double> x;
    std::array<double, 3> z{};
    std::string err;
    ASSERT_TRUE(delta_robot_consistent_state({0.05, 0.05, -0.55}, p, x, &z, holding, &err)) << err;
    ASSERT_EQ(x.size(), 18u);
    std::array<double, 6> vdot{};
    ASSERT_TRUE(delta_robot_consistent_z(x.data(), p, z, &vdot, &err)) << err;
    double xd[18] = {}, u[3] = {0.1, -0.2, 0.3}, r[21];
    for (int i = 0; i < 6; ++i) xd[6 + i] = vdot[i];
    for (int i = 0; i < 3; ++i) xd[12 + i] = u[i];
    for (int i = 0; i < 3; ++i) xd[15 + i] = x[3 + i] - p[5 + i];
    f.residual(xd, x.data(), z.data(), u, p.data(), r);
    EXPECT_LT(max_abs(r, 21), 1e-12);
    if (holding) {
      EXPECT_LT(max_abs(vdot.data(), 6), 1e-12);  // an exact equilibrium away from theta = 0
    } else {
      EXPECT_GT(max_abs(vdot.data(), 6), 1e-6);  // T_eq does not hold this pose
    }
  }
}

// The Jacobian of f with respect to (xdot, z) is invertible at the equilibrium.
TEST(DeltaRobot, DaeJacobianInvertibleAtEquilibrium) {
  std::string err;
  auto model = create_model("delta_robot", {}, &err);
  ASSERT_TRUE(model) << err;
  const auto x = central_state(delta_robot_T_eq(model->parameters()));
  double xd[18] = {}, z[3] = {0.144514948405001, 0.144514948405001, 0.144514948405001}, u[3] = {};
  double f[21];
  Eigen::MatrixXd J(21, model->n_jac_cols());
  auto ws = model->make_workspace();
  model->residual_jacobian(xd, x.data(), z, u, model->parameters().data(), f, J.data(), *ws);
  Eigen::MatrixXd K(21, 21);
  K.leftCols(18) = J.leftCols(18);
  K.rightCols(3) = J.middleCols(36, 3);
  Eigen::JacobiSVD<Eigen::MatrixXd> svd(K);
  const auto& s = svd.singularValues();
  EXPECT_GT(s(20), 1e-6);
  EXPECT_LT(s(0) / s(20), 1e6) << "condition number " << s(0) / s(20);
  // Singular pose: p at the level of the elbows with fully stretched arms makes G_p
  // rank deficient for the static forces.
  std::array<double, 3> tq{}, zs{};
  EXPECT_FALSE(delta_robot_static_forces({0, 0, 0}, {0, 0, 0}, model->parameters(), tq, zs, &err));
}

// Rows 12..14 are c''(t) = G^T qddot + h(q, v): compare with a finite-difference second
// derivative of c(q(t)) along q(t) = q + t v + t^2/2 a (independent check of G and h).
TEST(DeltaRobot, ConstraintRowsAreSecondDerivative) {
  const auto p = defaults();
  DeltaRobot f;
  std::array<double, 3> th{};
  ASSERT_TRUE(delta_robot_ik({0.03, -0.04, -0.52}, p, th));
  const double q[6] = {th[0], th[1], th[2], 0.03, -0.04, -0.52};
  const double v[6] = {0.3, -0.7, 0.5, 0.2, 0.1, -0.4};
  const double a[6] = {1.1, -0.4, 0.8, -0.6, 0.9, 0.3};
  double x[18] = {}, xd[18] = {}, z[3] = {0.2, -0.1, 0.3}, u[3] = {}, r[21];
  for (int i = 0; i < 6; ++i) x[i] = q[i], x[6 + i] = v[i], xd[i] = v[i], xd[6 + i] = a[i];
  f.residual(xd, x, z, u, p.data(), r);
  auto c_at = [&](double t) {
    double xt[18] = {};
    for (int i = 0; i < 6; ++i) xt[i] = q[i] + t * v[i] + 0.5 * t * t * a[i];
    return delta_robot_constraints(xt, p);
  };
  const double h = 1e-4;
  const auto cp = c_at(h), c0 = c_at(0), cm = c_at(-h);
  for (int k = 0; k < 3; ++k) {
    const double c2 = (cp[k] - 2 * c0[k] + cm[k]) / (h * h);
    EXPECT_NEAR(r[12 + k], c2, 1e-6) << "arm " << k;
    EXPECT_GT(std::abs(r[12 + k]), 1e-3);  // a meaningful (non-trivial) comparison
  }
  // Lagrange rows (scaled by 1/J and 1/m): f[6+k] = thetaddot_k + (G_kk z_k - T_k) / J.
  Eigen::Matrix<double, 6, 3> G;
  for (int k = 0; k < 3; ++k) {
    // G from finite differences of c(q).
    for (int i = 0; i < 6; ++i) {
      double xp[18] = {}, xm[18] = {};
      for (int j = 0; j < 6; ++j) xp[j] = xm[j] = q[j];
      xp[i] += 1e-6, xm[i] -= 1e-6;
      G(i, k) = (delta_robot_constraints(xp, p)[k] - delta_robot_constraints(xm, p)[k]) / 2e-6;
    }
  }
  const Eigen::Vector3d Gz_th = G.topRows<3>() * Eigen::Vector3d(z[0], z[1], z[2]);
  const Eigen::Vector3d Gz_p = G.bottomRows<3>() * Eigen::Vector3d(z[0], z[1], z[2]);
  for (int k = 0; k < 3; ++k) EXPECT_NEAR(r[6 + k], a[k] + Gz_th[k] / p[3], 1e-7);
  for (int i = 0; i < 3; ++i)
    EXPECT_NEAR(r[9 + i], a[3 + i] + Gz_p[i] / p[2] + (i == 2 ? p[4] : 0.0), 1e-6);
}
