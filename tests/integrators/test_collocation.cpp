// Gauss-Legendre tableaus against closed forms, and the Simplified / Single
// Newton transformations against the published reference values.
#include <gtest/gtest.h>

#include <Eigen/Dense>
#include <Eigen/Eigenvalues>
#include <cmath>
#include <complex>

#include "liftmpc/collocation.hpp"

using namespace liftmpc;

namespace {
CollocationTableau tableau(int S) {
  CollocationTableau t;
  std::string err;
  EXPECT_TRUE(gauss_legendre_tableau(S, &t, &err)) << err;
  return t;
}
}  // namespace

TEST(Collocation, GaussS1ClosedForm) {
  const auto t = tableau(1);
  EXPECT_NEAR(t.c[0], 0.5, 1e-15);
  EXPECT_NEAR(t.A(0, 0), 0.5, 1e-15);
  EXPECT_NEAR(t.b[0], 1.0, 1e-15);
}

TEST(Collocation, GaussS2ClosedForm) {
  const auto t = tableau(2);
  const double r3 = std::sqrt(3.0);
  EXPECT_NEAR(t.c[0], 0.5 - r3 / 6, 1e-15);
  EXPECT_NEAR(t.c[1], 0.5 + r3 / 6, 1e-15);
  EXPECT_NEAR(t.A(0, 0), 0.25, 1e-15);
  EXPECT_NEAR(t.A(0, 1), 0.25 - r3 / 6, 1e-15);
  EXPECT_NEAR(t.A(1, 0), 0.25 + r3 / 6, 1e-15);
  EXPECT_NEAR(t.A(1, 1), 0.25, 1e-15);
  EXPECT_NEAR(t.b[0], 0.5, 1e-15);
  EXPECT_NEAR(t.b[1], 0.5, 1e-15);
}

TEST(Collocation, GaussS3ClosedForm) {
  const auto t = tableau(3);
  const double r = std::sqrt(15.0);
  Eigen::Vector3d c(0.5 - r / 10, 0.5, 0.5 + r / 10), b(5.0 / 18, 4.0 / 9, 5.0 / 18);
  Eigen::Matrix3d A;
  A << 5.0 / 36, 2.0 / 9 - r / 15, 5.0 / 36 - r / 30,  //
      5.0 / 36 + r / 24, 2.0 / 9, 5.0 / 36 - r / 24,   //
      5.0 / 36 + r / 30, 2.0 / 9 + r / 15, 5.0 / 36;
  EXPECT_LT((t.c - c).cwiseAbs().maxCoeff(), 1e-15);
  EXPECT_LT((t.b - b).cwiseAbs().maxCoeff(), 1e-15);
  EXPECT_LT((t.A - A).cwiseAbs().maxCoeff(), 1e-15);
}

TEST(Collocation, GaussS4OrderConditions) {
  // Gauss S = 4: B(8) (quadrature order 8) and C(4) (stage order 4).
  const auto t = tableau(4);
  for (int i = 1; i < 4; ++i) EXPECT_LT(t.c[i - 1], t.c[i]);
  for (int k = 1; k <= 8; ++k) {
    double s = 0;
    for (int j = 0; j < 4; ++j) s += t.b[j] * std::pow(t.c[j], k - 1);
    EXPECT_NEAR(s, 1.0 / k, 1e-15) << "B(" << k << ")";
  }
  for (int k = 1; k <= 4; ++k)
    for (int i = 0; i < 4; ++i) {
      double s = 0;
      for (int j = 0; j < 4; ++j) s += t.A(i, j) * std::pow(t.c[j], k - 1);
      EXPECT_NEAR(s, std::pow(t.c[i], k) / k, 1e-15) << "C(" << k << ") row " << i;
    }
  // B(9) must fail: the order is exactly 8 (catches a tableau of the wrong family).
  double s = 0;
  for (int j = 0; j < 4; ++j) s += t.b[j] * std::pow(t.c[j], 8);
  EXPECT_GT(std::abs(s - 1.0 / 9), 1e-6);
}

TEST(Collocation, RejectsBadStageCount) {
  CollocationTableau t;
  std::string err;
  EXPECT_FALSE(gauss_legendre_tableau(0, &t, &err));
  EXPECT_NE(err.find("integrator.stages"), std::string::npos) << err;
}

