// check_ocp / validate_estimate / the benchmark problems.
#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <string>

#include "liftmpc/ocp_validate.hpp"
#include "liftmpc/problems.hpp"
#include "liftmpc/registry.hpp"

using namespace liftmpc;
namespace pb = liftmpc::problems;

namespace {

const double kNaN = std::numeric_limits<double>::quiet_NaN();
const double kInf = std::numeric_limits<double>::infinity();

OcpDefinition delta() { return pb::delta_robot(IntegratorScheme::EXACT_LIFTED, 4, 1); }

/// True when some error has exactly `field` and a reason containing `reason_part`.
bool has_error(const std::vector<ValidationError>& errs, const std::string& field, const std::string& reason_part = "") {
  for (const auto& e : errs)
    if (e.field == field && e.reason.find(reason_part) != std::string::npos) return true;
  return false;
}

::testing::AssertionResult rejected_with(const OcpDefinition& d, const std::string& field,
                                         const std::string& reason_part = "") {
  const OcpCheck c = check_ocp(d);
  if (c.ok()) return ::testing::AssertionFailure() << "accepted; expected an error on " << field;
  if (!has_error(c.errors, field, reason_part))
    return ::testing::AssertionFailure() << "no error '" << field << ": ..." << reason_part << "...'; got: "
                                         << format_errors(c.errors);
  return ::testing::AssertionSuccess();
}

::testing::AssertionResult accepted(const OcpDefinition& d) {
  const OcpCheck c = check_ocp(d);
  if (!c.ok()) return ::testing::AssertionFailure() << format_errors(c.errors);
  return ::testing::AssertionSuccess();
}

}  // namespace

// ------------------------------------------------------------------ benchmark problems

TEST(Problems, DeltaRobotVariantsPassValidation) {
  const struct { IntegratorScheme s; int S, Ns; } v[] = {
      {IntegratorScheme::STANDARD, 4, 1},          {IntegratorScheme::EXACT_LIFTED, 4, 1},
      {IntegratorScheme::SIMPLIFIED_NEWTON, 4, 1}, {IntegratorScheme::SINGLE_NEWTON, 4, 1},
      {IntegratorScheme::STANDARD, 3, 2},          {IntegratorScheme::EXACT_LIFTED, 3, 2},
      {IntegratorScheme::INEXACT_REUSE, 3, 2},     {IntegratorScheme::SIMPLIFIED_NEWTON, 3, 2},
      {IntegratorScheme::SINGLE_NEWTON, 3, 2}};
  for (const auto& x : v) {
    const OcpCheck c = check_ocp(pb::delta_robot(x.s, x.S, x.Ns));
    ASSERT_TRUE(c.ok()) << to_string(x.s) << " S=" << x.S << ": " << format_errors(c.errors);
    EXPECT_EQ(c.dims.nx, 18);
    EXPECT_EQ(c.dims.nz, 3);
    EXPECT_EQ(c.dims.nu, 3);
    EXPECT_EQ(c.dims.np, 8);
    EXPECT_EQ(c.dims.ny, 18);
    EXPECT_EQ(c.dims.ny_N, 9);
    EXPECT_EQ(c.dims.N, 20);
  }
}

