// The five integrator schemes: order of accuracy, sensitivities against finite
// differences, convergence of the inexact lifted schemes, delta robot drift,
// bad input, and no allocation in integrate()/lift().
#include <gtest/gtest.h>

#include <Eigen/Dense>
#include <cmath>
#include <algorithm>
#include <cstdio>
#include <tuple>
#include <vector>

#include "alloc_counter.hpp"
#include "liftmpc/collocation.hpp"
#include "liftmpc/integrator.hpp"
#include "liftmpc/model.hpp"
#include "liftmpc/model_adapter.hpp"
#include "liftmpc/models/chain.hpp"
#include "liftmpc/models/delta_robot.hpp"
#include "liftmpc/registry.hpp"

using namespace liftmpc;

namespace {

// ---------------------------------------------------------------------------
// Test models with known solutions
// ---------------------------------------------------------------------------

/// x1' = x2, x2' = -x1 + u (harmonic oscillator), x3' = x3 (1 - x3) (logistic),
/// written implicitly with a non-unit xdot coefficient in the last row.
struct OscLogistic {
  static ModelInfo make_info(const double*) {
    ModelInfo i;
    i.name = "osc_logistic";
    i.nx = 3;
    i.nz = 0;
    i.nu = 1;
    i.state_names = {"x1", "x2", "x3"};
    i.control_names = {"u"};
    return i;
  }
  explicit OscLogistic(const double*) {}
  template <class T, class P>
  void residual(const T* xd, const T* x, const T*, const T* u, const P*, T* f) const {
    f[0] = xd[0] - x[1];
    f[1] = xd[1] + x[0] - u[0];
    f[2] = 2.0 * (xd[2] - x[2] * (1.0 - x[2]));
  }
  static void exact(const double* x0, double t, double* x) {
    x[0] = x0[0] * std::cos(t) + x0[1] * std::sin(t);
    x[1] = -x0[0] * std::sin(t) + x0[1] * std::cos(t);
    x[2] = 1.0 / (1.0 + (1.0 / x0[2] - 1.0) * std::exp(-t));
  }
};

/// Semi-explicit index-1 DAE: x1' = -z, x2' = z x2 + u, 0 = z - x1^2.
/// Solution (u = 0): x1 = a / (1 + a t), z = x1^2, x2 = x2(0) exp(a - x1(t)).
struct SemiExplicitDae {
  static ModelInfo make_info(const double*) {
    ModelInfo i;
    i.name = "semi_explicit_dae";
    i.nx = 2;
    i.nz = 1;
    i.nu = 1;
    i.state_names = {"x1", "x2"};
    i.algebraic_names = {"z"};
    i.control_names = {"u"};
    return i;
  }
  explicit SemiExplicitDae(const double*) {}
  template <class T, class P>
  void residual(const T* xd, const T* x, const T* z, const T* u, const P*, T* f) const {
    f[0] = xd[0] + z[0];
    f[1] = xd[1] - z[0] * x[1] - u[0];
    f[2] = z[0] - x[0] * x[0];
  }
  static void exact(const double* x0, double t, double* x, double* z) {
    const double a = x0[0];
    x[0] = a / (1.0 + a * t);
    x[1] = x0[1] * std::exp(a - x[0]);
    if (z) *z = x[0] * x[0];
  }
};

/// A singular DAE: z does not appear, so d f / d(xdot, z) is singular.
struct SingularDae {
  static ModelInfo make_info(const double*) {
    ModelInfo i;
    i.name = "singular";
    i.nx = 1;
    i.nz = 1;
    i.nu = 1;
    return i;
  }
  explicit SingularDae(const double*) {}
  template <class T, class P>
  void residual(const T* xd, const T* x, const T*, const T* u, const P*, T* f) const {
    f[0] = xd[0] - x[0] + u[0];
    f[1] = x[0] * x[0] + 1.0;
  }
};

// Every scheme of the table (liftmpc/schemes.hpp): a new scheme is tested here too.
const std::vector<IntegratorScheme> kAllSchemes = [] {
  std::vector<IntegratorScheme> v;
  for (const auto& info : kIntegratorSchemes) v.push_back(info.value);
  return v;
}();

std::unique_ptr<Integrator> make(const Model& m, IntegratorScheme sc, int S, int Ns, double Ts,
                                 int L = 5) {
  IntegratorSettings s;
  s.scheme = sc;
  s.stages = S;
  s.steps = Ns;
  s.newton_iterations = L;
  std::string err;
  auto p = Integrator::create(m, s, Ts, &err);
  EXPECT_TRUE(p) << err;
  return p;
}

double fit_slope(const std::vector<double>& h, const std::vector<double>& e) {
  // Least-squares slope of log e against log h.
  const int n = static_cast<int>(h.size());
  double mx = 0, my = 0;
  for (int i = 0; i < n; ++i) {
    mx += std::log(h[i]) / n;
    my += std::log(e[i]) / n;
  }
  double sxy = 0, sxx = 0;
  for (int i = 0; i < n; ++i) {
    sxy += (std::log(h[i]) - mx) * (std::log(e[i]) - my);
    sxx += (std::log(h[i]) - mx) * (std::log(h[i]) - mx);
  }
  return sxy / sxx;
}

std::unique_ptr<Model> delta_robot() {
  std::string err;
  auto m = create_model("delta_robot", {}, &err);
  EXPECT_TRUE(m) << err;
  return m;
}

/// A consistent, moving delta robot state: at rest at p = (0.05, 0.05, -0.55)
/// with torques off the holding torque (so it accelerates), and controls.
void delta_point(const Model& m, std::vector<double>& x, std::vector<double>& u) {
  std::string err;
  ASSERT_TRUE(delta_robot_consistent_state({0.05, 0.05, -0.55}, m.parameters(), x, nullptr,
                                           false, &err))
      << err;
  x[12] += 0.05;
  x[13] -= 0.03;
  x[14] += 0.02;
  u = {0.5, -0.2, 0.1};
}

/// Converged phi by STANDARD with many Newton iterations from a fresh memory.
void converged_phi(const Model& m, int S, int Ns, double Ts, const double* x, const double* u,
                   double* phi) {
  auto in = make(m, IntegratorScheme::STANDARD, S, Ns, Ts, 40);
  auto mem = in->make_memory();
  std::vector<double> d(static_cast<std::size_t>(m.nx() * (m.nx() + m.nu())));
  auto r = in->integrate(x, u, nullptr, mem, phi, d.data());
  ASSERT_TRUE(r.ok()) << r.message;
}

/// max |A - B| / max(1, max |B|)
double rel_err(const Eigen::MatrixXd& A, const Eigen::MatrixXd& B) {
  return (A - B).cwiseAbs().maxCoeff() / std::max(1.0, B.cwiseAbs().maxCoeff());
}

Eigen::MatrixXd fd_jacobian(const Model& m, int S, int Ns, double Ts, const std::vector<double>& x,
                            const std::vector<double>& u) {
  const int nx = m.nx(), nu = m.nu();
  Eigen::MatrixXd J(nx, nx + nu);
  std::vector<double> xp = x, up = u, fp(nx), fm(nx);
  for (int c = 0; c < nx + nu; ++c) {
    double& v = c < nx ? xp[c] : up[c - nx];
    const double v0 = v, step = 1e-6 * std::max(1.0, std::abs(v0));
    v = v0 + step;
    converged_phi(m, S, Ns, Ts, xp.data(), up.data(), fp.data());
    v = v0 - step;
    converged_phi(m, S, Ns, Ts, xp.data(), up.data(), fm.data());
    v = v0;
    for (int r = 0; r < nx; ++r) J(r, c) = (fp[r] - fm[r]) / (2 * step);
  }
  return J;
}

}  // namespace

