// The fit's collocation integrator (tableau, sensitivities) and the parameter
// estimation on simulated data.
#include <gtest/gtest.h>

#include <cmath>

#include "liftmpc/fit/collocation.hpp"
#include "liftmpc/fit/identify.hpp"
#include "liftmpc/models/delta_robot.hpp"

using namespace liftmpc;
using namespace liftmpc::fit;

TEST(FitCollocation, GaussLegendreTableau) {
  GaussLegendreTableau t;
  std::string err;
  ASSERT_TRUE(gauss_legendre_tableau(2, &t, &err)) << err;
  EXPECT_NEAR(t.c(0), 0.5 - std::sqrt(3.0) / 6.0, 1e-15);
  EXPECT_NEAR(t.c(1), 0.5 + std::sqrt(3.0) / 6.0, 1e-15);
  EXPECT_NEAR(t.A(0, 0), 0.25, 1e-15);
  EXPECT_NEAR(t.A(0, 1), 0.25 - std::sqrt(3.0) / 6.0, 1e-15);
  for (int S = 1; S <= 4; ++S) {
    ASSERT_TRUE(gauss_legendre_tableau(S, &t, &err));
    // Order 2S: b integrates polynomials of degree 2S-1 exactly.
    for (int q = 0; q < 2 * S; ++q) {
      double s = 0;
      for (int j = 0; j < S; ++j) s += t.b(j) * std::pow(t.c(j), q);
      EXPECT_NEAR(s, 1.0 / (q + 1), 1e-14) << "S " << S << " q " << q;
    }
  }
  EXPECT_FALSE(gauss_legendre_tableau(0, &t, &err));
  EXPECT_NE(err.find("stages"), std::string::npos);
}

// d x(t)/d(x0, u, p) from the integrator against central finite differences.
TEST(FitCollocation, SensitivitiesMatchFiniteDifferences) {
  const ModelInfo info = DeltaRobot::make_info(nullptr);
  std::vector<double> p = info.default_parameters();
  std::vector<double> x;
  ASSERT_TRUE(delta_robot_consistent_state({0.02, -0.01, -0.55}, p, x, nullptr, false));
  x[6] = 0.3, x[9] = 0.05;  // some velocity (consistency is not needed for this check)
  const double u[3] = {1.0, -2.0, 0.5};
  GaussLegendreTableau tab;
  gauss_legendre_tableau(3, &tab, nullptr);
  SensitivityIntegrator<DeltaRobot> integ(DeltaRobot(p.data()), 18, 3, 3, 8, tab, 2);
  const int nd = 18 + 3 + 8;
  Eigen::MatrixXd Sx = Eigen::MatrixXd::Zero(18, nd), Su = Eigen::MatrixXd::Zero(3, nd),
                  Sp = Eigen::MatrixXd::Zero(8, nd);
  Sx.leftCols(18).setIdentity();
  Su.middleCols(18, 3).setIdentity();
  Sp.rightCols(8).setIdentity();
  std::vector<double> xn(18);
  std::string err;
  ASSERT_TRUE(integ.integrate(x.data(), u, p.data(), 0.02, xn.data(), &Sx, &Su, &Sp, &err)) << err;
  double worst = 0;
  for (int d = 0; d < nd; ++d) {
    std::vector<double> xp = x, xm = x, pp = p, pm = p;
    double up[3] = {u[0], u[1], u[2]}, um[3] = {u[0], u[1], u[2]};
    const double h = 1e-6;
    if (d < 18) xp[d] += h, xm[d] -= h;
    else if (d < 21) up[d - 18] += h, um[d - 18] -= h;
    else pp[d - 21] += h, pm[d - 21] -= h;
    std::vector<double> fp(18), fm(18);
    ASSERT_TRUE(integ.integrate(xp.data(), up, pp.data(), 0.02, fp.data(), nullptr, nullptr, nullptr, &err));
    ASSERT_TRUE(integ.integrate(xm.data(), um, pm.data(), 0.02, fm.data(), nullptr, nullptr, nullptr, &err));
    for (int i = 0; i < 18; ++i) {
      const double fd = (fp[i] - fm[i]) / (2 * h);
      worst = std::max(worst, std::abs(fd - Sx(i, d)) / (1.0 + std::abs(fd)));
    }
  }
  EXPECT_LT(worst, 1e-6);
}