TEST(Problems, DeltaRobotMatchesSpecAndModelDefaults) {
  const std::array<double, 3> pref = {0.05, 0.05, -0.55};
  const OcpDefinition d = pb::delta_robot(IntegratorScheme::SINGLE_NEWTON, 3, 2, pref);
  EXPECT_EQ(d.N, 20);
  EXPECT_DOUBLE_EQ(d.Ts, 0.02);
  EXPECT_EQ(d.integrator.newton_iterations, 5);
  auto info = model_info("delta_robot");
  ASSERT_TRUE(info);
  const auto defaults = info->default_parameters();
  ASSERT_EQ(d.model_parameters.size(), defaults.size());
  for (int i = 0; i < 5; ++i) EXPECT_EQ(d.model_parameters[i], defaults[i]) << info->parameters[i].name;
  for (int i = 0; i < 3; ++i) EXPECT_EQ(d.model_parameters[info->parameter_index(std::string("p_ref_") + "xyz"[i])], pref[i]);
  // T_eq = m g l_arm / 3 from the model's own defaults.
  const double Teq = defaults[info->parameter_index("m")] * defaults[info->parameter_index("g")] *
                     defaults[info->parameter_index("l_arm")] / 3.0;
  EXPECT_NEAR(Teq, 0.0327, 1e-12);
  // The stage residual at (equilibrium at p_ref, u = 0) must vanish: y = Vx x + Vu u - yref.
  std::vector<double> x = pb::delta_robot_equilibrium_state();
  for (int i = 0; i < 3; ++i) x[3 + i] = pref[i];
  const auto& c = d.cost;
  for (int r = 0; r < c.Vx.rows; ++r) {
    double y = -c.yref[r];
    for (int j = 0; j < 18; ++j) y += c.Vx(r, j) * x[j];
    EXPECT_NEAR(y, 0.0, 1e-15) << "row " << r;
  }
  // Weights of the spec, in residual order p(3), v(6), T(3), I(3), u(3).
  const double w[18] = {1e4, 1e4, 1e4, .1, .1, .1, .1, .1, .1, 1, 1, 1, 1e2, 1e2, 1e2, 1e-3, 1e-3, 1e-3};
  for (int i = 0; i < 18; ++i) EXPECT_EQ(c.W(i, i), w[i]);
  // Position rows select p (x[3..5]), T rows select x[12..14], u rows select u.
  EXPECT_EQ(c.Vx(0, 3), 1.0);
  EXPECT_EQ(c.Vx(9, 12), 1.0);
  EXPECT_EQ(c.Vu(15, 0), 1.0);
  EXPECT_EQ(c.W_N(0, 0), 1e4);
  EXPECT_EQ(c.W_N(8, 8), 0.1);
  EXPECT_EQ(c.yref_N[2], pref[2]);
  // Torque bounds on stages 1..N-1 and N, control bounds.
  EXPECT_EQ(d.constraints.x.idx, (std::vector<int32_t>{12, 13, 14}));
  EXPECT_EQ(d.constraints.x_N.idx, (std::vector<int32_t>{12, 13, 14}));
  EXPECT_EQ(d.constraints.x.upper[0], 0.5);
  EXPECT_EQ(d.constraints.u.lower[2], -20.0);
  EXPECT_EQ(info->state_names[12].substr(0, 1), "T");
}

TEST(Problems, DeltaRobotEquilibriumIsAnEquilibriumOfTheModel) {
  std::string err;
  auto m = create_model("delta_robot", {}, &err);
  ASSERT_TRUE(m) << err;
  const auto x = pb::delta_robot_equilibrium_state();
  ASSERT_EQ(static_cast<int>(x.size()), m->nx());
  EXPECT_NEAR(x[5], -0.565685424949238, 1e-15);
  std::vector<double> xdot(m->nx(), 0.0), z(m->nz(), 0.144514948405001), u(m->nu(), 0.0), f(m->nk());
  m->residual(xdot.data(), x.data(), z.data(), u.data(), m->parameters().data(), f.data());
  for (int i = 0; i < m->nk(); ++i) EXPECT_NEAR(f[i], 0.0, 1e-9) << "f[" << i << "]";
}

TEST(Problems, DeltaRobotTargets) {
  const auto t = pb::delta_robot_targets();
  ASSERT_EQ(t.size(), 4u);
  EXPECT_EQ(t[0], (std::array<double, 3>{0.05, 0.05, -0.55}));
  EXPECT_EQ(t[3][2], -0.565685);
  for (const auto& p : t) EXPECT_TRUE(accepted(pb::delta_robot(IntegratorScheme::EXACT_LIFTED, 4, 1, p)));
}