// ---------------------------------------------------------------------------
// Settings
// ---------------------------------------------------------------------------

TEST(IntegratorSettings, CreateRejectsBadSettingsNamingTheField) {
  ModelAdapter<OscLogistic> m({});
  struct Case { IntegratorSettings s; double Ts; const char* field; };
  auto S = [](IntegratorScheme sc, int st, int ns, int L) {
    IntegratorSettings s;
    s.scheme = sc;
    s.stages = st;
    s.steps = ns;
    s.newton_iterations = L;
    return s;
  };
  const Case cases[] = {
      {S(IntegratorScheme::SINGLE_NEWTON, 2, 1, 5), 0.1, "integrator.stages: SINGLE_NEWTON"},
      {S(IntegratorScheme::EXACT_LIFTED, 0, 1, 5), 0.1, "integrator.stages"},
      {S(IntegratorScheme::EXACT_LIFTED, 5, 1, 5), 0.1, "integrator.stages"},
      {S(IntegratorScheme::EXACT_LIFTED, 4, 0, 5), 0.1, "integrator.steps"},
      {S(IntegratorScheme::EXACT_LIFTED, 4, 101, 5), 0.1, "integrator.steps"},
      {S(IntegratorScheme::STANDARD, 4, 1, 0), 0.1, "integrator.newton_iterations"},
      {S(IntegratorScheme::STANDARD, 4, 1, 101), 0.1, "integrator.newton_iterations"},
      {S(static_cast<IntegratorScheme>(9), 4, 1, 5), 0.1, "integrator.scheme"},
      {S(IntegratorScheme::EXACT_LIFTED, 4, 1, 5), 0.0, "Ts"},
      {S(IntegratorScheme::EXACT_LIFTED, 4, 1, 5), -1.0, "Ts"},
      {S(IntegratorScheme::EXACT_LIFTED, 4, 1, 5), NAN, "Ts"},
      {S(IntegratorScheme::EXACT_LIFTED, 4, 1, 5), INFINITY, "Ts"},
  };
  for (const auto& c : cases) {
    std::string err;
    auto p = Integrator::create(m, c.s, c.Ts, &err);
    EXPECT_FALSE(p);
    EXPECT_EQ(err.rfind(c.field, 0), 0u) << "expected '" << c.field << "', got '" << err << "'";
  }
  std::string err;
  EXPECT_FALSE(Integrator::create(m, S(IntegratorScheme::SINGLE_NEWTON, 2, 1, 5), 0.1, &err));
  EXPECT_EQ(err, "integrator.stages: SINGLE_NEWTON supports S = 1, 3, 4; got 2");
  for (auto sc : kAllSchemes)
    for (int st = 1; st <= 4; ++st) {
      if (!scheme_info(sc)->supports(st)) continue;  // SINGLE_NEWTON and S = 2: rejected above
      EXPECT_TRUE(Integrator::create(m, S(sc, st, 3, 5), 0.1, &err)) << err;
    }
}

// ---------------------------------------------------------------------------
// Order of accuracy
// ---------------------------------------------------------------------------

