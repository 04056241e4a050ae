// AD Jacobians (ModelAdapter + ceres::Jet) against central finite differences, and
// residual<Jet, Jet> (parameter derivatives, as the offline fit uses them).
#include <gtest/gtest.h>

#include <Eigen/Dense>
#include <cmath>
#include <random>

#include "alloc_counter.hpp"
#include "liftmpc/model_adapter.hpp"
#include "liftmpc/models/chain.hpp"
#include "liftmpc/models/delta_robot.hpp"
#include "liftmpc/models/pendulum.hpp"
#include "liftmpc/registry.hpp"

using namespace liftmpc;

namespace {

struct Point {
  std::vector<double> xd, x, z, u;
};

Point random_point(const Model& m, std::mt19937& rng) {
  std::uniform_real_distribution<double> U(-1.0, 1.0);
  Point pt;
  pt.xd.resize(m.nx());
  pt.x.resize(m.nx());
  pt.z.resize(m.nz());
  pt.u.resize(m.nu());
  for (auto& v : pt.xd) v = U(rng);
  for (auto& v : pt.x) v = 0.3 * U(rng);
  for (auto& v : pt.z) v = U(rng);
  for (auto& v : pt.u) v = U(rng);
  const std::string& n = m.info().name;
  if (n == "delta_robot") {
    pt.x[3] = 0.05 * U(rng), pt.x[4] = 0.05 * U(rng), pt.x[5] = -0.55 + 0.05 * U(rng);
  } else if (n == "chain") {  // points along a line with noise (no zero-length links)
    const int nmf = m.nx() / 6;
    for (int i = 0; i < nmf; ++i) {
      pt.x[6 * i + 0] = 0.3 * (i + 1) + 0.05 * U(rng);
      pt.x[6 * i + 1] = 0.05 * U(rng);
      pt.x[6 * i + 2] = 0.05 * U(rng);
    }
  }
  return pt;
}

void check_residual_jacobian(const Model& m, const Point& pt) {
  const int nk = m.nk(), nc = m.n_jac_cols(), nx = m.nx(), nz = m.nz();
  const double* p = m.parameters().data();
  Eigen::MatrixXd J(nk, nc);
  Eigen::VectorXd f(nk), f2(nk);
  auto ws = m.make_workspace();
  {
    test::AllocationCounter counter;
    m.residual_jacobian(pt.xd.data(), pt.x.data(), pt.z.data(), pt.u.data(), p, f.data(), J.data(),
                        *ws);
    EXPECT_EQ(counter.count(), 0u) << "residual_jacobian allocates";
  }
  m.residual(pt.xd.data(), pt.x.data(), pt.z.data(), pt.u.data(), p, f2.data());
  EXPECT_LT((f - f2).lpNorm<Eigen::Infinity>(), 1e-14);
  // Stacked input [xdot | x | z | u].
  std::vector<double> in;
  for (const auto* v : {&pt.xd, &pt.x, &pt.z, &pt.u}) in.insert(in.end(), v->begin(), v->end());
  auto eval = [&](const std::vector<double>& w, Eigen::VectorXd& r) {
    m.residual(w.data(), w.data() + nx, w.data() + 2 * nx, w.data() + 2 * nx + nz, p, r.data());
  };
  Eigen::VectorXd rp(nk), rm(nk);
  for (int c = 0; c < nc; ++c) {
    auto w = in;
    const double h = 1e-5 * std::max(1.0, std::abs(in[c]));
    w[c] = in[c] + h;
    eval(w, rp);
    w[c] = in[c] - h;
    eval(w, rm);
    const Eigen::VectorXd fd = (rp - rm) / (2 * h);
    for (int r = 0; r < nk; ++r)
      ASSERT_NEAR(J(r, c), fd[r], 1e-6 * std::max(1.0, std::abs(fd[r])))
          << m.info().name << " row " << r << " col " << c;
  }
}

void check_outputs_jacobian(const Model& m, const Point& pt) {
  const int ny = m.ny(), nx = m.nx(), nc = nx + m.nu();
  if (ny == 0) return;
  const double* p = m.parameters().data();
  Eigen::MatrixXd J(ny, nc);
  Eigen::VectorXd y(ny), y2(ny);
  auto ws = m.make_workspace();
  {
    test::AllocationCounter counter;
    m.outputs_jacobian(pt.x.data(), pt.u.data(), p, y.data(), J.data(), *ws);
    EXPECT_EQ(counter.count(), 0u) << "outputs_jacobian allocates";
  }
  m.outputs(pt.x.data(), pt.u.data(), p, y2.data());
  EXPECT_LT((y - y2).lpNorm<Eigen::Infinity>(), 1e-14);
  std::vector<double> in = pt.x;
  in.insert(in.end(), pt.u.begin(), pt.u.end());
  Eigen::VectorXd yp(ny), ym(ny);
  for (int c = 0; c < nc; ++c) {
    auto w = in;
    const double h = 1e-5 * std::max(1.0, std::abs(in[c]));
    w[c] = in[c] + h;
    m.outputs(w.data(), w.data() + nx, p, yp.data());
    w[c] = in[c] - h;
    m.outputs(w.data(), w.data() + nx, p, ym.data());
    const Eigen::VectorXd fd = (yp - ym) / (2 * h);
    for (int r = 0; r < ny; ++r) {
      ASSERT_NEAR(J(r, c), fd[r], 1e-6 * std::max(1.0, std::abs(fd[r])))
          << m.info().name << " output " << r << " col " << c;
      // Outputs flagged as x-only must not depend on u.
      if (c >= nx && !m.info().output_uses_u[r]) {
        EXPECT_EQ(J(r, c), 0.0);
      }
    }
  }
}

}  // namespace

