// liftmpc-fit verify: the solver's least-squares terms and its converged SQP
// solution agree with Ceres on the delta robot and the chain of masses, and a
// corrupted solver output is caught.
#include <gtest/gtest.h>

#include <array>

#include "liftmpc/fit/verify.hpp"
#include "liftmpc/json.hpp"
#include "liftmpc/problems.hpp"

using namespace liftmpc;
using namespace liftmpc::fit;

namespace {

// The delta robot point-to-point OCP with the nonlinear outputs c1..c3 added to
// the stage cost (so the Jets of the model outputs are exercised).
OcpDefinition delta_with_outputs() {
  OcpDefinition d = problems::delta_robot(IntegratorScheme::EXACT_LIFTED, 2, 1, {0.005, 0.005, -0.565});
  d.id = "delta_robot_c";
  auto& c = d.cost;
  const int ny0 = c.W.rows;
  Matrix W(ny0 + 3, ny0 + 3);
  for (int i = 0; i < ny0; ++i) W(i, i) = c.W(i, i);
  for (int i = 0; i < 3; ++i) W(ny0 + i, ny0 + i) = 10.0;
  c.W = W;
  c.outputs = {"c1", "c2", "c3"};
  c.yref.resize(ny0 + 3, 0.0);
  return d;
}

const Check* find_check(const VerifyReport& r, const std::string& prefix) {
  for (const auto& c : r.checks)
    if (c.name.rfind(prefix, 0) == 0) return &c;
  return nullptr;
}

}  // namespace

TEST(FitVerify, DeltaRobotAgrees) {
  const OcpDefinition def = delta_with_outputs();
  VerifyOptions opt;
  opt.perturbation = 1e-3;
  VerifyReport rep;
  std::string err;
  ASSERT_TRUE(run_verification(def, opt, &rep, &err)) << err;
  EXPECT_TRUE(rep.ok()) << rep.text();
  EXPECT_GE(rep.checks.size(), 9u) << rep.text();
}

TEST(FitVerify, ChainOfMassesAgrees) {
  for (int nm : {3, 4}) {
    const OcpDefinition def = problems::chain(nm);
    VerifyOptions opt;
    opt.x0 = problems::chain_x0(nm);
    VerifyReport rep;
    std::string err;
    ASSERT_TRUE(run_verification(def, opt, &rep, &err)) << err;
    EXPECT_TRUE(rep.ok()) << rep.text();
  }
}

// A test double of the solver outputs with one wrong Jacobian entry (and, in
// turn, a wrong GN block, cost, gradient and optimal control) must fail.
TEST(FitVerify, CorruptedSolverOutputsFail) {
  const OcpDefinition def = delta_with_outputs();
  VerifyOptions opt;
  SolverOutputs good;
  std::string err;
  ASSERT_TRUE(collect_solver_outputs(def, opt, &good, &err)) << err;
  VerifyOptions terms_only = opt;
  terms_only.compare_optimum = false;
  VerifyReport rep;
  ASSERT_TRUE(verify_solver_outputs(def, terms_only, good, &rep, &err)) << err;
  ASSERT_TRUE(rep.ok()) << rep.text();

  {  // a nonlinear row (c1) of J_5, relative error 1e-7
    SolverOutputs bad = good;
    const int row = static_cast<int>(bad.J[5].rows()) - 3;
    bad.J[5](row, 0) *= 1.0 + 1e-7;
    ASSERT_NE(bad.J[5](row, 0), 0.0);
    ASSERT_TRUE(verify_solver_outputs(def, terms_only, bad, &rep, &err)) << err;
    EXPECT_FALSE(rep.ok()) << rep.text();
    const Check* c = find_check(rep, "Jacobians");
    ASSERT_NE(c, nullptr);
    EXPECT_FALSE(c->pass);
    EXPECT_NE(c->where.find("stage 5"), std::string::npos) << c->where;
  }
  {  // the transposed Jacobian of the terminal stage in a linear row
    SolverOutputs bad = good;
    bad.J[def.N](0, 3) = 0.0;
    ASSERT_TRUE(verify_solver_outputs(def, terms_only, bad, &rep, &err)) << err;
    EXPECT_FALSE(find_check(rep, "Jacobians")->pass) << rep.text();
  }
  {  // GN block
    SolverOutputs bad = good;
    bad.Q[2](1, 1) *= 1.0 + 1e-8;
    ASSERT_TRUE(verify_solver_outputs(def, terms_only, bad, &rep, &err)) << err;
    EXPECT_FALSE(find_check(rep, "Gauss-Newton")->pass) << rep.text();
    EXPECT_TRUE(find_check(rep, "Jacobians")->pass) << rep.text();
  }
  {  // cost and gradient
    SolverOutputs bad = good;
    bad.cost *= 1.0 + 1e-9;
    bad.q[0](4) += 1e-6 * (1.0 + std::abs(bad.q[0](4)));
    ASSERT_TRUE(verify_solver_outputs(def, terms_only, bad, &rep, &err)) << err;
    EXPECT_FALSE(find_check(rep, "cost at the check point")->pass) << rep.text();
    EXPECT_FALSE(find_check(rep, "gradients")->pass) << rep.text();
  }
  {  // optimal controls off by 1e-4 at one stage: the Ceres solve must notice
    SolverOutputs bad = good;
    bad.U_opt(1, 3) += 1e-4 * std::max(1.0, bad.U_opt.cwiseAbs().maxCoeff());
    ASSERT_TRUE(verify_solver_outputs(def, opt, bad, &rep, &err)) << err;
    EXPECT_FALSE(rep.ok()) << rep.text();
    const Check* c = find_check(rep, "optimal controls");
    ASSERT_NE(c, nullptr) << rep.text();
    EXPECT_FALSE(c->pass) << rep.text();
    EXPECT_TRUE(find_check(rep, "optimal cost")->pass) << rep.text();
  }
  {  // sizes are checked, not trusted
    SolverOutputs bad = good;
    bad.J.pop_back();
    EXPECT_FALSE(verify_solver_outputs(def, terms_only, bad, &rep, &err));
    EXPECT_NE(err.find("N + 1"), std::string::npos) << err;
  }
}

TEST(FitVerify, OcpFileRoundTripAndBadInput) {
  OcpDefinition def;
  std::string err;
  EXPECT_FALSE(parse_ocp_json("{\"N\": \"twenty\"}", "bad.json", &def, &err));
  EXPECT_NE(err.find("bad.json: N"), std::string::npos) << err;
  const OcpDefinition d = problems::chain(3);
  ASSERT_TRUE(parse_ocp_json(to_json(d), "chain.json", &def, &err)) << err;
  EXPECT_EQ(def.N, d.N);
  VerifyOptions opt;
  opt.x0 = {1.0, 2.0};  // wrong size
  VerifyReport rep;
  EXPECT_FALSE(run_verification(def, opt, &rep, &err));
  EXPECT_NE(err.find("x0: expected 12 values"), std::string::npos) << err;
}