TEST(Problems, ChainPassesValidationWithSpecDimensions) {
  for (int nm = 3; nm <= 5; ++nm) {
    const OcpDefinition d = pb::chain(nm);
    const OcpCheck c = check_ocp(d);
    ASSERT_TRUE(c.ok()) << nm << ": " << format_errors(c.errors);
    const int nx = 6 * (nm - 1);
    EXPECT_EQ(c.dims.nx, nx);
    EXPECT_EQ(c.dims.nz, 0);
    EXPECT_EQ(c.dims.nu, 3);
    EXPECT_EQ(c.dims.ny, nx + 3);
    EXPECT_EQ(c.dims.ny_N, nx);
    EXPECT_EQ(c.dims.N, 15);
    EXPECT_DOUBLE_EQ(d.Ts, 0.25);
    EXPECT_EQ(pb::chain_x0(nm).size(), static_cast<std::size_t>(nx));
    EXPECT_EQ(d.x_init, pb::chain_xref(nm));
    EXPECT_EQ(d.u_init, (std::vector<double>{0, 0, 0}));
    // Wall on the y coordinate of every moving point; upper is +inf.
    ASSERT_EQ(d.constraints.x.idx.size(), static_cast<std::size_t>(nm - 1));
    auto info = model_info("chain");
    for (std::size_t j = 0; j < d.constraints.x.idx.size(); ++j) {
      EXPECT_EQ(c.model->info().state_names[d.constraints.x.idx[j]], "py" + std::to_string(j + 1));
      EXPECT_EQ(d.constraints.x.lower[j], -0.01);
      EXPECT_TRUE(std::isinf(d.constraints.x.upper[j]));
    }
    // Cost is zero at (xref, 0); W = diag(1e-2, ..., 1, 1, 1).
    const auto xr = pb::chain_xref(nm);
    for (int r = 0; r < nx + 3; ++r) {
      double y = -d.cost.yref[r];
      for (int j = 0; j < nx; ++j) y += d.cost.Vx(r, j) * xr[j];
      EXPECT_EQ(y, 0.0);
      EXPECT_EQ(d.cost.W(r, r), r < nx ? 1e-2 : 1.0);
    }
    EXPECT_EQ(d.cost.W_N(0, 0), 1e-2);
    // Physical parameters equal the registry's defaults (nm set).
    for (int i = 1; i < info->np(); ++i) EXPECT_EQ(d.model_parameters[i], info->parameters[i].default_value);
    EXPECT_EQ(d.model_parameters[0], nm);
  }
  EXPECT_DOUBLE_EQ(pb::chain_reference_cost(4), 0.38152128571);
  EXPECT_THROW(pb::chain(7), std::invalid_argument);
}

TEST(Problems, ChainInitialStateIsConsistentWithTheSpringGeometry) {
  // x0 is a rest position of the chain with the end at ~(0, 1.5, *): every point lies in x = 0
  // and the distances between consecutive points are positive and comparable.
  for (int nm = 3; nm <= 5; ++nm) {
    const auto x0 = pb::chain_x0(nm);
    double prev[3] = {0, 0, 0};
    for (int i = 0; i < nm - 1; ++i) {
      const double* p = &x0[6 * i];
      EXPECT_EQ(p[0], 0.0);
      const double d = std::hypot(p[0] - prev[0], p[1] - prev[1], p[2] - prev[2]);
      EXPECT_GT(d, 0.3);
      EXPECT_LT(d, 1.0);
      for (int k = 0; k < 3; ++k) prev[k] = p[k];
    }
  }
}

// ------------------------------------------------------------------ rejections

TEST(CheckOcp, UnknownModel) {
  OcpDefinition d = delta();
  d.model = "delta_robto";
  EXPECT_TRUE(rejected_with(d, "model", "unknown model 'delta_robto'"));
  EXPECT_TRUE(rejected_with(d, "model", "delta_robot"));  // lists the known ones
  EXPECT_FALSE(check_ocp(d).model);
}

TEST(CheckOcp, BadModelParameters) {
  OcpDefinition d = delta();
  d.model_parameters[2] = kNaN;
  EXPECT_TRUE(rejected_with(d, "model_parameters[2]", "not finite"));
  d.model_parameters[2] = -1.0;
  EXPECT_TRUE(rejected_with(d, "model_parameters[2]", "range"));
  d.model_parameters.resize(3);
  EXPECT_TRUE(rejected_with(d, "model_parameters", "expected 0 (defaults) or 8"));
  OcpDefinition c = pb::chain(4);
  c.model_parameters[0] = 3.5;
  EXPECT_TRUE(rejected_with(c, "model_parameters[0]", "integer"));
  c.model_parameters[0] = 1e9;
  EXPECT_TRUE(rejected_with(c, "model_parameters[0]", "range"));
}

TEST(CheckOcp, DefaultParametersAreAccepted) {
  OcpDefinition d = delta();
  d.model_parameters.clear();
  EXPECT_TRUE(accepted(d));
}

TEST(CheckOcp, Horizon) {
  OcpDefinition d = delta();
  d.N = 0;
  EXPECT_TRUE(rejected_with(d, "N", "1..2000"));
  d.N = -5;
  EXPECT_TRUE(rejected_with(d, "N"));
  d.N = 10000000;
  EXPECT_TRUE(rejected_with(d, "N", "got 10000000"));
  d.N = 1;  // yref of ny values is still fine; x bounds apply to no stage
  EXPECT_TRUE(accepted(d));
}

