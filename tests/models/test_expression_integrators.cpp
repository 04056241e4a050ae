// Expression models through every integrator scheme and stage count: the same phi and
// dphi/dw as the compiled models (one lifted trajectory of a few calls, lift() between).
#include <gtest/gtest.h>

#include <Eigen/Dense>
#include <cmath>

#include "liftmpc/expression/expression_model.hpp"
#include "liftmpc/expression/reference_models.hpp"
#include "liftmpc/integrator.hpp"
#include "liftmpc/models/delta_robot.hpp"
#include "liftmpc/models/pendulum.hpp"
#include "liftmpc/registry.hpp"

using namespace liftmpc;

namespace {

struct Pair {
  std::unique_ptr<Model> compiled, expression;
  std::vector<double> x, u;
};

Pair delta() {
  Pair p;
  std::string err;
  p.compiled = create_model("delta_robot", {}, &err);
  p.expression = ExpressionModel::create(delta_robot_definition(), {}, &err);
  EXPECT_TRUE(p.compiled && p.expression) << err;
  EXPECT_TRUE(delta_robot_consistent_state({0.05, 0.05, -0.55}, p.compiled->parameters(), p.x, nullptr, false, &err));
  p.x[12] += 0.05;
  p.x[13] -= 0.03;
  p.u = {0.5, -0.2, 0.1};
  return p;
}
Pair chain() {
  Pair p;
  std::string err;
  p.compiled = create_model("chain", {4, 0.03, 1.0, 0.033, 9.81}, &err);
  p.expression = ExpressionModel::create(chain_definition(4), {}, &err);
  EXPECT_TRUE(p.compiled && p.expression) << err;
  p.x.assign(18, 0.0);
  for (int i = 0; i < 3; ++i) p.x[6 * i] = 0.25 * (i + 1), p.x[6 * i + 2] = -0.05 * (i + 1), p.x[6 * i + 4] = 0.1;
  p.u = {0.1, -0.2, 0.3};
  return p;
}
Pair pendulum() {
  Pair p;
  std::string err;
  p.compiled = create_model("pendulum", {}, &err);
  p.expression = ExpressionModel::create(pendulum_definition(), {}, &err);
  EXPECT_TRUE(p.compiled && p.expression) << err;
  std::array<double, 4> x{};
  double z = 0;
  EXPECT_TRUE(pendulum_consistent_state(0.3, 0.1, 0.0, {}, x, z, &err));
  p.x.assign(x.begin(), x.end());
  p.u = {0.2};
  return p;
}

void compare(Pair& p, const char* name) {
  const IntegratorScheme schemes[] = {IntegratorScheme::STANDARD, IntegratorScheme::EXACT_LIFTED,
                                      IntegratorScheme::INEXACT_REUSE, IntegratorScheme::SIMPLIFIED_NEWTON,
                                      IntegratorScheme::SINGLE_NEWTON};
  const int nx = p.compiled->nx(), nu = p.compiled->nu(), nw = nx + nu;
  for (auto sc : schemes) {
    for (int S = 1; S <= 4; ++S) {
      if (sc == IntegratorScheme::SINGLE_NEWTON && S == 2) continue;
      IntegratorSettings s;
      s.scheme = sc;
      s.stages = S;
      s.steps = 2;
      std::string err;
      auto ic = Integrator::create(*p.compiled, s, 0.01, &err);
      auto ie = Integrator::create(*p.expression, s, 0.01, &err);
      ASSERT_TRUE(ic && ie) << err;
      auto mc = ic->make_memory(), me = ie->make_memory();
      const std::vector<double>& pc = p.compiled->parameters();
      const std::vector<double>& pe = p.expression->parameters();
      std::vector<double> x = p.x;
      Eigen::VectorXd phic(nx), phie(nx);
      Eigen::MatrixXd dc(nx, nw), de(nx, nw);
      for (int call = 0; call < 3; ++call) {
        auto rc = ic->integrate(x.data(), p.u.data(), pc.data(), mc, phic.data(), dc.data());
        auto re = ie->integrate(x.data(), p.u.data(), pe.data(), me, phie.data(), de.data());
        ASSERT_TRUE(rc.ok() && re.ok()) << rc.message << " / " << re.message;
        const double ep = (phie - phic).cwiseAbs().maxCoeff() / std::max(1.0, phic.cwiseAbs().maxCoeff());
        const double ed = (de - dc).cwiseAbs().maxCoeff() / std::max(1.0, dc.cwiseAbs().maxCoeff());
        EXPECT_LT(ep, 1e-12) << name << " scheme " << int(sc) << " S=" << S << " call " << call;
        EXPECT_LT(ed, 1e-10) << name << " scheme " << int(sc) << " S=" << S << " call " << call;
        std::vector<double> dx(nx, 1e-3), du(nu, -1e-3);
        ic->lift(mc, dx.data(), du.data());
        ie->lift(me, dx.data(), du.data());
        for (int i = 0; i < nx; ++i) x[i] = phic[i];
      }
    }
  }
}

TEST(ExpressionIntegrators, DeltaRobotAllSchemesAndStages) {
  auto p = delta();
  compare(p, "delta_robot");
}
TEST(ExpressionIntegrators, ChainAllSchemesAndStages) {
  auto p = chain();
  compare(p, "chain");
}
TEST(ExpressionIntegrators, PendulumAllSchemesAndStages) {
  auto p = pendulum();
  compare(p, "pendulum");
}

}  // namespace
