#include <gtest/gtest.h>

#include <cmath>

#include "liftmpc/models/chain.hpp"
#include "liftmpc/registry.hpp"

using namespace liftmpc;

namespace {
// Published reference rest positions (benchmark spec section 2, acados chain example).
const std::vector<double> kXref3 = {0.5004512, 0, -0.1255946, 0, 0, 0,
                                    0.9997706, 0, 0.06279253, 0, 0, 0};
const std::vector<double> kXref4 = {0.3322328, 0, -0.2503833, 0, 0, 0, 0.6704168, 0, -0.1798694,
                                    0, 0, 0, 0.9977296, 0, 0.2033002, 0, 0, 0};
const std::vector<double> kXref5 = {0.2454736, 0, -0.3694192, 0, 0, 0, 0.5049815, 0, -0.4238242,
                                    0, 0, 0, 0.7545492, 0, -0.1528860, 0, 0, 0,
                                    0.9945382, 0, 0.4185054, 0, 0, 0};
}  // namespace

class ChainRest : public ::testing::TestWithParam<int> {};

TEST_P(ChainRest, MatchesPublishedReference) {
  const int nm = GetParam();
  const auto& xref = nm == 3 ? kXref3 : nm == 4 ? kXref4 : kXref5;
  const int n = static_cast<int>(xref.size());
  ASSERT_EQ(n, 6 * (nm - 1));
  const std::array<double, 3> end = {xref[n - 6], xref[n - 5], xref[n - 4]};
  std::vector<double> params = Chain::make_info().default_parameters();
  params[0] = nm;
  std::vector<double> x;
  std::string err;
  ASSERT_TRUE(chain_rest_position(nm, end, params, x, &err)) << err;
  ASSERT_EQ(x.size(), xref.size());
  for (int i = 0; i < n; ++i) EXPECT_NEAR(x[i], xref[i], 1e-6) << "component " << i;

  // It is a rest point of the model with u = 0.
  auto model = create_model("chain", params, &err);
  ASSERT_TRUE(model) << err;
  ASSERT_EQ(model->nx(), n);
  std::vector<double> xd(n, 0.0), f(n);
  const double u[3] = {0, 0, 0};
  model->residual(xd.data(), x.data(), nullptr, u, model->parameters().data(), f.data());
  for (int i = 0; i < n; ++i) EXPECT_LT(std::abs(f[i]), 1e-9) << "row " << i;
}

INSTANTIATE_TEST_SUITE_P(Published, ChainRest, ::testing::Values(3, 4, 5));

TEST(Chain, RestPositionLargeChainAndErrors) {
  std::vector<double> x;
  std::string err;
  std::vector<double> params = Chain::make_info().default_parameters();
  params[0] = 10;
  ASSERT_TRUE(chain_rest_position(10, {1.0, 0.0, 0.0}, params, x, &err)) << err;
  EXPECT_EQ(x.size(), 54u);
  ASSERT_TRUE(chain_rest_position(2, {1.0, 0.0, 0.0}, {}, x, &err)) << err;
  EXPECT_EQ(x.size(), 6u);
  EXPECT_FALSE(chain_rest_position(1, {1.0, 0.0, 0.0}, {}, x, &err));
  EXPECT_NE(err.find("nm"), std::string::npos) << err;
  EXPECT_FALSE(chain_rest_position(5, {1.0, 0.0, 0.0}, params, x, &err));  // params[0] = 10
  EXPECT_NE(err.find("nm"), std::string::npos) << err;
  EXPECT_FALSE(chain_rest_position(4, {NAN, 0.0, 0.0}, {}, x, &err));
  EXPECT_NE(err.find("end_point"), std::string::npos) << err;
}

TEST(Chain, Dimensions) {
  for (int nm : {2, 4, 20}) {
    std::string err;
    auto model = create_model("chain", {double(nm), 0.03, 1.0, 0.033, 9.81}, &err);
    ASSERT_TRUE(model) << err;
    EXPECT_EQ(model->nx(), 6 * (nm - 1));
    EXPECT_EQ(model->nz(), 0);
    EXPECT_EQ(model->nu(), 3);
    EXPECT_EQ(static_cast<int>(model->info().state_names.size()), model->nx());
  }
}