TEST(Collocation, SimplifiedTransformReproducesReferenceEigenvalues) {
  // Reference eigenvalues of inv(A) (single-newton spec, "Simplified Newton").
  struct Ref { int S; std::vector<std::complex<double>> ev; };
  const Ref refs[] = {
      {3, {{4.644370709252, 0}, {3.677814645374, 3.508761919567}}},
      {4, {{4.207578794359, 5.314836083714}, {5.792421205641, 1.734468257869}}},
  };
  for (const auto& ref : refs) {
    const auto t = tableau(ref.S);
    SimplifiedNewtonTransform tr;
    std::string err;
    ASSERT_TRUE(simplified_newton_transform(t.A, &tr, &err)) << err;
    EXPECT_LT(tr.reconstruction_error, 1e-12);
    ASSERT_EQ(tr.blocks.size(), ref.ev.size());
    for (const auto& e : ref.ev) {
      bool found = false;
      for (const auto& b : tr.blocks)
        if (std::abs(b.alpha - e.real()) < 1e-10 && std::abs(b.beta - e.imag()) < 1e-10)
          found = true;
      EXPECT_TRUE(found) << "S=" << ref.S << " eigenvalue " << e;
    }
    // V Lambda inv(V) = inv(A) and the 2x2 blocks have the orientation of eq. (18).
    EXPECT_LT((tr.V * tr.Lambda * tr.Vinv - t.A.inverse()).cwiseAbs().maxCoeff(), 1e-12);
    for (const auto& b : tr.blocks)
      if (b.complex) {
        EXPECT_GT(b.beta, 0);
        EXPECT_DOUBLE_EQ(tr.Lambda(b.index, b.index + 1), -b.beta);
        EXPECT_DOUBLE_EQ(tr.Lambda(b.index + 1, b.index), b.beta);
      }
  }
}

TEST(Collocation, SingleNewtonApproximationAndContractionTable) {
  // single-newton spec: max |A~ - A| and rho(I - inv(I - z A~)(I - z A)).
  const std::complex<double> zs[] = {{-1, 0}, {-10, 0}, {-100, 0}, {-10000, 0}, {0, 5}};
  const double rho3[] = {0.058, 0.083, 0.045, 0.005, 0.249};
  const double rho4[] = {0.050, 0.088, 0.073, 0.017, 0.279};
  for (int S : {3, 4}) {
    const auto t = tableau(S);
    SingleNewtonTableau sn;
    std::string err;
    ASSERT_TRUE(single_newton_tableau(S, &sn, &err)) << err;
    const double dmax = (sn.Atilde - t.A).cwiseAbs().maxCoeff();
    EXPECT_NEAR(dmax, S == 3 ? 0.0642 : 0.0920, 5e-5) << "S=" << S;
    // A~ has the single eigenvalue tau (multiplicity S): (A~ - tau I)^S = 0.
    Eigen::MatrixXd N = sn.Atilde - sn.tau * Eigen::MatrixXd::Identity(S, S), P = N;
    for (int k = 1; k < S; ++k) P = P * N;
    EXPECT_LT(P.cwiseAbs().maxCoeff(), 1e-12);
    // W (I - E) is unit upper triangular (spec identity).
    const Eigen::MatrixXd U = sn.W * (Eigen::MatrixXd::Identity(S, S) - sn.E);
    for (int i = 0; i < S; ++i) {
      EXPECT_NEAR(U(i, i), 1.0, 1e-12);
      for (int j = 0; j < i; ++j) EXPECT_NEAR(U(i, j), 0.0, 1e-12);
    }
    for (int k = 0; k < 5; ++k) {
      const double rho = newton_contraction_rate(t.A, sn.Atilde, zs[k]);
      EXPECT_NEAR(rho, S == 3 ? rho3[k] : rho4[k], 0.0005 + 1e-12)
          << "S=" << S << " z=" << zs[k];
    }
  }
}

TEST(Collocation, SingleNewtonWrongStageOrderDiverges) {
  // The spec's warning: with the stages reversed the iteration does not contract.
  const auto t = tableau(3);
  SingleNewtonTableau sn;
  ASSERT_TRUE(single_newton_tableau(3, &sn));
  const Eigen::MatrixXd Ar = t.A.reverse();  // reverse rows and columns
  EXPECT_GT(newton_contraction_rate(Ar, sn.Atilde, {-10000, 0}), 1.0);
}

TEST(Collocation, SingleNewtonS1IsExactAndS2Unsupported) {
  SingleNewtonTableau sn;
  std::string err;
  ASSERT_TRUE(single_newton_tableau(1, &sn, &err));
  EXPECT_NEAR(sn.Atilde(0, 0), 0.5, 1e-15);
  EXPECT_FALSE(single_newton_tableau(2, &sn, &err));
  EXPECT_EQ(err, "integrator.stages: SINGLE_NEWTON supports S = 1, 3, 4; got 2");
}