TEST(IntegratorOrder, OdeErrorFallsWithOrder2S) {
  ModelAdapter<OscLogistic> m({});
  const double x0[3] = {1.0, 0.5, 0.2}, u[1] = {0.0}, Ts = 2.0;
  double xe[3];
  OscLogistic::exact(x0, Ts, xe);
  for (int S = 1; S <= 4; ++S) {
    std::vector<double> hs, es;
    for (int Ns : {1, 2, 3, 4, 6, 8, 12, 16, 24, 32, 48, 64}) {
      auto in = make(m, IntegratorScheme::STANDARD, S, Ns, Ts, 30);
      auto mem = in->make_memory();
      double phi[3], d[12];
      ASSERT_TRUE(in->integrate(x0, u, nullptr, mem, phi, d).ok());
      double e = 0;
      for (int i = 0; i < 3; ++i) e = std::max(e, std::abs(phi[i] - xe[i]));
      if (e < 1e-11) break;  // round-off floor
      hs.push_back(Ts / Ns);
      es.push_back(e);
    }
    // The asymptotic regime: drop the coarsest step when there are enough points.
    if (hs.size() > 4) {
      hs.erase(hs.begin());
      es.erase(es.begin());
    }
    ASSERT_GE(hs.size(), 3u) << "S=" << S;
    const double slope = fit_slope(hs, es);
    std::printf("ODE  S=%d: fitted order %.3f (expected %d) over %zu step sizes, errors %.2e..%.2e\n",
                S, slope, 2 * S, hs.size(), es.front(), es.back());
    EXPECT_NEAR(slope, 2.0 * S, 0.3) << "S=" << S;
  }
}

TEST(IntegratorOrder, SemiExplicitDaeStatesAndAlgebraicStagesConverge) {
  ModelAdapter<SemiExplicitDae> m({});
  const double x0[2] = {0.8, 0.7}, u[1] = {0.0}, Ts = 3.0;
  double xe[2];
  SemiExplicitDae::exact(x0, Ts, xe, nullptr);
  CollocationTableau tab;
  for (int S = 1; S <= 4; ++S) {
    ASSERT_TRUE(gauss_legendre_tableau(S, &tab));
    std::vector<double> hs, es, hz, ez;
    for (int Ns : {2, 3, 4, 6, 8, 12, 16, 24, 32, 48, 64, 96}) {
      auto in = make(m, IntegratorScheme::EXACT_LIFTED, S, Ns, Ts);
      auto mem = in->make_memory();
      double phi[2], d[6];
      for (int it = 0; it < 12; ++it) ASSERT_TRUE(in->integrate(x0, u, nullptr, mem, phi, d).ok());
      const double e = std::max(std::abs(phi[0] - xe[0]), std::abs(phi[1] - xe[1]));
      // Algebraic stage values of the last step against z(t) at the stage times.
      const double h = Ts / Ns;
      double ezmax = 0;
      for (int r = 0; r < S; ++r) {
        double xt[2], zt;
        SemiExplicitDae::exact(x0, Ts - h + tab.c[r] * h, xt, &zt);
        ezmax = std::max(ezmax, std::abs(mem.K[((Ns - 1) * S + r) * 3 + 2] - zt));
      }
      if (e > 2e-13) {  // above round-off
        hs.push_back(h);
        es.push_back(e);
      }
      if (ezmax > 2e-13) {
        hz.push_back(h);
        ez.push_back(ezmax);
      }
    }
    // The asymptotic regime: the finest (at most 4) step sizes above round-off.
    while (hs.size() > 4) {
      hs.erase(hs.begin());
      es.erase(es.begin());
    }
    while (hz.size() > 4) {
      hz.erase(hz.begin());
      ez.erase(ez.begin());
    }
    ASSERT_GE(hs.size(), 3u);
    ASSERT_GE(hz.size(), 3u);
    const double sx = fit_slope(hs, es), sz = fit_slope(hz, ez);
    std::printf("DAE  S=%d: order of x %.3f (expected %d), of the algebraic stage values %.3f\n",
                S, sx, 2 * S, sz);
    EXPECT_NEAR(sx, 2.0 * S, 0.3) << "S=" << S;
    // Stage values of Gauss collocation have order S + 1 (stage order S, plus the
    // index-1 algebraic equation z = x^2 evaluated at the stage states).
    EXPECT_GT(sz, S + 1 - 0.3) << "S=" << S;
  }
}

// ---------------------------------------------------------------------------
// Sensitivities against finite differences
// ---------------------------------------------------------------------------

namespace {
void check_sensitivities(const Model& m, const std::vector<double>& x, const std::vector<double>& u,
                         int S, int Ns, double Ts) {
  const int nx = m.nx(), nw = m.nx() + m.nu();
  const Eigen::MatrixXd Jfd = fd_jacobian(m, S, Ns, Ts, x, u);
  // STANDARD converged (large L).
  {
    auto in = make(m, IntegratorScheme::STANDARD, S, Ns, Ts, 30);
    auto mem = in->make_memory();
    std::vector<double> phi(nx);
    Eigen::MatrixXd d(nx, nw);
    ASSERT_TRUE(in->integrate(x.data(), u.data(), nullptr, mem, phi.data(), d.data()).ok());
    const double e = rel_err(d, Jfd);
    std::printf("%s S=%d Ns=%d standard: |dphi - FD| / |FD| = %.2e\n", m.info().name.c_str(), S,
                Ns, e);
    EXPECT_LT(e, 1e-6);
  }
  // EXACT_LIFTED called repeatedly at fixed w.
  {
    auto in = make(m, IntegratorScheme::EXACT_LIFTED, S, Ns, Ts);
    auto mem = in->make_memory();
    std::vector<double> phi(nx);
    Eigen::MatrixXd d(nx, nw);
    for (int it = 0; it < 8; ++it)
      ASSERT_TRUE(in->integrate(x.data(), u.data(), nullptr, mem, phi.data(), d.data()).ok());
    const double e = rel_err(d, Jfd);
    std::printf("%s S=%d Ns=%d exact lifted: |dphi - FD| / |FD| = %.2e\n", m.info().name.c_str(),
                S, Ns, e);
    EXPECT_LT(e, 1e-6);
  }
}
}  // namespace

