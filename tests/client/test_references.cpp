// liftmpc/references.hpp without DDS: row names of compiled and carried models, targets by
// name, the delta robot's derived references (an exact equilibrium of the DAE at the
// target), fitted parameters, and the errors (the definition is unchanged after any).
#include <gtest/gtest.h>

#include <array>
#include <cmath>
#include <string>
#include <vector>

#include "liftmpc/json.hpp"
#include "liftmpc/models/delta_robot.hpp"
#include "liftmpc/references.hpp"
#include "liftmpc/registry.hpp"

namespace lc = liftmpc::client;
using liftmpc::OcpDefinition;

namespace {
OcpDefinition load(const std::string& name) {
  std::string text, err;
  OcpDefinition d;
  EXPECT_TRUE(liftmpc::read_text_file(std::string(LIFTMPC_EXAMPLES_DIR) + "/" + name, &text, &err)) << err;
  EXPECT_TRUE(liftmpc::from_json(text, d, &err)) << err;
  return d;
}
}  // namespace

TEST(References, CarriedModelRowsAndTargets) {
  OcpDefinition d = load("unicycle.json");
  lc::CostRowNames n;
  std::string err;
  ASSERT_TRUE(lc::cost_row_names(d, &n, &err)) << err;
  EXPECT_EQ(n.y, (std::vector<std::string>{"x_pos", "y_pos", "heading", "speed", "accel", "turn"}));
  EXPECT_EQ(n.y_N, (std::vector<std::string>{"x_pos", "y_pos", "speed"}));
  ASSERT_TRUE(lc::set_targets(d, {{"x_pos", 3.0}, {"heading", 0.5}}, &err)) << err;
  EXPECT_EQ(d.cost.yref[0], 3.0);
  EXPECT_EQ(d.cost.yref[2], 0.5);
  EXPECT_EQ(d.cost.yref_N[0], 3.0);
  EXPECT_EQ(d.cost.yref_N[1], 1.0);  // unchanged
  const OcpDefinition before = d;
  EXPECT_FALSE(lc::set_targets(d, {{"x_pos", 4.0}, {"nosuch", 1.0}}, &err));
  EXPECT_NE(err.find("no cost row of ocp 'unicycle' is named 'nosuch' (rows: x_pos y_pos heading"), std::string::npos)
      << err;
  EXPECT_EQ(liftmpc::to_json(d), liftmpc::to_json(before));  // nothing applied
  lc::Targets t;
  EXPECT_TRUE(lc::parse_targets(" a = 1 ,b=-2.5e-1", &t, &err)) << err;
  ASSERT_EQ(t.size(), 2u);
  EXPECT_EQ(t[1].first, "b");
  EXPECT_EQ(t[1].second, -0.25);
  EXPECT_FALSE(lc::parse_targets("a=1,b", &t, &err));
  EXPECT_NE(err.find("'b': expected NAME=VALUE"), std::string::npos) << err;
  EXPECT_FALSE(lc::parse_targets("a=inf", &t, &err));
}