TEST(CheckOcp, ParametersAdmittingNoConsistentConfiguration) {
  // Delta robot: each parameter inside its range, but the default reference (the central
  // equilibrium of l = 0.6) is out of reach of l = 0.3, l_arm = 0.2.
  OcpDefinition d = delta();
  d.model_parameters[0] = 0.3;
  EXPECT_TRUE(rejected_with(d, "model_parameters", "admits no consistent configuration with l = 0.3, l_arm = 0.2"));
  // A reachable reference for l = 0.3, but x_init is a pose of l = 0.6.
  d.model_parameters[7] = -0.2;
  EXPECT_TRUE(rejected_with(d, "x_init", "not a consistent configuration of the delta robot with l = 0.3"));
  // Without x_init: accepted (the first estimate's x0 is the initial guess).
  d.x_init.clear();
  EXPECT_TRUE(accepted(d));
  // The pendulum: x_init off the rod of length L.
  OcpDefinition p;
  p.id = "pendulum";
  p.model = "pendulum";
  p.N = 10;
  p.Ts = 0.05;
  p.cost.outputs = {"px", "py"};
  p.cost.W = Matrix::identity(2);
  p.x_init = {0.0, -1.0, 0.0, 0.0};
  EXPECT_TRUE(accepted(p));
  p.model_parameters = {1.0, 2.0, 9.81};
  EXPECT_TRUE(rejected_with(p, "x_init", "not a consistent configuration of the pendulum with L = 2: |(px, py)| = 1"));
  p.x_init = {0.0, -2.0005, 0.0, 0.0};  // a few digits off: inside the tolerance
  EXPECT_TRUE(accepted(p));
}

TEST(CheckOcp, SamplingTime) {
  OcpDefinition d = delta();
  for (double ts : {0.0, -0.02}) {
    d.Ts = ts;
    EXPECT_TRUE(rejected_with(d, "Ts", "> 0"));
  }
  d.Ts = kNaN;
  EXPECT_TRUE(rejected_with(d, "Ts", "not finite (nan)"));
  d.Ts = kInf;
  EXPECT_TRUE(rejected_with(d, "Ts", "not finite (inf)"));
  // Far outside a physical range (OcpLimits::kMinTs, kMaxTs), on both sides.
  for (double ts : {1e5, 1e300, 5e-10, 1e-300, 4.9e-324}) {
    d.Ts = ts;
    EXPECT_TRUE(rejected_with(d, "Ts", "must be in [1e-09, 10000] s, got ")) << ts;
  }
  for (double ts : {OcpLimits::kMinTs, OcpLimits::kMaxTs, 0.02}) {
    d.Ts = ts;
    EXPECT_TRUE(accepted(d)) << ts;
  }
}

TEST(CheckOcp, SamplePeriod) {
  OcpDefinition d = delta();
  for (double sp : {0.0, OcpLimits::kMinTs, 0.02, OcpLimits::kMaxTs}) {
    d.sample_period = sp;
    EXPECT_TRUE(accepted(d)) << sp;
  }
  d.sample_period = kNaN;
  EXPECT_TRUE(rejected_with(d, "sample_period", "not finite (nan)"));
  d.sample_period = -kInf;
  EXPECT_TRUE(rejected_with(d, "sample_period", "not finite (-inf)"));
  for (double sp : {-0.02, 1e5, 5e-10, 4.9e-324}) {
    d.sample_period = sp;
    EXPECT_TRUE(rejected_with(d, "sample_period", "must be 0 (not declared) or in [1e-09, 10000] s, got ")) << sp;
  }
}

TEST(CheckOcp, Integrator) {
  OcpDefinition d = delta();
  d.integrator.stages = 7;
  EXPECT_TRUE(rejected_with(d, "integrator.stages", "1..4, got 7"));
  d.integrator.stages = 0;
  EXPECT_TRUE(rejected_with(d, "integrator.stages"));
  d = delta();
  d.integrator.scheme = IntegratorScheme::SINGLE_NEWTON;
  for (int S : {1, 3, 4}) {
    d.integrator.stages = S;
    EXPECT_TRUE(accepted(d)) << "S = " << S;
  }
  d.integrator.stages = 2;
  EXPECT_TRUE(rejected_with(d, "integrator.stages", "single Newton"));
  d.integrator.scheme = IntegratorScheme::SIMPLIFIED_NEWTON;  // S = 2 is fine for the others
  EXPECT_TRUE(accepted(d));
  d = delta();
  d.integrator.steps = 0;
  EXPECT_TRUE(rejected_with(d, "integrator.steps"));
  d.integrator.steps = 101;
  EXPECT_TRUE(rejected_with(d, "integrator.steps"));
  d = delta();
  d.integrator.newton_iterations = 0;
  EXPECT_TRUE(rejected_with(d, "integrator.newton_iterations"));
  d = delta();
  d.integrator.scheme = static_cast<IntegratorScheme>(9);
  EXPECT_TRUE(rejected_with(d, "integrator.scheme", "invalid value 9"));
}