TEST(IntegratorSensitivities, DeltaRobotMatchesFiniteDifferences) {
  auto m = delta_robot();
  ASSERT_TRUE(m);
  std::vector<double> x, u;
  delta_point(*m, x, u);
  check_sensitivities(*m, x, u, 4, 1, 0.02);
  check_sensitivities(*m, x, u, 3, 2, 0.02);
}

TEST(IntegratorSensitivities, ChainMatchesFiniteDifferences) {
  std::string err;
  auto m = create_model("chain", {4, 0.03, 1.0, 0.033, 9.81}, &err);
  ASSERT_TRUE(m) << err;
  // Benchmark spec initial state for nm = 4, with a control.
  std::vector<double> x = {0, 0.5032041, -0.07769721, 0, 0, 0, 0, 1.003649, 0.1580021, 0, 0, 0,
                           0, 1.496478, 0.6983220, 0, 0, 0};
  std::vector<double> u = {0.3, -0.5, 0.2};
  ASSERT_EQ(m->nx(), 18);
  check_sensitivities(*m, x, u, 4, 1, 0.25);
  check_sensitivities(*m, x, u, 2, 3, 0.25);
}

// ---------------------------------------------------------------------------
// Inexact lifted schemes: convergence to the exact collocation solution
// ---------------------------------------------------------------------------

namespace {
void check_inexact_convergence(const Model& m, const std::vector<double>& x,
                               const std::vector<double>& u, int S, int Ns, double Ts) {
  const int nx = m.nx(), nw = m.nx() + m.nu();
  auto ex = make(m, IntegratorScheme::EXACT_LIFTED, S, Ns, Ts);
  auto mref = ex->make_memory();
  std::vector<double> phi(nx);
  Eigen::MatrixXd d(nx, nw), dref(nx, nw);
  for (int it = 0; it < 10; ++it)
    ASSERT_TRUE(ex->integrate(x.data(), u.data(), nullptr, mref, phi.data(), dref.data()).ok());
  // The reference is converged: one more exact step changes nothing.
  const Eigen::VectorXd Kref = mref.K;
  const Eigen::MatrixXd Kwref = mref.Kw;
  for (auto sc : {IntegratorScheme::INEXACT_REUSE, IntegratorScheme::SIMPLIFIED_NEWTON,
                  IntegratorScheme::SINGLE_NEWTON}) {
    auto in = make(m, sc, S, Ns, Ts);
    auto mem = in->make_memory();
    std::vector<double> eK, eKw;
    for (int it = 0; it < 40; ++it) {
      ASSERT_TRUE(in->integrate(x.data(), u.data(), nullptr, mem, phi.data(), d.data()).ok());
      eK.push_back((mem.K - Kref).cwiseAbs().maxCoeff() / Kref.cwiseAbs().maxCoeff());
      eKw.push_back((mem.Kw - Kwref).cwiseAbs().maxCoeff() / Kwref.cwiseAbs().maxCoeff());
    }
    // Contraction rate: median ratio of successive errors while above round-off.
    auto rate = [](const std::vector<double>& e) {
      std::vector<double> r;
      for (std::size_t i = 1; i < e.size(); ++i)
        if (e[i - 1] > 1e-12 && e[i] > 1e-13) r.push_back(e[i] / e[i - 1]);
      if (r.empty()) return 0.0;
      std::sort(r.begin(), r.end());
      return r[r.size() / 2];
    };
    std::printf("%s S=%d Ns=%d %-10s: contraction K %.3f, K^w %.3f; final errors %.1e / %.1e\n",
                m.info().name.c_str(), S, Ns, to_string(sc), rate(eK), rate(eKw), eK.back(),
                eKw.back());
    EXPECT_LT(eK.back(), 1e-10) << to_string(sc);
    EXPECT_LT(eKw.back(), 1e-9) << to_string(sc);
    EXPECT_LT(rate(eKw), 0.7) << to_string(sc);
    EXPECT_LT(rel_err(d, dref), 1e-9) << to_string(sc);
  }
}
}  // namespace

TEST(IntegratorInexact, ConvergeToExactSolutionAndSensitivities_DeltaRobot) {
  auto m = delta_robot();
  ASSERT_TRUE(m);
  std::vector<double> x, u;
  delta_point(*m, x, u);
  check_inexact_convergence(*m, x, u, 4, 1, 0.02);
  check_inexact_convergence(*m, x, u, 3, 2, 0.02);
}

TEST(IntegratorInexact, ConvergeToExactSolutionAndSensitivities_MovingDeltaRobot) {
  // A state with velocity: 0.3 s of simulation from delta_point with larger torques.
  auto m = delta_robot();
  ASSERT_TRUE(m);
  std::vector<double> x, u;
  delta_point(*m, x, u);
  x[12] += 0.3;
  x[13] -= 0.2;
  auto in = make(*m, IntegratorScheme::STANDARD, 4, 1, 0.02, 10);
  auto mem = in->make_memory();
  std::vector<double> phi(18), d(18 * 21);
  for (int k = 0; k < 15; ++k) {
    ASSERT_TRUE(in->integrate(x.data(), u.data(), nullptr, mem, phi.data(), d.data()).ok());
    x = phi;
  }
  std::printf("moving delta robot: |v| = %.3f\n",
              Eigen::Map<Eigen::VectorXd>(x.data() + 6, 6).norm());
  check_inexact_convergence(*m, x, u, 4, 1, 0.02);
  check_inexact_convergence(*m, x, u, 3, 2, 0.02);
}

