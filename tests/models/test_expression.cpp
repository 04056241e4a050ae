// Expression models against the compiled ones: residual 1e-14 relative, Jacobians and
// directional derivatives 1e-12, outputs, parameter derivatives against central
// differences; no allocation in evaluation.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <random>

#include "alloc_counter.hpp"
#include "liftmpc/expression/expression_model.hpp"
#include "liftmpc/expression/reference_models.hpp"
#include "liftmpc/registry.hpp"

using namespace liftmpc;

namespace {

struct Case {
  const char* name;
  ModelDefinition def;
  std::string compiled;
  std::vector<double> compiled_params;  // empty = defaults
  std::vector<double> expr_params;
};

std::vector<Case> cases() {
  return {
      {"delta_robot", delta_robot_definition(), "delta_robot", {}, {}},
      {"chain3_explicit", chain_definition(3, EquationForm::EXPLICIT), "chain", {3, 0.03, 1.0, 0.033, 9.81}, {}},
      {"chain3_implicit", chain_definition(3, EquationForm::IMPLICIT), "chain", {3, 0.03, 1.0, 0.033, 9.81}, {}},
      {"chain4_explicit", chain_definition(4, EquationForm::EXPLICIT), "chain", {4, 0.03, 1.0, 0.033, 9.81}, {}},
      {"pendulum", pendulum_definition(), "pendulum", {}, {}},
  };
}

double inf_norm(const std::vector<double>& v) {
  double m = 0;
  for (double a : v) m = std::max(m, std::abs(a));
  return m;
}

struct Point {
  std::vector<double> xdot, x, z, u;
};

Point random_point(const Model& m, std::mt19937& rng) {
  std::uniform_real_distribution<double> d(-1.0, 1.0);
  Point p;
  p.xdot.resize(m.nx());
  p.x.resize(m.nx());
  p.z.resize(m.nz());
  p.u.resize(m.nu());
  for (auto* v : {&p.xdot, &p.x, &p.z, &p.u})
    for (double& a : *v) a = d(rng);
  return p;
}

class ExpressionVsCompiled : public ::testing::TestWithParam<int> {};

TEST_P(ExpressionVsCompiled, ResidualJacobianDirectionalOutputs) {
  const Case c = cases()[GetParam()];
  std::string err;
  auto em = ExpressionModel::create(c.def, c.expr_params, &err);
  ASSERT_TRUE(em) << err;
  auto cm = create_model(c.compiled, c.compiled_params, &err);
  ASSERT_TRUE(cm) << err;
  ASSERT_EQ(em->nx(), cm->nx());
  ASSERT_EQ(em->nz(), cm->nz());
  ASSERT_EQ(em->nu(), cm->nu());
  ASSERT_EQ(em->ny(), cm->ny());
  EXPECT_EQ(em->info().state_names, cm->info().state_names);
  EXPECT_EQ(em->info().output_uses_u, cm->info().output_uses_u);
  const int nk = em->nk(), nc = em->n_jac_cols(), ny = em->ny(), nx = em->nx(), nu = em->nu(), nz = em->nz();
  auto ews = em->make_workspace();
  auto cws = cm->make_workspace();
  std::mt19937 rng(1234 + GetParam());
  const std::vector<double>& pe = em->parameters();
  const std::vector<double>& pc = cm->parameters();
  for (int trial = 0; trial < 20; ++trial) {
    const Point P = random_point(*em, rng);
    std::vector<double> fe(nk), fc(nk), fj(nk), Je(nk * nc), Jc(nk * nc);
    em->residual(P.xdot.data(), P.x.data(), P.z.data(), P.u.data(), pe.data(), fe.data());
    cm->residual(P.xdot.data(), P.x.data(), P.z.data(), P.u.data(), pc.data(), fc.data());
    const double fs = std::max(1.0, inf_norm(fc));
    for (int r = 0; r < nk; ++r) EXPECT_NEAR(fe[r], fc[r], 1e-14 * fs) << c.name << " row " << r;
    em->residual_jacobian(P.xdot.data(), P.x.data(), P.z.data(), P.u.data(), pe.data(), fj.data(), Je.data(), *ews);
    cm->residual_jacobian(P.xdot.data(), P.x.data(), P.z.data(), P.u.data(), pc.data(), fc.data(), Jc.data(), *cws);
    const double js = std::max(1.0, inf_norm(Jc));
    for (int r = 0; r < nk; ++r) EXPECT_EQ(fj[r], fe[r]) << "residual_jacobian's f differs from residual's";
    for (int i = 0; i < nk * nc; ++i)
      ASSERT_NEAR(Je[i], Jc[i], 1e-12 * js) << c.name << " jac row " << i % nk << " col " << i / nk;
    // Directional derivatives with dense random seeds; also with some blocks absent.
    for (int variant = 0; variant < 3; ++variant) {
      const int ndir = variant == 0 ? 1 : (variant == 1 ? 11 : nc);
      std::uniform_real_distribution<double> d(-1.0, 1.0);
      std::vector<double> sxd(nx * ndir), sx(nx * ndir), sz(nz * ndir), su(nu * ndir);
      for (auto* v : {&sxd, &sx, &sz, &su})
        for (double& a : *v) a = d(rng);
      const double* dxd = variant == 2 ? nullptr : sxd.data();
      std::vector<double> dfe(nk * ndir), dfc(nk * ndir), f2(nk);
      em->residual_directional(P.xdot.data(), P.x.data(), P.z.data(), P.u.data(), pe.data(), ndir, dxd,
                               sx.data(), sz.data(), su.data(), f2.data(), dfe.data(), *ews);
      cm->residual_directional(P.xdot.data(), P.x.data(), P.z.data(), P.u.data(), pc.data(), ndir, dxd,
                               sx.data(), sz.data(), su.data(), fc.data(), dfc.data(), *cws);
      const double ds = std::max(1.0, inf_norm(dfc));
      for (int i = 0; i < nk * ndir; ++i) ASSERT_NEAR(dfe[i], dfc[i], 1e-12 * ds) << c.name << " dir " << i / nk;
      for (int r = 0; r < nk; ++r) EXPECT_EQ(f2[r], fe[r]);
    }
    if (ny > 0) {
      std::vector<double> ye(ny), yc(ny), yj(ny), Hye(ny * (nx + nu)), Hyc(ny * (nx + nu));
      em->outputs(P.x.data(), P.u.data(), pe.data(), ye.data());
      cm->outputs(P.x.data(), P.u.data(), pc.data(), yc.data());
      const double ys = std::max(1.0, inf_norm(yc));
      for (int r = 0; r < ny; ++r) EXPECT_NEAR(ye[r], yc[r], 1e-14 * ys);
      em->outputs_jacobian(P.x.data(), P.u.data(), pe.data(), yj.data(), Hye.data(), *ews);
      cm->outputs_jacobian(P.x.data(), P.u.data(), pc.data(), yc.data(), Hyc.data(), *cws);
      const double hs = std::max(1.0, inf_norm(Hyc));
      for (int i = 0; i < ny * (nx + nu); ++i) ASSERT_NEAR(Hye[i], Hyc[i], 1e-12 * hs);
    }
  }
}

TEST_P(ExpressionVsCompiled, ParameterDerivativesMatchCentralDifferences) {
  const Case c = cases()[GetParam()];
  std::string err;
  auto em = ExpressionModel::create(c.def, c.expr_params, &err);
  ASSERT_TRUE(em) << err;
  auto cm = create_model(c.compiled, c.compiled_params, &err);
  ASSERT_TRUE(cm) << err;
  const int nk = em->nk(), nc = em->n_jac_cols(), np = em->np(), ny = em->ny(), nx = em->nx(), nu = em->nu();
  const int shift = cm->np() - np;  // the compiled chain's structural nm comes first
  auto ws = em->make_workspace();
  std::mt19937 rng(99 + GetParam());
  const Point P = random_point(*em, rng);
  std::vector<double> p = em->parameters();
  std::vector<double> f(nk), J(nk * (nc + np)), Js(nk * nc), f2(nk);
  em->residual_jacobian_full(P.xdot.data(), P.x.data(), P.z.data(), P.u.data(), p.data(), f.data(), J.data(), *ws);
  em->residual_jacobian(P.xdot.data(), P.x.data(), P.z.data(), P.u.data(), p.data(), f2.data(), Js.data(), *ws);
  for (int i = 0; i < nk * nc; ++i) EXPECT_NEAR(J[i], Js[i], 1e-14 * std::max(1.0, std::abs(Js[i])));
  std::vector<double> pc = cm->parameters();
  for (int j = 0; j < np; ++j) {
    const double h = 1e-6 * std::max(1.0, std::abs(p[j]));
    std::vector<double> a = pc, b = pc, fa(nk), fb(nk);
    a[shift + j] += h;
    b[shift + j] -= h;
    cm->residual(P.xdot.data(), P.x.data(), P.z.data(), P.u.data(), a.data(), fa.data());
    cm->residual(P.xdot.data(), P.x.data(), P.z.data(), P.u.data(), b.data(), fb.data());
    for (int r = 0; r < nk; ++r) {
      const double fd = (fa[r] - fb[r]) / (2 * h);
      EXPECT_NEAR(J[(nc + j) * nk + r], fd, 1e-6 * std::max(1.0, std::abs(fd)))
          << c.name << " d f[" << r << "] / d " << em->info().parameters[j].name;
    }
  }
  if (ny > 0) {
    std::vector<double> y(ny), H(ny * (nx + nu + np));
    em->outputs_jacobian_full(P.x.data(), P.u.data(), p.data(), y.data(), H.data(), *ws);
    for (int j = 0; j < np; ++j) {
      const double h = 1e-6 * std::max(1.0, std::abs(p[j]));
      std::vector<double> a = pc, b = pc, ya(ny), yb(ny);
      a[shift + j] += h;
      b[shift + j] -= h;
      cm->outputs(P.x.data(), P.u.data(), a.data(), ya.data());
      cm->outputs(P.x.data(), P.u.data(), b.data(), yb.data());
      for (int r = 0; r < ny; ++r) {
        const double fd = (ya[r] - yb[r]) / (2 * h);
        EXPECT_NEAR(H[(nx + nu + j) * ny + r], fd, 1e-6 * std::max(1.0, std::abs(fd)));
      }
    }
  }
}

TEST_P(ExpressionVsCompiled, EvaluationDoesNotAllocate) {
  const Case c = cases()[GetParam()];
  std::string err;
  auto em = ExpressionModel::create(c.def, c.expr_params, &err);
  ASSERT_TRUE(em) << err;
  const int nk = em->nk(), nc = em->n_jac_cols();
  auto ws = em->make_workspace();
  std::mt19937 rng(7);
  const Point P = random_point(*em, rng);
  const std::vector<double>& p = em->parameters();
  std::vector<double> f(nk), J(nk * nc), df(nk * nc), seeds(nc * nc, 0.5), y(em->ny() + 1),
      H((em->ny() + 1) * (em->nx() + em->nu())), Jf(nk * (nc + em->np()));
  liftmpc::test::AllocationCounter counter;
  em->residual(P.xdot.data(), P.x.data(), P.z.data(), P.u.data(), p.data(), f.data());
  em->residual_jacobian(P.xdot.data(), P.x.data(), P.z.data(), P.u.data(), p.data(), f.data(), J.data(), *ws);
  em->residual_directional(P.xdot.data(), P.x.data(), P.z.data(), P.u.data(), p.data(), nc, seeds.data(),
                           seeds.data(), seeds.data(), seeds.data(), f.data(), df.data(), *ws);
  em->residual_jacobian_full(P.xdot.data(), P.x.data(), P.z.data(), P.u.data(), p.data(), f.data(), Jf.data(), *ws);
  em->outputs(P.x.data(), P.u.data(), p.data(), y.data());
  em->outputs_jacobian(P.x.data(), P.u.data(), p.data(), y.data(), H.data(), *ws);
  EXPECT_EQ(counter.count(), 0u);
}

// The lane layout (Model::residual_directional_lanes: 8 directions per chunk, interleaved)
// gives exactly what residual_directional gives for the same directions (the same products
// in the same order), at a new point and at the point of the last Jacobian; no allocation.
TEST_P(ExpressionVsCompiled, DirectionalLanesEqualDirectional) {
  const Case c = cases()[GetParam()];
  std::string err;
  auto em = ExpressionModel::create(c.def, c.expr_params, &err);
  ASSERT_TRUE(em) << err;
  ASSERT_TRUE(em->has_directional_lanes());
  const int nx = em->nx(), nz = em->nz(), nu = em->nu(), nk = em->nk(), nc = em->n_jac_cols();
  auto ws = em->make_workspace(), wl = em->make_workspace();
  std::mt19937 rng(5);
  std::uniform_real_distribution<double> U(-1.0, 1.0);
  const std::vector<double>& p = em->parameters();
  for (int nchunk = 1; nchunk <= 3; ++nchunk) {
    const int nd = 8 * nchunk;
    const Point P = random_point(*em, rng);
    std::vector<double> lanes(static_cast<std::size_t>(nchunk) * nc * 8), sxd(nx * nd), sx(nx * nd), sz(nz * nd + 1),
        su(nu * nd + 1);
    for (double& a : lanes) a = U(rng);
    for (int d = 0; d < nd; ++d)
      for (int v = 0; v < nc; ++v) {
        const double s = lanes[(static_cast<std::size_t>(d / 8) * nc + v) * 8 + d % 8];
        if (v < nx) sxd[d * nx + v] = s;
        else if (v < 2 * nx) sx[d * nx + v - nx] = s;
        else if (v < 2 * nx + nz) sz[d * nz + v - 2 * nx] = s;
        else su[d * nu + v - 2 * nx - nz] = s;
      }
    for (int at_jacobian = 0; at_jacobian < 2; ++at_jacobian) {
      std::vector<double> f(nk), fl(nk), df(nk * nd), dfl(static_cast<std::size_t>(nchunk) * nk * 8), J(nk * nc);
      if (at_jacobian)
        em->residual_jacobian(P.xdot.data(), P.x.data(), P.z.data(), P.u.data(), p.data(), f.data(), J.data(), *wl);
      em->residual_directional(P.xdot.data(), P.x.data(), P.z.data(), P.u.data(), p.data(), nd, sxd.data(), sx.data(),
                               nz ? sz.data() : nullptr, nu ? su.data() : nullptr, f.data(), df.data(), *ws);
      liftmpc::test::AllocationCounter counter;
      ASSERT_TRUE(em->residual_directional_lanes(P.xdot.data(), P.x.data(), P.z.data(), P.u.data(), p.data(), nchunk,
                                                 lanes.data(), fl.data(), dfl.data(), *wl));
      EXPECT_EQ(counter.count(), 0u);
      for (int r = 0; r < nk; ++r) EXPECT_EQ(fl[r], f[r]);
      for (int d = 0; d < nd; ++d)
        for (int r = 0; r < nk; ++r)
          ASSERT_EQ(dfl[(static_cast<std::size_t>(d / 8) * nk + r) * 8 + d % 8], df[d * nk + r])
              << "chunks " << nchunk << " direction " << d << " row " << r;
    }
  }
}

INSTANTIATE_TEST_SUITE_P(Models, ExpressionVsCompiled, ::testing::Range(0, 5),
                         [](const ::testing::TestParamInfo<int>& i) { return std::string(cases()[i.param].name); });

// A dense row over 40 states: more colors than tangent lanes and 45 directions (two
// directional chunks), checked against the exact derivatives of
// f_i = der(x_i) - (c_i * sum_j x_j^2 + u).
TEST(ExpressionCompile, DenseModelBeyondThirtyTwoColors) {
  ModelDefinition d;
  d.form = "explicit";
  d.controls = {"u"};
  std::string sum;
  for (int i = 0; i < 40; ++i) {
    d.states.push_back("x" + std::to_string(i));
    sum += (i ? " + x" : "x") + std::to_string(i) + "^2";
  }
  d.definitions = {"s = " + sum};
  for (int i = 0; i < 40; ++i) d.equations.push_back(std::to_string(i + 1) + "*s + u");
  std::string err;
  auto m = ExpressionModel::create(d, {}, &err);
  ASSERT_TRUE(m) << err;
  EXPECT_GT(m->program().residual_colors, expr::kMaxLanes);
  const int nx = 40, nk = 40, nc = m->n_jac_cols();
  std::vector<double> xd(nx), x(nx), f(nk), J(nk * nc);
  for (int i = 0; i < nx; ++i) xd[i] = 0.1 * i, x[i] = 0.05 * (i - 20);
  const double u = 0.3;
  double s = 0;
  for (double v : x) s += v * v;
  auto ws = m->make_workspace();
  m->residual_jacobian(xd.data(), x.data(), nullptr, &u, nullptr, f.data(), J.data(), *ws);
  for (int r = 0; r < nk; ++r) {
    EXPECT_NEAR(f[r], xd[r] - ((r + 1) * s + u), 1e-13 * std::abs(f[r]));
    for (int c = 0; c < nc; ++c) {
      double e = 0;
      if (c < nx) e = c == r ? 1.0 : 0.0;
      else if (c < 2 * nx) e = -(r + 1) * 2.0 * x[c - nx];
      else e = -1.0;
      ASSERT_NEAR(J[c * nk + r], e, 1e-13 * std::max(1.0, std::abs(e))) << r << "," << c;
    }
  }
  const int ndir = 45;
  std::vector<double> sxd(nx * ndir), sx(nx * ndir), su(ndir), df(nk * ndir), f2(nk);
  for (int i = 0; i < nx * ndir; ++i) sxd[i] = std::sin(i), sx[i] = std::cos(0.5 * i);
  for (int i = 0; i < ndir; ++i) su[i] = 0.1 * i;
  m->residual_directional(xd.data(), x.data(), nullptr, &u, nullptr, ndir, sxd.data(), sx.data(), nullptr,
                          su.data(), f2.data(), df.data(), *ws);
  for (int dd = 0; dd < ndir; ++dd)
    for (int r = 0; r < nk; ++r) {
      double e = 0;
      for (int c = 0; c < nc; ++c) {
        const double seed = c < nx ? sxd[dd * nx + c] : c < 2 * nx ? sx[dd * nx + c - nx] : su[dd];
        e += J[c * nk + r] * seed;
      }
      ASSERT_NEAR(df[dd * nk + r], e, 1e-12 * std::max(1.0, std::abs(e))) << dd << "," << r;
    }
}

TEST(ExpressionCompile, CommonSubexpressionsAreSharedAndConstantsFolded) {
  ModelDefinition d;
  d.states = {"x"};
  d.controls = {"u"};
  d.parameters = {"a"};
  d.parameter_defaults = {2.0};
  d.form = "explicit";
  // sin(x)*a appears three times; 2*3+1 folds to 7; (x*1+0) is x.
  d.equations = {"sin(x)*a + sin(x)*a*(2*3+1) + (sin(x*1+0)*a)^2 + u"};
  std::string err;
  auto prog = compile_model(d, &err);
  ASSERT_TRUE(prog) << err;
  // sin, mul, mul(7), add, sq, add, add, sub(xdot - F): 8 operations.
  EXPECT_EQ(prog->residual.ins.size(), 8u);
  EXPECT_EQ(prog->residual.constants, std::vector<double>{7.0});
  ExpressionModel m(prog, {});
  const double xd = 0.3, x = 0.7, u = -0.2, a = 2.0;
  double f;
  m.residual(&xd, &x, nullptr, &u, &a, &f);
  const double s = std::sin(x) * a;
  EXPECT_DOUBLE_EQ(f, xd - (s + s * 7 + s * s + u));
}

// Every function of the language, differentiated three independent ways: the symbolic
// Jacobian (derivatives as nodes of the program, the default), the colored forward mode
// (what a model whose symbolic derivatives exceed the operation limit uses) and the sparse
// gradient plan of the parameter derivatives (residual_jacobian_full); directional
// derivatives against the Jacobian times the seeds. Random points cover both branches of
// abs, min and max.
// A model with every function of the language (abs/min/max on both sides of their kinks).
ModelDefinition every_function_definition() {
  ModelDefinition d;
  d.form = "explicit";
  d.states = {"x1", "x2", "x3", "x4"};
  d.algebraic_states = {"w"};
  d.controls = {"u"};
  d.parameters = {"k"};
  d.parameter_defaults = {1.3};
  d.definitions = {"q = 2 + x3^2"};
  d.equations = {
      "sin(x1)*cos(x2) + tan(0.3*x3) + asin(0.4*x4) - acos(0.3*x1)*k + w",
      "atan(x2) + atan2(x1, q) + sinh(0.5*x3) + cosh(0.2*x4)/k + tanh(x1*u)",
      "exp(0.1*x2) + log(2 + x1^2) + sqrt(3 + x4^2) + abs(x3 - 0.1) + min(x1, x2) - max(x3, u)",
      "pow(1.5 + x1^2, 0.5 + 0.1*x2) + (x3 + u)^3 + q^1.5 - x1/(1.5 + x2^2) - -x4 + 1/q",
      "w*q - x1*x2 + k^2*u",
  };
  d.outputs = {"y1 = x1^2*u + pow(q, 0.1*x2)", "y2 = abs(x4) + max(x1, 0.2)*k"};
  return d;
}

TEST(ExpressionCompile, SymbolicColoredAndPlanDerivativesAgreeForEveryFunction) {
  const ModelDefinition d = every_function_definition();
  std::string err;
  auto sym = ExpressionModel::create(d, {}, &err);
  ASSERT_TRUE(sym) << err;
  ASSERT_FALSE(sym->program().residual_sym.empty());
  ASSERT_FALSE(sym->program().outputs_sym.empty());
  ExpressionLimits tight;
  tight.max_operations = sym->program().operations;  // no room for the symbolic derivatives
  auto col = ExpressionModel::create(d, {}, &err, tight);
  ASSERT_TRUE(col) << err;
  ASSERT_TRUE(col->program().residual_sym.empty());
  ASSERT_TRUE(col->program().outputs_sym.empty());
  const int nx = 4, nz = 1, nu = 1, nk = 5, nc = sym->n_jac_cols(), ny = 2, np = 1;
  auto ws = sym->make_workspace(), wc = col->make_workspace();
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> U(-1.0, 1.0);
  const std::vector<double>& p = sym->parameters();
  for (int trial = 0; trial < 40; ++trial) {
    std::vector<double> xd(nx), x(nx), z(nz), u(nu);
    for (auto* v : {&xd, &x, &z, &u})
      for (double& a : *v) a = U(rng);
    std::vector<double> f(nk), fs(nk), fc(nk), ff(nk), Js(nk * nc), Jc(nk * nc), Jf(nk * (nc + np));
    sym->residual(xd.data(), x.data(), z.data(), u.data(), p.data(), f.data());
    sym->residual_jacobian(xd.data(), x.data(), z.data(), u.data(), p.data(), fs.data(), Js.data(), *ws);
    col->residual_jacobian(xd.data(), x.data(), z.data(), u.data(), p.data(), fc.data(), Jc.data(), *wc);
    sym->residual_jacobian_full(xd.data(), x.data(), z.data(), u.data(), p.data(), ff.data(), Jf.data(), *ws);
    for (int r = 0; r < nk; ++r) {
      ASSERT_TRUE(std::isfinite(f[r]));
      EXPECT_EQ(fs[r], f[r]);
      EXPECT_EQ(fc[r], f[r]);
      EXPECT_EQ(ff[r], f[r]);
    }
    for (int i = 0; i < nk * nc; ++i) {
      const double tol = 1e-13 * std::max(1.0, std::abs(Jf[i]));
      ASSERT_NEAR(Js[i], Jf[i], tol) << "symbolic, row " << i % nk << " col " << i / nk;
      ASSERT_NEAR(Jc[i], Jf[i], tol) << "colored, row " << i % nk << " col " << i / nk;
    }
    const int ndir = 9;
    std::vector<double> sxd(nx * ndir), sx(nx * ndir), sz(nz * ndir), su(nu * ndir);
    for (auto* v : {&sxd, &sx, &sz, &su})
      for (double& a : *v) a = U(rng);
    for (int variant = 0; variant < 2; ++variant) {
      const double* dz = variant == 0 ? sz.data() : nullptr;  // an absent block is a zero seed
      std::vector<double> dfs(nk * ndir), dfc(nk * ndir), f2(nk), f3(nk);
      sym->residual_directional(xd.data(), x.data(), z.data(), u.data(), p.data(), ndir, sxd.data(), sx.data(), dz,
                                su.data(), f2.data(), dfs.data(), *ws);
      col->residual_directional(xd.data(), x.data(), z.data(), u.data(), p.data(), ndir, sxd.data(), sx.data(), dz,
                                su.data(), f3.data(), dfc.data(), *wc);
      for (int r = 0; r < nk; ++r) EXPECT_EQ(f2[r], f[r]);
      for (int dd = 0; dd < ndir; ++dd)
        for (int r = 0; r < nk; ++r) {
          double e = 0;
          for (int c = 0; c < nc; ++c) {
            double seed = 0;
            if (c < nx) seed = sxd[dd * nx + c];
            else if (c < 2 * nx) seed = sx[dd * nx + c - nx];
            else if (c < 2 * nx + nz) seed = dz ? dz[dd * nz + c - 2 * nx] : 0.0;
            else seed = su[dd * nu + c - 2 * nx - nz];
            e += Jf[c * nk + r] * seed;
          }
          const double tol = 1e-12 * std::max(1.0, std::abs(e));
          ASSERT_NEAR(dfs[dd * nk + r], e, tol) << "symbolic, direction " << dd << " row " << r;
          ASSERT_NEAR(dfc[dd * nk + r], e, tol) << "colored, direction " << dd << " row " << r;
        }
    }
    std::vector<double> y(ny), ys(ny), yc(ny), yf(ny), Hs(ny * (nx + nu)), Hc(ny * (nx + nu)),
        Hf(ny * (nx + nu + np));
    sym->outputs(x.data(), u.data(), p.data(), y.data());
    sym->outputs_jacobian(x.data(), u.data(), p.data(), ys.data(), Hs.data(), *ws);
    col->outputs_jacobian(x.data(), u.data(), p.data(), yc.data(), Hc.data(), *wc);
    sym->outputs_jacobian_full(x.data(), u.data(), p.data(), yf.data(), Hf.data(), *ws);
    for (int r = 0; r < ny; ++r) {
      EXPECT_EQ(ys[r], y[r]);
      EXPECT_EQ(yc[r], y[r]);
    }
    for (int i = 0; i < ny * (nx + nu); ++i) {
      ASSERT_NEAR(Hs[i], Hf[i], 1e-13 * std::max(1.0, std::abs(Hf[i]))) << "outputs, symbolic " << i;
      ASSERT_NEAR(Hc[i], Hf[i], 1e-13 * std::max(1.0, std::abs(Hf[i]))) << "outputs, colored " << i;
    }
  }
}

// The machine code of the tapes (ExpressionLimits::native_code) computes bit for bit what
// the interpreter computes: every slot of every tape, and every Model call, at random
// points, for a model with every function and for the reference models. On x86-64 Linux
// the machine code must actually be there (a silent fallback would fail here).
TEST(ExpressionCompile, NativeCodeMatchesTheInterpreterBitForBit) {
  ExpressionLimits interp;
  interp.native_code = false;
  for (const ModelDefinition& d : {every_function_definition(), delta_robot_definition(), chain_definition(4),
                                   pendulum_definition()}) {
    SCOPED_TRACE(d.name);
    std::string err;
    auto nat = ExpressionModel::create(d, {}, &err);
    ASSERT_TRUE(nat) << err;
    auto itp = ExpressionModel::create(d, {}, &err, interp);
    ASSERT_TRUE(itp) << err;
    const expr::CompiledModel& P = nat->program();
    const expr::Tape* tapes[4] = {&P.residual, &P.outputs, &P.residual_sym.tape, &P.outputs_sym.tape};
    const expr::Tape* itapes[4] = {&itp->program().residual, &itp->program().outputs,
                                   &itp->program().residual_sym.tape, &itp->program().outputs_sym.tape};
    for (int k = 0; k < 4; ++k) {
      EXPECT_EQ(itapes[k]->native_entry, nullptr);
#if defined(__x86_64__) && defined(__linux__)
      if (!tapes[k]->ins.empty()) {
        EXPECT_NE(tapes[k]->native_entry, nullptr) << "tape " << k;
      }
#endif
    }
    std::mt19937 rng(11);
    std::uniform_real_distribution<double> U(-1.0, 1.0);
    const int nin = 2 * nat->nx() + nat->nz() + nat->nu() + nat->np();
    for (int trial = 0; trial < 20; ++trial) {
      for (int k = 0; k < 4; ++k) {
        const expr::Tape& t = *tapes[k];
        if (t.ins.empty()) continue;
        std::vector<double> a(static_cast<std::size_t>(t.n_slots)), b;
        for (int i = 0; i < nin; ++i) a[i] = U(rng) + (i >= nin - nat->np() ? 1.5 : 0.0);
        b = a;
        t.forward(a.data());
        t.interpret(b.data());
        ASSERT_EQ(std::memcmp(a.data(), b.data(), sizeof(double) * a.size()), 0) << "tape " << k << " trial " << trial;
      }
      const Point pt = random_point(*nat, rng);
      const double* p = nat->parameters().data();
      const int nk = nat->nk(), nc = nat->n_jac_cols(), ny = nat->ny(), nx = nat->nx(), nu = nat->nu();
      const int ndir = 1 + nx + nu;
      std::vector<double> s1(nx * ndir), s2(nx * ndir), s3(nat->nz() * ndir), s4(nu * ndir);
      for (auto* v : {&s1, &s2, &s3, &s4})
        for (double& a : *v) a = U(rng);
      auto wn = nat->make_workspace(), wi = itp->make_workspace();
      struct Out {
        std::vector<double> f, J, df, y, H;
      } o[2];
      for (int m = 0; m < 2; ++m) {
        const ExpressionModel& M = m == 0 ? *nat : *itp;
        ModelWorkspace& w = m == 0 ? *wn : *wi;
        Out& r = o[m];
        r.f.assign(3 * nk, 0.0);
        r.J.assign(nk * nc, 0.0);
        r.df.assign(nk * ndir, 0.0);
        r.y.assign(2 * ny + 1, 0.0);
        r.H.assign(ny * (nx + nu) + 1, 0.0);
        M.residual(pt.xdot.data(), pt.x.data(), pt.z.data(), pt.u.data(), p, r.f.data());
        M.residual_jacobian(pt.xdot.data(), pt.x.data(), pt.z.data(), pt.u.data(), p, r.f.data() + nk, r.J.data(), w);
        M.residual_directional(pt.xdot.data(), pt.x.data(), pt.z.data(), pt.u.data(), p, ndir, s1.data(), s2.data(),
                               nat->nz() ? s3.data() : nullptr, s4.data(), r.f.data() + 2 * nk, r.df.data(), w);
        if (ny > 0) {
          M.outputs(pt.x.data(), pt.u.data(), p, r.y.data());
          M.outputs_jacobian(pt.x.data(), pt.u.data(), p, r.y.data() + ny, r.H.data(), w);
        }
      }
      auto same = [](const std::vector<double>& a, const std::vector<double>& b) {
        return a.size() == b.size() && std::memcmp(a.data(), b.data(), sizeof(double) * a.size()) == 0;
      };
      EXPECT_TRUE(same(o[0].f, o[1].f)) << "residuals, trial " << trial;
      EXPECT_TRUE(same(o[0].J, o[1].J)) << "residual_jacobian, trial " << trial;
      EXPECT_TRUE(same(o[0].df, o[1].df)) << "residual_directional, trial " << trial;
      EXPECT_TRUE(same(o[0].y, o[1].y)) << "outputs, trial " << trial;
      EXPECT_TRUE(same(o[0].H, o[1].H)) << "outputs_jacobian, trial " << trial;
    }
  }
}

// residual_directional reuses the symbolic pass of a residual_jacobian at bitwise the same
// point (same workspace) and only then: a change in any one input block, even 0.0 to -0.0
// (1/x differs), gives the same answer as a fresh workspace.
TEST(ExpressionCompile, DirectionalReusesTheJacobiansPassOnlyAtTheSamePoint) {
  ModelDefinition d;
  d.form = "implicit";
  d.states = {"x"};
  d.algebraic_states = {"z"};
  d.controls = {"u"};
  d.parameters = {"k"};
  d.parameter_defaults = {0.0};
  d.equations = {"der(x) - atan(1/x)*u + k*z + 1/k", "z - der(x)*1/u"};  // 1/(+-0) = +-inf
  std::string err;
  auto m = ExpressionModel::create(d, {}, &err);
  ASSERT_TRUE(m) << err;
  ASSERT_FALSE(m->program().residual_sym.empty());
  const int nk = 2, nc = m->n_jac_cols(), ndir = 3;
  double in[5];  // xdot, x, z, u, k
  const double sx[ndir] = {1.0, -2.0, 0.5}, sxd[ndir] = {0.25, 1.0, -1.0}, sz[ndir] = {2.0, 0.0, 1.0},
               su[ndir] = {0.0, 1.0, 3.0};
  const double regular[5] = {0.5, 0.3, 0.25, 0.7, 1.1};
  const double pairs[4][2] = {{0.0, 0.0}, {0.0, 0.75}, {0.0, -0.0}, {-0.0, 0.0}};  // {0, 0}: the regular value
  for (int block = 0; block < 5; ++block) {
    for (const auto& pr : pairs) {
      std::copy(regular, regular + 5, in);
      const bool same = pr[0] == 0.0 && pr[1] == 0.0 && !std::signbit(pr[0]) && !std::signbit(pr[1]);
      if (!same) in[block] = pr[0];
      auto ws = m->make_workspace();
      std::vector<double> f(nk), J(nk * nc), f1(nk), df1(nk * ndir), f2(nk), df2(nk * ndir);
      m->residual_jacobian(&in[0], &in[1], &in[2], &in[3], &in[4], f.data(), J.data(), *ws);
      if (!same) in[block] = pr[1];
      m->residual_directional(&in[0], &in[1], &in[2], &in[3], &in[4], ndir, sxd, sx, sz, su, f1.data(), df1.data(),
                              *ws);
      auto fresh = m->make_workspace();
      m->residual_directional(&in[0], &in[1], &in[2], &in[3], &in[4], ndir, sxd, sx, sz, su, f2.data(), df2.data(),
                              *fresh);
      for (int r = 0; r < nk; ++r)
        EXPECT_EQ(std::memcmp(&f1[r], &f2[r], sizeof(double)), 0) << block << ": " << pr[0] << " -> " << pr[1];
      for (int i = 0; i < nk * ndir; ++i)
        EXPECT_EQ(std::memcmp(&df1[i], &df2[i], sizeof(double)), 0) << block << ": " << pr[0] << " -> " << pr[1];
    }
  }
}

}  // namespace