TEST(CheckOcp, NonFiniteWeightIsNamedWithItsIndex) {
  OcpDefinition d = delta();
  d.cost.W(3, 4) = kNaN;
  d.cost.W(4, 3) = kNaN;
  EXPECT_TRUE(rejected_with(d, "cost.W[3,4]", "not finite (nan)"));
  EXPECT_TRUE(rejected_with(d, "cost.W[4,3]", "not finite (nan)"));
  d = delta();
  d.cost.W_N(0, 0) = kInf;
  EXPECT_TRUE(rejected_with(d, "cost.W_N[0,0]", "not finite (inf)"));
  d = delta();
  d.cost.Vx(2, 5) = -kInf;
  EXPECT_TRUE(rejected_with(d, "cost.Vx[2,5]", "not finite (-inf)"));
  d = delta();
  d.cost.yref[7] = kNaN;
  EXPECT_TRUE(rejected_with(d, "cost.yref[7]", "not finite"));
}

TEST(CheckOcp, WeightShape) {
  OcpDefinition d = delta();
  d.cost.W = Matrix::identity(3);
  EXPECT_TRUE(rejected_with(d, "cost.W", "expected 18x18"));
  d = delta();
  d.cost.W.data.pop_back();
  EXPECT_TRUE(rejected_with(d, "cost.W", "data has 323 values, expected rows*cols = 324"));
  d = delta();
  d.cost.W_N = Matrix::identity(18);
  EXPECT_TRUE(rejected_with(d, "cost.W_N", "expected 9x9"));
  d = delta();
  d.cost.W.rows = -1;
  EXPECT_TRUE(rejected_with(d, "cost.W", "negative"));
}

TEST(CheckOcp, WeightSymmetryAndDefiniteness) {
  OcpDefinition d = delta();
  d.cost.W(0, 1) = 1.0;
  EXPECT_TRUE(rejected_with(d, "cost.W", "not symmetric"));
  d.cost.W(1, 0) = 1.0 * (1 + 1e-14);  // within the relative tolerance
  EXPECT_TRUE(accepted(d));
  d = delta();
  d.cost.W(17, 17) = -1e-3;
  EXPECT_TRUE(rejected_with(d, "cost.W", "not positive semidefinite"));
  d = delta();
  d.cost.W(17, 17) = 0.0;  // semidefinite is allowed
  EXPECT_TRUE(accepted(d));
  // Indefinite with a positive diagonal: [[1, 2], [2, 1]] block.
  d = delta();
  d.cost.W(3, 3) = 1.0;
  d.cost.W(4, 4) = 1.0;
  d.cost.W(3, 4) = d.cost.W(4, 3) = 2.0;
  EXPECT_TRUE(rejected_with(d, "cost.W", "smallest eigenvalue -0.99"));
}

TEST(CheckOcp, LinearCostShapes) {
  OcpDefinition d = delta();
  d.cost.Vx = Matrix(18, 17);
  EXPECT_TRUE(rejected_with(d, "cost.Vx", "expected 18 columns"));
  d = delta();
  d.cost.Vu = Matrix(17, 3);
  EXPECT_TRUE(rejected_with(d, "cost.Vu", "expected 18x3"));
  d = delta();
  d.cost.Vu = Matrix();
  EXPECT_TRUE(rejected_with(d, "cost.Vu", "expected 18x3"));
  d = delta();
  d.cost.Vx_N = Matrix(9, 3);
  EXPECT_TRUE(rejected_with(d, "cost.Vx_N", "expected 18 columns"));
}

TEST(CheckOcp, ReferenceSizes) {
  OcpDefinition d = delta();
  d.cost.yref.assign(5, 0.0);
  EXPECT_TRUE(rejected_with(d, "cost.yref", "expected 0 or 18 (ny) or 360 (N * ny) values, got 5"));
  d.cost.yref.assign(20 * 18, 0.0);
  EXPECT_TRUE(accepted(d));
  d.cost.yref.clear();
  EXPECT_TRUE(accepted(d));
  d.cost.yref_N.assign(18, 0.0);
  EXPECT_TRUE(rejected_with(d, "cost.yref_N", "expected 0 or 9"));
}

