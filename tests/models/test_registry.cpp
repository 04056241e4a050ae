#include <gtest/gtest.h>

#include <cmath>
#include <limits>

#include "liftmpc/registry.hpp"

using namespace liftmpc;

namespace {
std::string error_of(const std::string& name, const std::vector<double>& p) {
  std::string err;
  auto m = create_model(name, p, &err);
  EXPECT_FALSE(m) << name;
  return err;
}
bool has(const std::string& s, const std::string& sub) { return s.find(sub) != std::string::npos; }
}  // namespace

TEST(Registry, NamesAndDefaults) {
  const auto names = model_names();
  EXPECT_EQ(names, (std::vector<std::string>{"chain", "delta_robot", "mass_spring", "pendulum"}));
  std::string err;
  for (const auto& n : names) {
    auto info = model_info(n);
    ASSERT_TRUE(info) << n;
    EXPECT_EQ(info->name, n);
    auto m = create_model(n, {}, &err);
    ASSERT_TRUE(m) << err;
    EXPECT_EQ(m->info().name, n);
    EXPECT_EQ(m->parameters(), info->default_parameters());
    EXPECT_EQ(m->nx(), info->nx);
    EXPECT_EQ(static_cast<int>(info->state_names.size()), info->nx);
    EXPECT_EQ(static_cast<int>(info->algebraic_names.size()), info->nz);
    EXPECT_EQ(static_cast<int>(info->control_names.size()), info->nu);
    EXPECT_EQ(info->output_uses_u.size(), info->output_names.size());
  }
  EXPECT_FALSE(model_info("nope"));
  auto d = model_info("delta_robot");
  EXPECT_EQ(d->nx, 18);
  EXPECT_EQ(d->nz, 3);
  EXPECT_EQ(d->nu, 3);
  EXPECT_EQ(d->np(), 8);
  EXPECT_EQ(d->parameter_index("p_ref_z"), 7);
  EXPECT_EQ(d->parameters[7].kind, ParameterKind::ONLINE);
  EXPECT_EQ(d->parameters[0].kind, ParameterKind::PHYSICAL);
  EXPECT_EQ(d->output_index("c3"), 8);
  auto c = model_info("chain");
  EXPECT_EQ(c->nx, 18);  // nm = 4
  EXPECT_EQ(c->parameters[0].kind, ParameterKind::STRUCTURAL);
}

TEST(Registry, Errors) {
  std::string e = error_of("foo", {});
  EXPECT_EQ(e, "model: unknown model 'foo' (known: chain, delta_robot, mass_spring, pendulum)");

  e = error_of("delta_robot", {0.6, 0.2, 0.05});
  EXPECT_EQ(e, "model_parameters: expected 8 values for delta_robot, got 3");

  std::vector<double> p = model_info("delta_robot")->default_parameters();
  p[2] = std::numeric_limits<double>::quiet_NaN();
  e = error_of("delta_robot", p);
  EXPECT_TRUE(has(e, "model_parameters[2] (m)")) << e;
  EXPECT_TRUE(has(e, "finite")) << e;

  p = model_info("delta_robot")->default_parameters();
  p[3] = std::numeric_limits<double>::infinity();
  e = error_of("delta_robot", p);
  EXPECT_TRUE(has(e, "model_parameters[3] (J)")) << e;

  p = model_info("delta_robot")->default_parameters();
  p[0] = -0.6;
  e = error_of("delta_robot", p);
  EXPECT_TRUE(has(e, "model_parameters[0] (l)")) << e;
  EXPECT_EQ(e, "model_parameters[0] (l): must be in [0.001, 10], got -0.6");

  e = error_of("chain", {2.5, 0.03, 1.0, 0.033, 9.81});
  EXPECT_TRUE(has(e, "model_parameters[0] (nm)")) << e;
  EXPECT_TRUE(has(e, "integer")) << e;
  for (double nm : {1.0, 21.0, -3.0}) {
    e = error_of("chain", {nm, 0.03, 1.0, 0.033, 9.81});
    EXPECT_TRUE(has(e, "model_parameters[0] (nm)")) << e;
    EXPECT_TRUE(has(e, "must be in [2, 20]")) << e;
  }
  e = error_of("chain", {4, 0.03, 0.0, 0.033, 9.81});
  EXPECT_TRUE(has(e, "(D)")) << e;
  e = error_of("pendulum", {1.0, 1.0, 9.81, 0.0});
  EXPECT_EQ(e, "model_parameters: expected 3 values for pendulum, got 4");
  // A null error pointer is fine.
  EXPECT_FALSE(create_model("foo", {}, nullptr));
}