TEST(IntegratorInexact, ConvergeToExactSolutionAndSensitivities_Chain) {
  std::string err;
  auto m = create_model("chain", {4, 0.03, 1.0, 0.033, 9.81}, &err);
  ASSERT_TRUE(m) << err;
  std::vector<double> x = {0, 0.5032041, -0.07769721, 0, 0, 0, 0, 1.003649, 0.1580021, 0, 0, 0,
                           0, 1.496478, 0.6983220, 0, 0, 0};
  check_inexact_convergence(*m, x, {0.3, -0.5, 0.2}, 4, 1, 0.25);
  check_inexact_convergence(*m, x, {0.3, -0.5, 0.2}, 3, 2, 0.25);
}

TEST(IntegratorInexact, ChainsOfEveryKernelWidth) {
  // The padded kernels (small_kernels.hpp) work on nk rounded up to a multiple of 8:
  // nm = 2, 3, 4 give nk = 6, 12, 18 (1, 2, 3 vectors per column) and nm = 7 gives
  // nk = 36 (5 vectors: the generic fallback of the products, transformations and
  // Gauss-Jordan inverses). Every scheme: sensitivities vs finite differences and the
  // inexact schemes' convergence to the exact solution.
  for (int nm : {2, 3, 7}) {
    std::string err;
    const std::vector<double> prm = {static_cast<double>(nm), 0.03, 1.0, 0.033, 9.81};
    auto m = create_model("chain", prm, &err);
    ASSERT_TRUE(m) << err;
    std::vector<double> x;
    ASSERT_TRUE(chain_rest_position(nm, {0.9, 0.1, 0.2}, prm, x, &err)) << err;
    for (std::size_t i = 0; i < x.size(); i += 6) x[i + 3] = 0.1, x[i + 5] = -0.05;  // moving
    SCOPED_TRACE("nm = " + std::to_string(nm));
    check_sensitivities(*m, x, {0.3, -0.5, 0.2}, 3, 1, 0.25);
    check_inexact_convergence(*m, x, {0.3, -0.5, 0.2}, 4, 1, 0.25);
    check_inexact_convergence(*m, x, {0.3, -0.5, 0.2}, 3, 2, 0.25);
  }
}

TEST(IntegratorInexact, ConvergeToExactSolutionAndSensitivities_Dae) {
  ModelAdapter<SemiExplicitDae> m({});
  check_inexact_convergence(m, {1.5, 0.7}, {0.1}, 4, 3, 0.3);
}

namespace {
/// The same model without the lane layout (has_directional_lanes() false): the
/// integrators take their column-major path with residual_directional.
class NoLanes final : public Model {
 public:
  explicit NoLanes(const Model& m) : m_(m) {
    info_ = m.info();
    params_ = m.parameters();
  }
  std::unique_ptr<ModelWorkspace> make_workspace() const override { return m_.make_workspace(); }
  void residual(const double* xd, const double* x, const double* z, const double* u, const double* p,
                double* f) const override {
    m_.residual(xd, x, z, u, p, f);
  }
  void residual_jacobian(const double* xd, const double* x, const double* z, const double* u, const double* p,
                         double* f, double* jac, ModelWorkspace& ws) const override {
    m_.residual_jacobian(xd, x, z, u, p, f, jac, ws);
  }
  void residual_directional(const double* xd, const double* x, const double* z, const double* u,
                            const double* p, int ndir, const double* dxd, const double* dx, const double* dz,
                            const double* du, double* f, double* df, ModelWorkspace& ws) const override {
    m_.residual_directional(xd, x, z, u, p, ndir, dxd, dx, dz, du, f, df, ws);
  }
  void outputs(const double* x, const double* u, const double* p, double* y) const override { m_.outputs(x, u, p, y); }
  void outputs_jacobian(const double* x, const double* u, const double* p, double* y, double* jac,
                        ModelWorkspace& ws) const override {
    m_.outputs_jacobian(x, u, p, y, jac, ws);
  }

 private:
  const Model& m_;
};
}  // namespace

