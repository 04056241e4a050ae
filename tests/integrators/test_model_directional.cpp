// Model::residual_directional (forward directional derivatives, used by the
// inexact lifted integrators for the right-hand side of eq. 12b) against
// residual_jacobian * seeds, for every registered model, for several numbers
// of directions around the Jet stride, with zero (nullptr) seeds, without
// allocation; and the default (Jacobian-based) implementation of the base class.
#include <gtest/gtest.h>

#include <Eigen/Dense>
#include <random>
#include <vector>

#include "alloc_counter.hpp"
#include "liftmpc/model.hpp"
#include "liftmpc/registry.hpp"

using namespace liftmpc;

namespace {

/// Forwards everything to another model except residual_directional, so the
/// base class's default implementation is used.
class ForwardingModel final : public Model {
 public:
  explicit ForwardingModel(const Model& m) : m_(m) {
    info_ = m.info();
    params_ = m.parameters();
  }
  std::unique_ptr<ModelWorkspace> make_workspace() const override { return m_.make_workspace(); }
  void residual(const double* xd, const double* x, const double* z, const double* u,
                const double* p, double* f) const override {
    m_.residual(xd, x, z, u, p, f);
  }
  void residual_jacobian(const double* xd, const double* x, const double* z, const double* u,
                         const double* p, double* f, double* jac,
                         ModelWorkspace& ws) const override {
    m_.residual_jacobian(xd, x, z, u, p, f, jac, ws);
  }
  void outputs(const double* x, const double* u, const double* p, double* y) const override {
    m_.outputs(x, u, p, y);
  }
  void outputs_jacobian(const double* x, const double* u, const double* p, double* y,
                        double* jac, ModelWorkspace& ws) const override {
    m_.outputs_jacobian(x, u, p, y, jac, ws);
  }