TEST(CheckOcp, NonlinearOutputs) {
  OcpDefinition d = delta();
  d.cost.outputs = {"c1", "c2"};
  EXPECT_TRUE(rejected_with(d, "cost.W", "expected 20x20"));
  std::vector<double> w(20, 1.0);
  d.cost.W = Matrix::diagonal(w);
  d.cost.yref.assign(20, 0.0);
  const OcpCheck ok = check_ocp(d);
  EXPECT_TRUE(ok.ok()) << format_errors(ok.errors);
  EXPECT_EQ(ok.dims.ny, 20);
  d.cost.outputs[1] = "pq";
  EXPECT_TRUE(rejected_with(d, "cost.outputs[1]", "unknown output 'pq'"));

  // Terminal outputs must not depend on u (the pendulum's output "F" does).
  OcpDefinition p;
  p.id = "pend";
  p.model = "pendulum";
  p.cost.outputs = {"px", "F"};
  p.cost.W = Matrix::identity(2);
  p.cost.outputs_N = {"px"};
  p.cost.W_N = Matrix::identity(1);
  const OcpCheck pc = check_ocp(p);
  EXPECT_TRUE(pc.ok()) << format_errors(pc.errors);
  EXPECT_EQ(cost_ny(p.cost, pc.model->info()), 2);
  EXPECT_EQ(cost_ny_N(p.cost, pc.model->info()), 1);
  p.cost.outputs_N = {"px", "F"};
  p.cost.W_N = Matrix::identity(2);
  EXPECT_TRUE(rejected_with(p, "cost.outputs_N[1]", "depends on u"));
  EXPECT_EQ(cost_ny_N(p.cost, pc.model->info()), -1);
}

TEST(CheckOcp, EmptyCostNeedsRegularization) {
  OcpDefinition d = delta();
  d.cost = CostDefinition{};
  EXPECT_TRUE(accepted(d));  // default hessian_regularization 1e-10 > 0
  d.options.hessian_regularization = 0;
  EXPECT_TRUE(rejected_with(d, "cost", "empty"));
}

TEST(CheckOcp, BoundOrderAndIndices) {
  OcpDefinition d = delta();
  d.constraints.u.lower[1] = 3;
  d.constraints.u.upper[1] = 2;
  EXPECT_TRUE(rejected_with(d, "constraints.u.lower[1]", "greater than upper (3 > 2)"));
  d = delta();
  d.constraints.x.idx[0] = 18;
  EXPECT_TRUE(rejected_with(d, "constraints.x.idx[0]", "out of range: 18 not in 0..17"));
  d.constraints.x.idx[0] = -1;
  EXPECT_TRUE(rejected_with(d, "constraints.x.idx[0]", "out of range"));
  d = delta();
  d.constraints.x_N.idx[2] = 12;
  EXPECT_TRUE(rejected_with(d, "constraints.x_N.idx[2]", "duplicate of idx[0]"));
  d = delta();
  d.constraints.u.idx[0] = 3;
  EXPECT_TRUE(rejected_with(d, "constraints.u.idx[0]", "nu = 3"));
  d = delta();
  d.constraints.x.lower.pop_back();
  EXPECT_TRUE(rejected_with(d, "constraints.x.lower", "expected 3 values"));
  d = delta();
  d.constraints.x.upper[1] = kNaN;
  EXPECT_TRUE(rejected_with(d, "constraints.x.upper[1]", "nan"));
  d = delta();
  d.constraints.x.lower[0] = kInf;
  EXPECT_TRUE(rejected_with(d, "constraints.x.lower[0]", "no value can satisfy"));
}

TEST(CheckOcp, InfiniteBoundsMeanNoBound) {
  OcpDefinition d = delta();
  d.constraints.x.lower = {-kInf, -1e20, -1e30};
  d.constraints.x.upper = {kInf, 1e20, 0.5};
  EXPECT_TRUE(accepted(d));
}

TEST(CheckOcp, GeneralConstraints) {
  OcpDefinition d = delta();
  d.constraints.D = Matrix(2, 21);
  d.constraints.D(0, 3) = 1.0;
  d.constraints.D(1, 19) = 1.0;
  d.constraints.lower_D = {-1, -kInf};
  d.constraints.upper_D = {1, 5};
  EXPECT_TRUE(accepted(d));
  d.constraints.D = Matrix(2, 18);
  EXPECT_TRUE(rejected_with(d, "constraints.D", "expected 21 columns (nx + nu)"));
  d.constraints.D = Matrix(2, 21);
  d.constraints.upper_D = {1};
  EXPECT_TRUE(rejected_with(d, "constraints.upper_D", "expected 2 values"));
  d.constraints.upper_D = {1, -2};
  d.constraints.lower_D = {-1, 0};
  EXPECT_TRUE(rejected_with(d, "constraints.lower_D[1]", "greater than upper (0 > -2)"));
  d.constraints.D = Matrix();
  EXPECT_TRUE(rejected_with(d, "constraints.lower_D", "without constraints.D"));
}

