// The runtime model interface has no Ceres and no Eigen: a translation unit that
// includes the model headers (interface, registry, the compiled models' functors)
// first must not see ceres/jet.h or Eigen/Core. Fails to compile otherwise.
#include "liftmpc/model.hpp"
#include "liftmpc/models/chain.hpp"
#include "liftmpc/models/delta_robot.hpp"
#include "liftmpc/models/mass_spring.hpp"
#include "liftmpc/models/pendulum.hpp"
#include "liftmpc/registry.hpp"

#if defined(CERES_PUBLIC_JET_H_)
#error "liftmpc/model.hpp (or a model header) pulls in ceres/jet.h"
#endif
#if defined(EIGEN_CORE_H)
#error "liftmpc/model.hpp (or a model header) pulls in Eigen"
#endif

#include <gtest/gtest.h>

namespace liftmpc {
namespace {

// A Model written against the interface alone (as an expression model would be).
class Affine final : public Model {
 public:
  Affine() {
    info_.name = "affine";
    info_.nx = 1;
    info_.nu = 1;
    info_.output_names = {"x"};
    info_.output_uses_u = {false};
  }
  std::unique_ptr<ModelWorkspace> make_workspace() const override {
    return std::make_unique<ModelWorkspace>();
  }
  void residual(const double* xd, const double* x, const double*, const double* u, const double*,
                double* f) const override {
    f[0] = xd[0] - (2.0 * x[0] + u[0]);
  }
  void residual_jacobian(const double* xd, const double* x, const double* z, const double* u,
                         const double* p, double* f, double* jac, ModelWorkspace&) const override {
    residual(xd, x, z, u, p, f);
    jac[0] = 1.0;   // xdot
    jac[1] = -2.0;  // x
    jac[2] = -1.0;  // u
  }
  void outputs(const double* x, const double*, const double*, double* y) const override { y[0] = x[0]; }
  void outputs_jacobian(const double* x, const double*, const double*, double* y, double* jac,
                        ModelWorkspace&) const override {
    y[0] = x[0];
    jac[0] = 1.0;
    jac[1] = 0.0;
  }
};

TEST(ModelHeader, InterfaceWithoutCeresOrEigen) {
  Affine m;
  auto ws = m.make_workspace();
  // The interface's default residual_directional goes through residual_jacobian.
  const double xd = 0.5, x = 1.0, u = 3.0, dx = 2.0, du = -1.0;
  double f = 0.0, df = 0.0;
  m.residual_directional(&xd, &x, nullptr, &u, nullptr, 1, nullptr, &dx, nullptr, &du, &f, &df, *ws);
  EXPECT_DOUBLE_EQ(f, 0.5 - 5.0);
  EXPECT_DOUBLE_EQ(df, -2.0 * dx - du);
  // The compiled models are reachable through the registry without the adapter header.
  std::string error;
  auto p = create_model("pendulum", {}, &error);
  ASSERT_TRUE(p) << error;
  EXPECT_EQ(p->nx(), 4);
}

}  // namespace
}  // namespace liftmpc
