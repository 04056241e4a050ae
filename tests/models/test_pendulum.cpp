#include <gtest/gtest.h>

#include <cmath>

#include "liftmpc/models/pendulum.hpp"

using namespace liftmpc;

TEST(Pendulum, ConsistentState) {
  Pendulum f;
  const double p[3] = {0.7, 1.3, 9.81};
  for (double a : {0.0, 0.4, -1.2, 2.5})
    for (double w : {0.0, 1.5})
      for (double u : {0.0, -2.0}) {
        std::array<double, 4> x{};
        double z = 0;
        std::string err;
        ASSERT_TRUE(pendulum_consistent_state(a, w, u, p, x, z, &err)) << err;
        EXPECT_NEAR(x[0] * x[0] + x[1] * x[1], p[1] * p[1], 1e-12);
        EXPECT_NEAR(x[0] * x[2] + x[1] * x[3], 0.0, 1e-12);
        // xdot from the ODE with this lambda; then f = 0.
        const double xd[4] = {x[2], x[3], (u - 2 * x[0] * z) / p[0],
                              (-p[0] * p[2] - 2 * x[1] * z) / p[0]};
        double r[5];
        f.residual(xd, x.data(), &z, &u, p, r);
        for (int i = 0; i < 5; ++i) EXPECT_NEAR(r[i], 0.0, 1e-12) << "row " << i;
      }
  std::array<double, 4> x{};
  double z;
  std::string err;
  const std::vector<double> bad = {1.0};
  EXPECT_FALSE(pendulum_consistent_state(0.1, 0, 0, bad, x, z, &err));
  EXPECT_NE(err.find("params"), std::string::npos);
  // At rest hanging down, lambda = m g / (2 L).
  ASSERT_TRUE(pendulum_consistent_state(0.0, 0.0, 0.0, {}, x, z, &err));
  EXPECT_NEAR(z, 9.81 / 2.0, 1e-14);
}