TEST(IntegratorInexact, LaneLayoutPathEqualsColumnPath) {
  // SINGLE_NEWTON and SIMPLIFIED_NEWTON with a model that has the lane layout (the delta robot, the chain)
  // keeps the directions interleaved (integrator.cpp, integrate_lanes); the same calls
  // through the column-major path must give the same phi, dphi/dw, K and K^w up to
  // rounding, with lifting between the calls, for S = 4 / Ns = 1, S = 3 / Ns = 2, S = 1 / Ns = 3.
  std::string err;
  auto chain = create_model("chain", {3, 0.03, 1.0, 0.033, 9.81}, &err);
  ASSERT_TRUE(chain) << err;
  auto delta = delta_robot();
  ASSERT_TRUE(delta);
  for (const Model* m : {delta.get(), chain.get()}) {
    ASSERT_TRUE(m->has_directional_lanes());
    const NoLanes plain(*m);
    const int nx = m->nx(), nw = m->nx() + m->nu();
    std::vector<double> x, u;
    if (m == delta.get()) {
      delta_point(*m, x, u);
    } else {
      ASSERT_TRUE(chain_rest_position(3, {0.9, 0.1, 0.2}, m->parameters(), x, &err)) << err;
      for (std::size_t i = 0; i < x.size(); i += 6) x[i + 3] = 0.1, x[i + 5] = -0.05;
      u = {0.3, -0.5, 0.2};
    }
    for (auto [scheme, S, Ns] : {std::tuple{IntegratorScheme::SINGLE_NEWTON, 4, 1},
                                 std::tuple{IntegratorScheme::SINGLE_NEWTON, 3, 2},
                                 std::tuple{IntegratorScheme::SINGLE_NEWTON, 1, 3},
                                 std::tuple{IntegratorScheme::SIMPLIFIED_NEWTON, 4, 1},
                                 std::tuple{IntegratorScheme::SIMPLIFIED_NEWTON, 3, 2},
                                 std::tuple{IntegratorScheme::SIMPLIFIED_NEWTON, 2, 1},
                                 std::tuple{IntegratorScheme::SIMPLIFIED_NEWTON, 1, 3}}) {
      const double Ts = m == delta.get() ? 0.02 : 0.25;
      auto a = make(*m, scheme, S, Ns, Ts);
      auto b = make(plain, scheme, S, Ns, Ts);
      auto ma = a->make_memory(), mb = b->make_memory();
      std::vector<double> pa(static_cast<std::size_t>(nx)), pb(pa);
      Eigen::MatrixXd da(nx, nw), db(nx, nw);
      std::vector<double> dx(static_cast<std::size_t>(nx), 1e-4), du(static_cast<std::size_t>(m->nu()), -1e-3);
      for (int it = 0; it < 5; ++it) {
        ASSERT_TRUE(a->integrate(x.data(), u.data(), nullptr, ma, pa.data(), da.data()).ok());
        ASSERT_TRUE(b->integrate(x.data(), u.data(), nullptr, mb, pb.data(), db.data()).ok());
        const double scale = 1.0 + mb.Kw.cwiseAbs().maxCoeff();
        EXPECT_LT((Eigen::Map<Eigen::VectorXd>(pa.data(), nx) - Eigen::Map<Eigen::VectorXd>(pb.data(), nx))
                      .cwiseAbs()
                      .maxCoeff(),
                  1e-13)
            << m->info().name << " " << to_string(scheme) << " S=" << S << " Ns=" << Ns << " call " << it;
        EXPECT_LT((da - db).cwiseAbs().maxCoeff(), 1e-12)
            << m->info().name << " " << to_string(scheme) << " S=" << S << " call " << it;
        EXPECT_LT((ma.K - mb.K).cwiseAbs().maxCoeff(), 1e-12 * (1.0 + mb.K.cwiseAbs().maxCoeff()));
        EXPECT_LT((ma.Kw - mb.Kw).cwiseAbs().maxCoeff(), 1e-12 * scale);
        a->lift(ma, dx.data(), du.data());
        b->lift(mb, dx.data(), du.data());
      }
    }
  }
}

TEST(IntegratorLift, LiftingPredictsTheNewSolution) {
  // K <- K~ + K~^w dw (eq. 11) is a first-order prediction: after a small dw
  // the lifted K is much closer to the converged K(w + dw) than K~ is.
  auto m = delta_robot();
  ASSERT_TRUE(m);
  std::vector<double> x, u;
  delta_point(*m, x, u);
  for (auto sc : {IntegratorScheme::EXACT_LIFTED, IntegratorScheme::SINGLE_NEWTON}) {
    auto in = make(*m, sc, 4, 1, 0.02);
    auto mem = in->make_memory();
    std::vector<double> phi(18), d(18 * 21);
    for (int it = 0; it < 30; ++it)
      ASSERT_TRUE(in->integrate(x.data(), u.data(), nullptr, mem, phi.data(), d.data()).ok());
    std::vector<double> dx(18, 0.0), du = {0.3, -0.1, 0.2};
    dx[6] = 0.01;
    dx[12] = 0.002;
    std::vector<double> x2 = x, u2 = u;
    for (int i = 0; i < 18; ++i) x2[i] += dx[i];
    for (int i = 0; i < 3; ++i) u2[i] += du[i];
    auto ref = make(*m, IntegratorScheme::EXACT_LIFTED, 4, 1, 0.02);
    auto mref = ref->make_memory();
    for (int it = 0; it < 10; ++it)
      ASSERT_TRUE(ref->integrate(x2.data(), u2.data(), nullptr, mref, phi.data(), d.data()).ok());
    const double before = (mem.K - mref.K).cwiseAbs().maxCoeff();
    Eigen::VectorXd expect = mem.K + mem.Kw.leftCols(18) * Eigen::Map<Eigen::VectorXd>(dx.data(), 18) +
                             mem.Kw.rightCols(3) * Eigen::Map<Eigen::VectorXd>(du.data(), 3);
    in->lift(mem, dx.data(), du.data());
    EXPECT_LT((mem.K - expect).cwiseAbs().maxCoeff(), 1e-12);
    const double after = (mem.K - mref.K).cwiseAbs().maxCoeff();
    std::printf("lift %s: |K - K*(w+dw)| %.2e before, %.2e after lifting\n", to_string(sc), before,
                after);
    EXPECT_LT(after, 0.02 * before);
  }
}

// ---------------------------------------------------------------------------
// Delta robot: constraint drift
// ---------------------------------------------------------------------------