TEST(CheckOcp, Options) {
  OcpDefinition d = delta();
  d.options.max_sqp_iterations = 0;
  EXPECT_TRUE(rejected_with(d, "options.max_sqp_iterations"));
  d = delta();
  d.options.sqp_tolerance = kNaN;
  EXPECT_TRUE(rejected_with(d, "options.sqp_tolerance"));
  d.options.sqp_tolerance = 0;
  EXPECT_TRUE(rejected_with(d, "options.sqp_tolerance"));
  d = delta();
  d.options.max_qp_iterations = 100001;
  EXPECT_TRUE(rejected_with(d, "options.max_qp_iterations"));
  d = delta();
  d.options.hessian_regularization = -1;
  EXPECT_TRUE(rejected_with(d, "options.hessian_regularization"));
  d = delta();
  d.options.mode = static_cast<SolverMode>(3);
  EXPECT_TRUE(rejected_with(d, "options.mode"));
}

TEST(CheckOcp, InitialGuesses) {
  OcpDefinition d = delta();
  d.x_init.resize(5);
  EXPECT_TRUE(rejected_with(d, "x_init", "expected 0 or 18"));
  d = delta();
  d.x_init[4] = kNaN;
  EXPECT_TRUE(rejected_with(d, "x_init[4]", "not finite"));
  d = delta();
  d.u_init = {1, 2};
  EXPECT_TRUE(rejected_with(d, "u_init", "expected 0 or 3"));
  d.u_init.clear();
  d.x_init.clear();
  EXPECT_TRUE(accepted(d));
}

TEST(CheckOcp, Id) {
  OcpDefinition d = delta();
  d.id = "";
  EXPECT_TRUE(rejected_with(d, "id", "empty"));
  d.id = std::string(300, 'a');
  EXPECT_TRUE(rejected_with(d, "id", "longer than " + std::to_string(kMaxIdLength) + " characters (300)"));
  d.id = std::string(kMaxIdLength + 1, 'a');
  EXPECT_TRUE(rejected_with(d, "id", "longer than"));
  d.id = std::string(kMaxIdLength, 'a');
  EXPECT_TRUE(accepted(d));
  d.id = "robot\n1";
  EXPECT_TRUE(rejected_with(d, "id", "printable"));
  d.id = "cell-3/robot_1.arm";
  EXPECT_TRUE(accepted(d));
}

TEST(CheckOcp, AbsurdSizesAreRejectedWithoutCrashing) {
  // Memory estimate: the largest chain with the largest horizon and integrator.
  OcpDefinition d = pb::chain(4);
  d.model_parameters[0] = 20;
  d.cost = CostDefinition{};
  d.constraints = ConstraintsDefinition{};
  d.x_init.clear();
  d.N = OcpLimits::kMaxN;
  d.integrator.stages = 4;
  d.integrator.steps = 100;
  EXPECT_TRUE(rejected_with(d, "N", "too large"));
  MemorySizes big;  // the chain nm = 20: nx = 114, nu = 3
  big.N = 2000;
  big.S = 4;
  big.Ns = 100;
  big.nx = 114;
  big.nu = 3;
  big.riccati = true;
  EXPECT_GT(estimate_memory(big).total(), OcpLimits::kMaxMemoryBytes);
  MemorySizes delta_robot;  // the delta robot benchmark
  delta_robot.N = 20;
  delta_robot.S = 4;
  delta_robot.nx = 18;
  delta_robot.nz = 3;
  delta_robot.nu = 3;
  delta_robot.ny = 18;
  delta_robot.nbx = 3;
  EXPECT_LT(estimate_memory(delta_robot).total(), 1e7);
  // Claimed huge matrices without data: reported, nothing allocated from the claim.
  OcpDefinition h = delta();
  h.cost.W.rows = h.cost.W.cols = 2000000000;
  EXPECT_TRUE(rejected_with(h, "cost.W", "data has 324 values"));
  h = delta();
  h.cost.Vx.rows = 1 << 30;
  h.cost.Vx.cols = 1 << 30;
  EXPECT_TRUE(rejected_with(h, "cost.Vx", "data has"));
  // Many bad indices: the error list stays short.
  h = delta();
  h.constraints.u.idx.assign(100000, 99);
  h.constraints.u.lower.assign(100000, 0);
  h.constraints.u.upper.assign(100000, 1);
  const OcpCheck c = check_ocp(h);
  EXPECT_FALSE(c.ok());
  EXPECT_LT(c.errors.size(), 20u);
  EXPECT_TRUE(has_error(c.errors, "constraints.u.idx", "more invalid values"));
  // Too many cost rows.
  h = delta();
  h.cost.Vx = Matrix(5000, 18);
  h.cost.Vu = Matrix(5000, 3);
  EXPECT_TRUE(rejected_with(h, "cost.Vx", "more than 1000 rows"));
}