class Jacobians : public ::testing::TestWithParam<std::string> {};

TEST_P(Jacobians, MatchCentralDifferences) {
  std::string err;
  std::vector<std::vector<double>> param_sets = {{}};
  if (GetParam() == "chain") param_sets = {{}, {2, 0.03, 1.0, 0.033, 9.81}, {7, 0.05, 2.0, 0.05, 9.0}};
  if (GetParam() == "delta_robot") param_sets = {{}, {0.55, 0.25, 0.07, 0.12, 9.7, 0.01, -0.02, -0.5}};
  std::mt19937 rng(42);
  for (const auto& ps : param_sets) {
    auto m = create_model(GetParam(), ps, &err);
    ASSERT_TRUE(m) << err;
    for (int trial = 0; trial < 5; ++trial) {
      const Point pt = random_point(*m, rng);
      check_residual_jacobian(*m, pt);
      check_outputs_jacobian(*m, pt);
    }
  }
}

INSTANTIATE_TEST_SUITE_P(AllModels, Jacobians,
                         ::testing::Values("chain", "delta_robot", "pendulum"));

// residual<Jet, Jet>: derivatives with respect to the parameters (the Ceres fit's use).
template <class F, int NP>
void check_parameter_derivatives(const F& functor, const std::vector<double>& params,
                                 const Point& pt) {
  using Jet = ceres::Jet<double, NP>;
  const int nk = static_cast<int>(pt.x.size() + pt.z.size());
  auto to_jet = [](const std::vector<double>& v) {
    std::vector<Jet> j;
    for (double d : v) j.emplace_back(d);
    return j;
  };
  auto xd = to_jet(pt.xd), x = to_jet(pt.x), z = to_jet(pt.z), u = to_jet(pt.u);
  std::vector<Jet> pj;
  for (int i = 0; i < NP; ++i) pj.emplace_back(params[i], i);
  std::vector<Jet> f(nk);
  functor.template residual<Jet, Jet>(xd.data(), x.data(), z.data(), u.data(), pj.data(), f.data());
  for (int i = 0; i < NP; ++i) {
    auto pp = params, pm = params;
    const double h = 1e-6 * std::max(1.0, std::abs(params[i]));
    pp[i] += h;
    pm[i] -= h;
    std::vector<double> fp(nk), fm(nk);
    functor.residual(pt.xd.data(), pt.x.data(), pt.z.data(), pt.u.data(), pp.data(), fp.data());
    functor.residual(pt.xd.data(), pt.x.data(), pt.z.data(), pt.u.data(), pm.data(), fm.data());
    for (int r = 0; r < nk; ++r) {
      const double fd = (fp[r] - fm[r]) / (2 * h);
      ASSERT_NEAR(f[r].v[i], fd, 1e-6 * std::max(1.0, std::abs(fd))) << "row " << r << " param " << i;
    }
  }
}

TEST(JetParameters, ResidualCompilesAndDifferentiates) {
  std::mt19937 rng(7);
  std::string err;
  {
    auto m = create_model("delta_robot", {}, &err);
    ASSERT_TRUE(m) << err;
    const Point pt = random_point(*m, rng);
    check_parameter_derivatives<DeltaRobot, 8>(DeltaRobot(), m->parameters(), pt);
  }
  {
    auto m = create_model("chain", {}, &err);
    ASSERT_TRUE(m) << err;
    const Point pt = random_point(*m, rng);
    Chain c(m->parameters().data());
    // nm is structural: its "derivative" is zero; checked like the others.
    check_parameter_derivatives<Chain, 5>(c, m->parameters(), pt);
  }
  {
    auto m = create_model("pendulum", {}, &err);
    ASSERT_TRUE(m) << err;
    const Point pt = random_point(*m, rng);
    check_parameter_derivatives<Pendulum, 3>(Pendulum(), m->parameters(), pt);
  }
}