TEST(IntegratorDeltaRobot, ConstraintDriftAfterOneSecondIsSmall) {
  auto m = delta_robot();
  ASSERT_TRUE(m);
  std::vector<double> x, u;
  std::string err;
  ASSERT_TRUE(delta_robot_consistent_state({0.0, 0.0, -0.565685424949238}, m->parameters(), x,
                                           nullptr, false, &err))
      << err;
  // Constant torques off the holding torque, so that the robot moves.
  x[12] += 0.01;
  x[13] -= 0.006;
  x[14] += 0.004;
  u = {0.0, 0.0, 0.0};
  const auto& prm = m->parameters();
  const double l_arm = prm[DeltaRobot::L_ARM];
  auto GTv = [&](const std::vector<double>& s) {
    // d c_k / dt = 2 d_k^T (pdot - R_k a_k'(theta_k) thetadot_k)
    const double ca[3] = {1.0, -0.5, -0.5}, sa[3] = {0.0, std::sqrt(0.75), -std::sqrt(0.75)};
    double mx = 0;
    for (int k = 0; k < 3; ++k) {
      const double ct = std::cos(s[k]), st = std::sin(s[k]);
      const double e[3] = {l_arm * ca[k] * ct, l_arm * sa[k] * ct, l_arm * st};
      const double ep[3] = {-l_arm * ca[k] * st, -l_arm * sa[k] * st, l_arm * ct};
      double v = 0;
      for (int i = 0; i < 3; ++i) v += 2 * (s[3 + i] - e[i]) * (s[9 + i] - ep[i] * s[6 + k]);
      mx = std::max(mx, std::abs(v));
    }
    return mx;
  };
  for (auto sc : {IntegratorScheme::STANDARD, IntegratorScheme::EXACT_LIFTED}) {
    auto in = make(*m, sc, 4, 1, 0.02, 10);
    auto mem = in->make_memory();
    std::vector<double> s = x, phi(18), d(18 * 21);
    double cmax = 0, gmax = 0;
    for (int k = 0; k < 50; ++k) {
      // Lifted: three calls per interval so that the step is converged.
      for (int it = 0; it < (sc == IntegratorScheme::STANDARD ? 1 : 3); ++it)
        ASSERT_TRUE(in->integrate(s.data(), u.data(), nullptr, mem, phi.data(), d.data()).ok());
      s = phi;
      const auto c = delta_robot_constraints(s.data(), prm);
      for (double ci : c) cmax = std::max(cmax, std::abs(ci));
      gmax = std::max(gmax, GTv(s));
    }
    const double moved = std::abs(s[3] - x[3]) + std::abs(s[4] - x[4]) + std::abs(s[5] - x[5]);
    std::printf("delta robot 1 s, %s S=4 Ts=0.02: max |c(q)| = %.2e m^2, max |G^T v| = %.2e m^2/s, "
                "nacelle moved %.3f m\n",
                to_string(sc), cmax, gmax, moved);
    EXPECT_GT(moved, 0.01);  // it does move
    // Measured (Release, this machine): max |c| ~ 8e-16 m^2, max |G^T v| ~ 2e-17 m^2/s,
    // i.e. round-off level; asserted with a margin of ~1000.
    EXPECT_LT(cmax, 1e-12);
    EXPECT_LT(gmax, 1e-13);
  }
}

// ---------------------------------------------------------------------------
// Bad input, singular matrices, no allocation
// ---------------------------------------------------------------------------

TEST(IntegratorBadInput, NonFiniteInputsAreReportedWithoutCrash) {
  auto m = delta_robot();
  ASSERT_TRUE(m);
  std::vector<double> x, u;
  delta_point(*m, x, u);
  std::vector<double> p = m->parameters();
  for (auto sc : kAllSchemes) {
    auto in = make(*m, sc, 4, 1, 0.02);
    auto mem = in->make_memory();
    std::vector<double> phi(18), d(18 * 21);
    auto xb = x;
    xb[5] = NAN;
    auto r = in->integrate(xb.data(), u.data(), nullptr, mem, phi.data(), d.data());
    EXPECT_EQ(r.status, IntegratorStatus::NON_FINITE_INPUT);
    EXPECT_STREQ(r.message, "x: non-finite value");
    auto ub = u;
    ub[1] = INFINITY;
    r = in->integrate(x.data(), ub.data(), nullptr, mem, phi.data(), d.data());
    EXPECT_EQ(r.status, IntegratorStatus::NON_FINITE_INPUT);
    EXPECT_STREQ(r.message, "u: non-finite value");
    auto pb = p;
    pb[0] = NAN;
    r = in->integrate(x.data(), u.data(), pb.data(), mem, phi.data(), d.data());
    EXPECT_EQ(r.status, IntegratorStatus::NON_FINITE_INPUT);
    EXPECT_STREQ(r.message, "p: non-finite value");
    IntervalMemory bad;
    r = in->integrate(x.data(), u.data(), nullptr, bad, phi.data(), d.data());
    EXPECT_EQ(r.status, IntegratorStatus::BAD_MEMORY);
    // Still works afterwards.
    r = in->integrate(x.data(), u.data(), p.data(), mem, phi.data(), d.data());
    EXPECT_TRUE(r.ok()) << r.message;
  }
}

TEST(IntegratorBadInput, SingularNewtonMatrixIsReported) {
  ModelAdapter<SingularDae> m({});
  const double x[1] = {0.3}, u[1] = {0.1};
  for (auto sc : kAllSchemes) {
    auto in = make(m, sc, 3, 2, 0.1);
    if (!in) continue;
    auto mem = in->make_memory();
    double phi[1], d[2];
    for (int it = 0; it < 2; ++it) {  // first (exact) and later (inexact) calls
      auto r = in->integrate(x, u, nullptr, mem, phi, d);
      EXPECT_EQ(r.status, IntegratorStatus::SINGULAR_MATRIX) << to_string(sc);
    }
  }
}