 private:
  const Model& m_;
};

struct Point {
  Eigen::VectorXd xd, x, z, u;
};

Point random_point(const Model& m, std::mt19937& rng) {
  std::uniform_real_distribution<double> U(-1.0, 1.0);
  Point pt{Eigen::VectorXd(m.nx()), Eigen::VectorXd(m.nx()), Eigen::VectorXd(m.nz()),
           Eigen::VectorXd(m.nu())};
  for (int i = 0; i < m.nx(); ++i) pt.xd[i] = U(rng), pt.x[i] = 0.3 * U(rng);
  for (int i = 0; i < m.nz(); ++i) pt.z[i] = U(rng);
  for (int i = 0; i < m.nu(); ++i) pt.u[i] = U(rng);
  // Keep the models away from their singular configurations.
  if (m.info().name == "delta_robot") {
    pt.x[3] = 0.05 * U(rng), pt.x[4] = 0.05 * U(rng), pt.x[5] = -0.55 + 0.05 * U(rng);
  } else if (m.info().name == "chain") {
    for (int i = 0; i < m.nx() / 6; ++i) {
      pt.x[6 * i + 0] = 0.3 * (i + 1) + 0.05 * U(rng);
      pt.x[6 * i + 1] = 0.05 * U(rng);
      pt.x[6 * i + 2] = 0.05 * U(rng);
    }
  }
  return pt;
}

/// Max relative difference between residual_directional and J * seeds, for
/// ndir directions; zero_mask bit b sets seed b (xdot, x, z, u) to nullptr.
double directional_error(const Model& m, const Point& pt, int ndir, int zero_mask,
                         std::mt19937& rng, bool expect_no_alloc) {
  const int nx = m.nx(), nz = m.nz(), nu = m.nu(), nk = m.nk();
  const double* p = m.parameters().data();
  std::normal_distribution<double> N(0.0, 1.0);
  auto rnd = [&](int r) {
    Eigen::MatrixXd M(r, ndir);
    for (int i = 0; i < M.size(); ++i) M.data()[i] = N(rng);
    return M;
  };
  Eigen::MatrixXd sxd = rnd(nx), sx = rnd(nx), sz = rnd(nz), su = rnd(nu);
  Eigen::MatrixXd* seeds[4] = {&sxd, &sx, &sz, &su};
  for (int b = 0; b < 4; ++b)
    if (zero_mask & (1 << b)) seeds[b]->setZero();
  auto ptr = [&](int b) -> const double* {
    return (zero_mask & (1 << b)) ? nullptr : seeds[b]->data();
  };
  Eigen::MatrixXd J(nk, m.n_jac_cols());
  Eigen::VectorXd f_ref(nk), f(nk);
  auto ws = m.make_workspace();
  m.residual_jacobian(pt.xd.data(), pt.x.data(), pt.z.data(), pt.u.data(), p, f_ref.data(),
                      J.data(), *ws);
  Eigen::MatrixXd seed(m.n_jac_cols(), ndir);
  seed << sxd, sx, sz, su;
  const Eigen::MatrixXd df_ref = J * seed;
  Eigen::MatrixXd df = Eigen::MatrixXd::Constant(nk, ndir, 12345.0);  // must be overwritten
  if (!expect_no_alloc) {  // the default implementation sizes its scratch on first use
    m.residual_directional(pt.xd.data(), pt.x.data(), pt.z.data(), pt.u.data(), p, ndir, ptr(0),
                           ptr(1), ptr(2), ptr(3), f.data(), df.data(), *ws);
  }
  {
    test::AllocationCounter counter;
    m.residual_directional(pt.xd.data(), pt.x.data(), pt.z.data(), pt.u.data(), p, ndir, ptr(0),
                           ptr(1), ptr(2), ptr(3), f.data(), df.data(), *ws);
    EXPECT_EQ(counter.count(), 0u) << m.info().name << ": residual_directional allocates";
  }
  EXPECT_LE((f - f_ref).lpNorm<Eigen::Infinity>(), 1e-13 * (1.0 + f_ref.lpNorm<Eigen::Infinity>()))
      << m.info().name;
  return (df - df_ref).lpNorm<Eigen::Infinity>() / (1.0 + df_ref.lpNorm<Eigen::Infinity>());
}

TEST(ModelDirectional, MatchesJacobianTimesSeedsForEveryRegisteredModel) {
  std::mt19937 rng(7);
  const auto names = model_names();
  ASSERT_GE(names.size(), 4u);
  for (const auto& name : names) {
    std::string err;
    auto m = create_model(name, {}, &err);
    ASSERT_TRUE(m) << err;
    const ForwardingModel fallback(*m);
    // Around every Jet stride in the registry (5, 8, 10, 16) and the integrators' 1 + nw.
    for (int ndir : {1, 4, 5, 7, 8, 9, 11, 16, 17, 1 + m->nx() + m->nu()}) {
      for (int mask : {0, 1, 2, 5, 8, 15}) {
        const Point pt = random_point(*m, rng);
        const double e = directional_error(*m, pt, ndir, mask, rng, true);
        EXPECT_LT(e, 1e-13) << name << " ndir " << ndir << " zero seeds " << mask;
        const double e2 = directional_error(fallback, pt, ndir, mask, rng, false);
        EXPECT_LT(e2, 1e-13) << name << " (default implementation) ndir " << ndir;
      }
    }
  }
}

TEST(ModelDirectional, JacobianAfterDirectionalIsUnaffected) {
  // The adapter's Jet workspace is shared by both methods: a directional pass
  // must not leave derivative parts behind that corrupt a later Jacobian.
  std::mt19937 rng(11);
  std::string err;
  auto m = create_model("delta_robot", {}, &err);
  ASSERT_TRUE(m) << err;
  const Point pt = random_point(*m, rng);
  const int nk = m->nk(), nc = m->n_jac_cols();
  const double* p = m->parameters().data();
  auto ws = m->make_workspace();
  Eigen::MatrixXd J1(nk, nc), J2(nk, nc), seeds(m->nx(), 13), df(nk, 13);
  seeds.setRandom();
  Eigen::VectorXd f(nk);
  m->residual_jacobian(pt.xd.data(), pt.x.data(), pt.z.data(), pt.u.data(), p, f.data(),
                       J1.data(), *ws);
  m->residual_directional(pt.xd.data(), pt.x.data(), pt.z.data(), pt.u.data(), p, 13,
                          seeds.data(), seeds.data(), nullptr, nullptr, f.data(), df.data(), *ws);
  m->residual_jacobian(pt.xd.data(), pt.x.data(), pt.z.data(), pt.u.data(), p, f.data(),
                       J2.data(), *ws);
  EXPECT_EQ((J1 - J2).cwiseAbs().maxCoeff(), 0.0);
}

TEST(ModelDirectional, LaneLayoutMatchesJacobianTimesSeeds) {
  // Model::residual_directional_lanes (directions interleaved 8 per vector) for every
  // registered model that implements it (the compiled models with a hand-written
  // tangent), 1..3 chunks, against J * seeds; the default says "not implemented".
  std::mt19937 rng(13);
  std::normal_distribution<double> N(0.0, 1.0);
  int implemented = 0;
  for (const auto& name : model_names()) {
    std::string err;
    auto m = create_model(name, {}, &err);
    ASSERT_TRUE(m) << err;
    const ForwardingModel plain(*m);
    EXPECT_FALSE(plain.has_directional_lanes());
    if (!m->has_directional_lanes()) continue;
    ++implemented;
    const int nk = m->nk(), nc = m->n_jac_cols();
    const double* p = m->parameters().data();
    auto ws = m->make_workspace();
    for (int nchunk : {1, 2, 3}) {
      const Point pt = random_point(*m, rng);
      Eigen::MatrixXd J(nk, nc), seed(nc, 8 * nchunk);
      Eigen::VectorXd f_ref(nk), f(nk);
      m->residual_jacobian(pt.xd.data(), pt.x.data(), pt.z.data(), pt.u.data(), p, f_ref.data(), J.data(), *ws);
      for (int i = 0; i < seed.size(); ++i) seed.data()[i] = N(rng);
      const Eigen::MatrixXd df_ref = J * seed;
      struct alignas(64) L8 {
        double v[8];
      };
      std::vector<L8> sl(static_cast<std::size_t>(nchunk * nc)), dl(static_cast<std::size_t>(nchunk * nk));
      for (int c = 0; c < nchunk; ++c)
        for (int v = 0; v < nc; ++v)
          for (int l = 0; l < 8; ++l) sl[static_cast<std::size_t>(c * nc + v)].v[l] = seed(v, 8 * c + l);
      {
        test::AllocationCounter counter;
        EXPECT_TRUE(m->residual_directional_lanes(pt.xd.data(), pt.x.data(), pt.z.data(), pt.u.data(), p, nchunk,
                                                  &sl[0].v[0], f.data(), &dl[0].v[0], *ws));
        EXPECT_EQ(counter.count(), 0u) << name;
      }
      EXPECT_LE((f - f_ref).lpNorm<Eigen::Infinity>(), 1e-13 * (1.0 + f_ref.lpNorm<Eigen::Infinity>())) << name;
      double e = 0;
      for (int c = 0; c < nchunk; ++c)
        for (int i = 0; i < nk; ++i)
          for (int l = 0; l < 8; ++l)
            e = std::max(e, std::abs(dl[static_cast<std::size_t>(c * nk + i)].v[l] - df_ref(i, 8 * c + l)));
      EXPECT_LT(e / (1.0 + df_ref.lpNorm<Eigen::Infinity>()), 1e-13) << name << " nchunk " << nchunk;
    }
  }
  EXPECT_GE(implemented, 2);  // delta_robot and chain
}

}  // namespace