namespace {
std::vector<double> truth() {
  std::vector<double> p = DeltaRobot::make_info(nullptr).default_parameters();
  p[DeltaRobot::L] = 0.62;
  p[DeltaRobot::L_ARM] = 0.21;
  p[DeltaRobot::MASS] = 0.06;
  p[DeltaRobot::INERTIA] = 0.09;
  return p;
}
}  // namespace

// Noise 1e-4: every parameter within 1% of the truth and within 3 reported
// standard deviations; the estimated noise level matches.
TEST(FitIdentify, RecoversTrueParametersFromNoisyData) {
  const std::vector<double> p_true = truth();
  SimulateOptions so;
  so.noise = 1e-4;
  so.seed = 7;
  so.duration = 3.0;
  Experiment data;
  std::string err;
  ASSERT_TRUE(simulate_experiment(p_true, so, &data, &err)) << err;
  ASSERT_EQ(data.samples(), 301);
  IdentifyOptions io;  // starts from the model defaults (l 0.6, l_arm 0.2, m 0.05, J 0.1)
  IdentifyResult r;
  ASSERT_TRUE(identify(data, io, &r, &err)) << err;
  EXPECT_TRUE(r.converged) << r.full_report;
  ASSERT_EQ(r.names.size(), 4u);
  const int idx[4] = {DeltaRobot::L, DeltaRobot::L_ARM, DeltaRobot::MASS, DeltaRobot::INERTIA};
  for (int e = 0; e < 4; ++e) {
    const double t = p_true[idx[e]];
    EXPECT_LT(std::abs(r.value[e] - t), 0.01 * t) << r.names[e] << " = " << r.value[e];
    EXPECT_GT(r.stddev[e], 0.0) << r.names[e];
    EXPECT_LT(std::abs(r.value[e] - t), 3.0 * r.stddev[e])
        << r.names[e] << " = " << r.value[e] << " +- " << r.stddev[e] << ", truth " << t;
    EXPECT_EQ(r.model_parameters[idx[e]], r.value[e]);
  }
  EXPECT_NEAR(r.sigma_hat, 1e-4, 0.2e-4);
  EXPECT_LT(r.max_continuity_defect, 1e-6);
  // FIT.json can be read back as a parameter file.
  ParameterSet back;
  ASSERT_TRUE(parse_parameter_json(fit_result_json(r), "fit.json", &back, &err)) << err;
  for (int i = 0; i < 8; ++i) EXPECT_EQ(back.values[i], r.model_parameters[i]);
}

// Without noise the fit is exact up to the fit integrator's discretization error.
TEST(FitIdentify, NoiseFreeDataGiveTheTruth) {
  const std::vector<double> p_true = truth();
  SimulateOptions so;
  so.noise = 0.0;
  so.duration = 1.5;
  Experiment data;
  std::string err;
  ASSERT_TRUE(simulate_experiment(p_true, so, &data, &err)) << err;
  IdentifyOptions io;
  io.segment_samples = 30;
  IdentifyResult r;
  ASSERT_TRUE(identify(data, io, &r, &err)) << err;
  const int idx[4] = {DeltaRobot::L, DeltaRobot::L_ARM, DeltaRobot::MASS, DeltaRobot::INERTIA};
  for (int e = 0; e < 4; ++e)
    EXPECT_LT(std::abs(r.value[e] - p_true[idx[e]]), 1e-6 * p_true[idx[e]]) << r.names[e] << " = " << r.value[e];
}

TEST(FitIdentify, BadOptionsAreNamed) {
  Experiment data;
  std::string err;
  SimulateOptions so;
  so.duration = 0.3;
  ASSERT_TRUE(simulate_experiment(truth(), so, &data, &err)) << err;
  IdentifyResult r;
  IdentifyOptions io;
  io.estimate = {"mass"};
  EXPECT_FALSE(identify(data, io, &r, &err));
  EXPECT_NE(err.find("estimate: unknown parameter 'mass'"), std::string::npos) << err;
  io.estimate = {"p_ref_x"};
  EXPECT_FALSE(identify(data, io, &r, &err));
  EXPECT_NE(err.find("not a physical parameter"), std::string::npos) << err;
  io.estimate = {"m"};
  io.segment_samples = 100;
  EXPECT_FALSE(identify(data, io, &r, &err));
  EXPECT_NE(err.find("too few samples: 31"), std::string::npos) << err;
  so.duration = -1;
  EXPECT_FALSE(simulate_experiment(truth(), so, &data, &err));
  EXPECT_NE(err.find("duration"), std::string::npos) << err;
}