/// x1' = lambda x1, x2' = -x2: linear, so Gauss collocation gives the (S, S)
/// Pade approximant R(lambda h) of exp exactly.
struct LinearPair {
  static ModelInfo make_info(const double*) {
    ModelInfo i;
    i.name = "linear_pair";
    i.nx = 2;
    i.nz = 0;
    i.nu = 1;
    i.parameters = {ParameterInfo{"lambda", 0.0, ParameterKind::PHYSICAL, "x1' = lambda x1"}};
    return i;
  }
  explicit LinearPair(const double* p) : lambda(p[0]) {}
  double lambda;
  template <class T, class P>
  void residual(const T* xd, const T* x, const T*, const T* u, const P*, T* f) const {
    f[0] = xd[0] - lambda * x[0] - 0.0 * u[0];
    f[1] = xd[1] + x[1];
  }
};
TEST(IntegratorExactNewton, SingularDiagonalBlockFallsBackToPivotedLu) {
  // S = 2, Ts = 1, lambda = 1 / a_11 = 4: the first diagonal block of the
  // collocation matrix (1 - h a_11 lambda in the x1 row) is singular, the
  // whole matrix is not (R(4) = (1 + 2 + 16/12) / (1 - 2 + 16/12) = 13). The
  // block LU must detect the zero pivot and use the pivoted LU instead.
  const double Ts = 1.0;
  CollocationTableau tab;
  std::string err;
  ASSERT_TRUE(gauss_legendre_tableau(2, &tab, &err)) << err;
  const double lambda = 1.0 / (Ts * tab.A(0, 0));
  const double z = lambda * Ts;
  const double R = (1 + z / 2 + z * z / 12) / (1 - z / 2 + z * z / 12);
  EXPECT_NEAR(R, 13.0, 1e-9);
  ModelAdapter<LinearPair> m({lambda});
  for (auto sc : {IntegratorScheme::STANDARD, IntegratorScheme::EXACT_LIFTED,
                  IntegratorScheme::INEXACT_REUSE}) {
    auto in = make(m, sc, 2, 1, Ts, 3);
    ASSERT_TRUE(in);
    auto mem = in->make_memory();
    const double x[2] = {0.7, 1.0}, u[1] = {0.0};
    double phi[2], d[6];
    for (int it = 0; it < 3; ++it) {
      const auto r = in->integrate(x, u, nullptr, mem, phi, d);
      ASSERT_TRUE(r.ok()) << to_string(sc) << ": " << r.message;
    }
    EXPECT_NEAR(phi[0], R * x[0], 1e-9 * R) << to_string(sc);
    EXPECT_NEAR(d[0], R, 1e-9 * R) << to_string(sc);  // dphi1/dx1
    const double z2 = -Ts, R2 = (1 + z2 / 2 + z2 * z2 / 12) / (1 - z2 / 2 + z2 * z2 / 12);
    EXPECT_NEAR(phi[1], R2 * x[1], 1e-12) << to_string(sc);
  }
}

TEST(IntegratorAllocation, IntegrateAndLiftDoNotAllocate) {
  auto m = delta_robot();
  ASSERT_TRUE(m);
  std::vector<double> x, u;
  delta_point(*m, x, u);
  std::vector<double> dx(18, 1e-4), du(3, 1e-3);
  for (auto sc : kAllSchemes)
    for (auto [S, Ns] : {std::pair{4, 1}, std::pair{3, 2}, std::pair{1, 3}}) {
      auto in = make(*m, sc, S, Ns, 0.02);
      auto mem = in->make_memory();
      std::vector<double> phi(18), d(18 * 21);
      test::AllocationCounter counter;
      for (int it = 0; it < 3; ++it) {  // includes the first (initializing) call
        ASSERT_TRUE(in->integrate(x.data(), u.data(), nullptr, mem, phi.data(), d.data()).ok());
        in->lift(mem, dx.data(), du.data());
      }
      EXPECT_EQ(counter.count(), 0u) << to_string(sc) << " S=" << S << " Ns=" << Ns;
    }
}

TEST(IntegratorTable1, OperationCounts) {
  auto m = delta_robot();
  ASSERT_TRUE(m);
  const double nk = 21, nw = 21;
  const double n4 = 4 * nk;
  auto f = [&](IntegratorScheme sc, int S, int Ns) { return make(*m, sc, S, Ns, 0.02)->table1_flops(); };
  EXPECT_DOUBLE_EQ(f(IntegratorScheme::STANDARD, 4, 1), 2 * 2.0 / 3 * n4 * n4 * n4 + 2 * n4 * n4 * (nw + 5));
  EXPECT_DOUBLE_EQ(f(IntegratorScheme::EXACT_LIFTED, 4, 1), 2.0 / 3 * n4 * n4 * n4 + 2 * n4 * n4 * (nw + 1));
  EXPECT_DOUBLE_EQ(f(IntegratorScheme::SIMPLIFIED_NEWTON, 4, 1), 16.0 / 3 * nk * nk * nk + 16 * nk * nk * (nw + 1));
  EXPECT_DOUBLE_EQ(f(IntegratorScheme::SIMPLIFIED_NEWTON, 3, 2), 10.0 / 3 * nk * nk * nk + 2 * 10 * nk * nk * (nw + 1));
  EXPECT_DOUBLE_EQ(f(IntegratorScheme::SINGLE_NEWTON, 4, 1), 2.0 / 3 * nk * nk * nk + 8 * nk * nk * (nw + 1));
  // The ordering of Table 1: single < simplified < lifted < standard.
  EXPECT_LT(f(IntegratorScheme::SINGLE_NEWTON, 3, 2), f(IntegratorScheme::SIMPLIFIED_NEWTON, 3, 2));
  EXPECT_LT(f(IntegratorScheme::SIMPLIFIED_NEWTON, 3, 2), f(IntegratorScheme::INEXACT_REUSE, 3, 2));
  EXPECT_LT(f(IntegratorScheme::INEXACT_REUSE, 3, 2), f(IntegratorScheme::EXACT_LIFTED, 3, 2));
  EXPECT_LT(f(IntegratorScheme::EXACT_LIFTED, 3, 2), f(IntegratorScheme::STANDARD, 3, 2));
}