TEST(References, DeltaRobotTargetIsAnExactEquilibrium) {
  OcpDefinition d = load("delta_robot.json");
  std::string err;
  d.cost.yref = std::vector<double>(static_cast<std::size_t>(d.N) * 18, 0.0);  // per-stage references
  ASSERT_TRUE(lc::set_targets(d, {{"px", 0.05}, {"py", -0.03}, {"pz", -0.6}}, &err)) << err;
  EXPECT_EQ(d.model_parameters[liftmpc::DeltaRobot::PREF_X], 0.05);
  EXPECT_EQ(d.model_parameters[liftmpc::DeltaRobot::PREF_Z], -0.6);
  std::vector<double> x;
  ASSERT_TRUE(lc::reference_state(d, &x, &err)) << err;
  // f(xdot = 0, x*, z*, u = 0, p) = 0 with the consistent constraint forces z*.
  auto m = liftmpc::create_model("delta_robot", d.model_parameters, &err);
  ASSERT_TRUE(m) << err;
  std::array<double, 3> z{};
  ASSERT_TRUE(liftmpc::delta_robot_consistent_z(x.data(), d.model_parameters, z, nullptr, &err)) << err;
  std::vector<double> xdot(18, 0.0), u(3, 0.0), f(21, 1.0);
  m->residual(xdot.data(), x.data(), z.data(), u.data(), d.model_parameters.data(), f.data());
  for (int i = 0; i < 21; ++i) EXPECT_NEAR(f[static_cast<std::size_t>(i)], 0.0, 1e-12) << "row " << i;
  EXPECT_GT(std::abs(x[12] - liftmpc::delta_robot_T_eq(d.model_parameters)), 1e-3);  // not the central torque
  // Every stage's rows: p, v = 0, T*, I = 0, u = 0.
  for (int k = 0; k < d.N; ++k) {
    const double* y = d.cost.yref.data() + 18 * k;
    for (int r = 0; r < 15; ++r) EXPECT_EQ(y[r], x[static_cast<std::size_t>(3 + r)]) << "stage " << k << " row " << r;
    for (int r = 15; r < 18; ++r) EXPECT_EQ(y[r], 0.0);
  }
  for (int r = 0; r < 9; ++r) EXPECT_EQ(d.cost.yref_N[static_cast<std::size_t>(r)], x[static_cast<std::size_t>(3 + r)]);
  liftmpc::StateEstimate est;
  lc::copy_references(d, &est);
  EXPECT_EQ(est.yref, d.cost.yref);
  EXPECT_EQ(est.parameters, d.model_parameters);
  // Out of reach: an error, nothing changed.
  const OcpDefinition before = d;
  EXPECT_FALSE(lc::set_targets(d, {{"pz", -2.0}}, &err));
  EXPECT_NE(err.find("target (px, py, pz) = (0.05, -0.03, -2)"), std::string::npos) << err;
  EXPECT_EQ(liftmpc::to_json(d), liftmpc::to_json(before));
  EXPECT_FALSE(lc::reference_state(load("chain4.json"), &x, &err));
}

TEST(References, FittedParametersKeepTheTargetAndMakeXInitConsistent) {
  OcpDefinition d = load("delta_robot.json");
  std::string err;
  ASSERT_TRUE(lc::set_targets(d, {{"px", 0.04}}, &err)) << err;
  std::vector<double> p;
  ASSERT_TRUE(lc::read_fit_parameters(R"({"model": "delta_robot", "parameters": {"l": 0.62, "m": 0.06}})", d, &p,
                                      &err))
      << err;
  const OcpDefinition before = d;
  ASSERT_TRUE(lc::set_model_parameters(d, p, &err)) << err;
  EXPECT_EQ(d.model_parameters[0], 0.62);
  EXPECT_EQ(d.model_parameters[2], 0.06);
  EXPECT_EQ(d.model_parameters[liftmpc::DeltaRobot::PREF_X], 0.04);  // the target stays
  EXPECT_EQ(d.cost.yref[0], 0.04);
  // x_init: on the kinematic chains of the new lengths (l = 0.62), at rest at its position.
  const auto c = liftmpc::delta_robot_constraints(d.x_init.data(), d.model_parameters);
  for (double v : c) EXPECT_NEAR(v, 0.0, 1e-12);
  EXPECT_NE(d.x_init[0], before.x_init[0]);  // the angles moved with l
  std::vector<double> x;
  ASSERT_TRUE(lc::reference_state(d, &x, &err)) << err;
  for (int r = 0; r < 15; ++r) EXPECT_EQ(d.cost.yref[static_cast<std::size_t>(r)], x[static_cast<std::size_t>(3 + r)]);
  // Errors: another model's fit, a wrong count, a parameter out of its range.
  EXPECT_FALSE(lc::read_fit_parameters(R"({"model": "chain", "model_parameters": [4, 0.03, 1, 0.033, 9.81]})", d, &p,
                                       &err));
  EXPECT_NE(err.find("the fit is of model 'chain'"), std::string::npos) << err;
  EXPECT_FALSE(lc::read_fit_parameters(R"({"model_parameters": [1, 2]})", d, &p, &err));
  EXPECT_NE(err.find("model_parameters: expected an array of 8 numbers"), std::string::npos) << err;
  EXPECT_FALSE(lc::read_fit_parameters(R"({"parameters": {"mass": 1}})", d, &p, &err));
  EXPECT_NE(err.find("parameters.mass: model 'delta_robot' has no such parameter (known: l l_arm m J g"),
            std::string::npos)
      << err;
  const OcpDefinition kept = d;
  std::vector<double> bad = d.model_parameters;
  bad[2] = -1.0;
  EXPECT_FALSE(lc::set_model_parameters(d, bad, &err));
  EXPECT_NE(err.find("model_parameters[2]"), std::string::npos) << err;
  EXPECT_EQ(liftmpc::to_json(d), liftmpc::to_json(kept));
}