// The hand-written tangents (ModelAdapter uses them for residual_jacobian and
// residual_directional when the functor has one) against ceres::Jet through the same
// adapter with a wrapper functor that only forwards residual() (so: Jet passes only).
template <class F>
struct JetOnly {
  F f;
  static ModelInfo make_info(const double* p) { return F::make_info(p); }
  explicit JetOnly(const double* p) : f(p) {}
  template <class T, class P>
  void residual(const T* xd, const T* x, const T* z, const T* u, const P* p, T* r) const {
    f.residual(xd, x, z, u, p, r);
  }
};

template <class F, int Stride>
void check_tangent(const char* name) {
  static_assert(ModelAdapter<F, Stride>::kTangent);
  static_assert(!ModelAdapter<JetOnly<F>, Stride>::kTangent);
  std::string err;
  auto ref = create_model(name, {}, &err);
  ASSERT_TRUE(ref) << err;
  const ModelAdapter<F, Stride> tan(ref->parameters());
  const ModelAdapter<JetOnly<F>, Stride> jet(ref->parameters());
  const int nk = tan.nk(), nc = tan.n_jac_cols(), nx = tan.nx(), nz = tan.nz(), nu = tan.nu();
  const double* p = tan.parameters().data();
  auto wst = tan.make_workspace(), wsj = jet.make_workspace();
  std::mt19937 rng(11);
  std::uniform_real_distribution<double> U(-1.0, 1.0);
  for (int trial = 0; trial < 20; ++trial) {
    Point pt = random_point(tan, rng);
    if (std::string(name) == "delta_robot") {
      for (auto& v : pt.x) v *= 1.0 + 3.0 * (trial % 4);  // large angles and rates too
      pt.x[5] = -0.55 + 0.05 * U(rng);
    }
    Eigen::MatrixXd Jt(nk, nc), Jj(nk, nc);
    Eigen::VectorXd ft(nk), fj(nk), f0(nk);
    {
      test::AllocationCounter counter;
      tan.residual_jacobian(pt.xd.data(), pt.x.data(), pt.z.data(), pt.u.data(), p, ft.data(),
                            Jt.data(), *wst);
      EXPECT_EQ(counter.count(), 0u);
    }
    jet.residual_jacobian(pt.xd.data(), pt.x.data(), pt.z.data(), pt.u.data(), p, fj.data(),
                          Jj.data(), *wsj);
    tan.residual(pt.xd.data(), pt.x.data(), pt.z.data(), pt.u.data(), p, f0.data());
    const double sc = std::max(1.0, Jj.cwiseAbs().maxCoeff());
    EXPECT_LE((Jt - Jj).cwiseAbs().maxCoeff(), 1e-13 * sc) << name << " trial " << trial;
    EXPECT_LE((ft - fj).cwiseAbs().maxCoeff(), 1e-14 * std::max(1.0, fj.cwiseAbs().maxCoeff()));
    EXPECT_LE((ft - f0).cwiseAbs().maxCoeff(), 1e-14 * std::max(1.0, f0.cwiseAbs().maxCoeff()));
    // Directional derivatives for 1..30 directions (1, 2 or 4 tangent calls), zero seeds too.
    for (int ndir : {1, 7, 8, 9, 22, 24, 25, 30}) {
      Eigen::MatrixXd sxd(nx, ndir), sx(nx, ndir), sz(nz, ndir), su(nu, ndir);
      for (auto* S : {&sxd, &sx, &sz, &su})
        for (Eigen::Index i = 0; i < S->size(); ++i) S->data()[i] = U(rng);
      const bool zero_u = ndir % 2 == 1;
      Eigen::MatrixXd dft(nk, ndir), dfj(nk, ndir);
      {
        test::AllocationCounter counter;
        tan.residual_directional(pt.xd.data(), pt.x.data(), pt.z.data(), pt.u.data(), p, ndir,
                                 sxd.data(), sx.data(), nz > 0 ? sz.data() : nullptr,
                                 zero_u ? nullptr : su.data(), ft.data(), dft.data(), *wst);
        EXPECT_EQ(counter.count(), 0u);
      }
      jet.residual_directional(pt.xd.data(), pt.x.data(), pt.z.data(), pt.u.data(), p, ndir,
                               sxd.data(), sx.data(), nz > 0 ? sz.data() : nullptr,
                               zero_u ? nullptr : su.data(), fj.data(), dfj.data(), *wsj);
      const double s2 = std::max(1.0, dfj.cwiseAbs().maxCoeff());
      EXPECT_LE((dft - dfj).cwiseAbs().maxCoeff(), 1e-13 * s2) << name << " ndir " << ndir;
      EXPECT_LE((ft - f0).cwiseAbs().maxCoeff(), 1e-14 * std::max(1.0, f0.cwiseAbs().maxCoeff()));
    }
  }
}

TEST(DeltaRobotTangent, MatchesJetDerivatives) { check_tangent<DeltaRobot, 8>("delta_robot"); }
TEST(ChainTangent, MatchesJetDerivatives) { check_tangent<Chain, 16>("chain"); }