TEST(CheckOcp, MultipleErrorsAreReportedTogether) {
  OcpDefinition d = delta();
  d.N = 0;
  d.Ts = kNaN;
  d.cost.W(3, 4) = kNaN;
  d.constraints.u.lower[1] = 3;
  d.constraints.u.upper[1] = 2;
  d.integrator.stages = 7;
  const OcpCheck c = check_ocp(d);
  EXPECT_FALSE(c.ok());
  EXPECT_TRUE(has_error(c.errors, "N"));
  EXPECT_TRUE(has_error(c.errors, "Ts"));
  EXPECT_TRUE(has_error(c.errors, "cost.W[3,4]"));
  EXPECT_TRUE(has_error(c.errors, "constraints.u.lower[1]"));
  EXPECT_TRUE(has_error(c.errors, "integrator.stages"));
  const std::string s = format_errors(c.errors);
  EXPECT_NE(s.find("N: must be in 1..2000, got 0"), std::string::npos) << s;
  EXPECT_NE(s.find("; "), std::string::npos);
  // Without a model, the model-independent fields are still checked.
  d.model = "nope";
  const OcpCheck c2 = check_ocp(d);
  EXPECT_TRUE(has_error(c2.errors, "model"));
  EXPECT_TRUE(has_error(c2.errors, "N"));
  EXPECT_TRUE(has_error(c2.errors, "Ts"));
}

// ------------------------------------------------------------------ estimates

TEST(ValidateEstimate, AcceptsEveryDocumentedSize) {
  const OcpCheck c = check_ocp(delta());
  ASSERT_TRUE(c.ok());
  StateEstimate e;
  e.x0 = pb::delta_robot_equilibrium_state();
  EXPECT_TRUE(validate_estimate(e, c.dims).empty());
  for (std::size_t ny : {18u, 360u}) {
    e.yref.assign(ny, 0.1);
    EXPECT_TRUE(validate_estimate(e, c.dims).empty()) << ny;
  }
  e.yref_N.assign(9, 0.0);
  for (std::size_t np : {0u, 8u, 168u}) {
    e.parameters.assign(np, 0.1);
    EXPECT_TRUE(validate_estimate(e, c.dims).empty()) << np;
  }
}

TEST(ValidateEstimate, RejectsWrongSizesAndNonFiniteValues) {
  const OcpDimensions d = check_ocp(delta()).dims;
  StateEstimate e;
  e.x0.assign(3, 0.0);
  EXPECT_TRUE(has_error(validate_estimate(e, d), "x0", "expected 18 values (nx), got 3"));
  e.x0 = pb::delta_robot_equilibrium_state();
  e.x0[2] = kNaN;
  EXPECT_TRUE(has_error(validate_estimate(e, d), "x0[2]", "not finite (nan)"));
  e.x0[2] = 0;
  e.yref.assign(17, 0.0);
  EXPECT_TRUE(has_error(validate_estimate(e, d), "yref", "got 17"));
  e.yref.assign(18, 0.0);
  e.yref[4] = kInf;
  EXPECT_TRUE(has_error(validate_estimate(e, d), "yref[4]", "not finite (inf)"));
  e.yref.clear();
  e.yref_N.assign(18, 0.0);
  EXPECT_TRUE(has_error(validate_estimate(e, d), "yref_N", "expected 0 or 9"));
  e.yref_N.clear();
  e.parameters.assign(5, 0.0);
  EXPECT_TRUE(has_error(validate_estimate(e, d), "parameters", "expected 0 or 8 (np) or 168 ((N + 1) * np)"));
  e.parameters.assign(8, 0.0);
  e.parameters[1] = -kInf;
  EXPECT_TRUE(has_error(validate_estimate(e, d), "parameters[1]"));
  // Everything wrong at once: all reported.
  e.x0.clear();
  e.yref.assign(1, 0.0);
  EXPECT_EQ(validate_estimate(e, d).size(), 3u);
}
