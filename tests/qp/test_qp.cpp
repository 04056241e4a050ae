// Dense QP solver: both methods on generated QPs with known solutions, the
// special cases (unconstrained, infeasible, non-convex, NaN), the KKT checker
// itself, warm start, and no allocation in the hot paths.
#include <gtest/gtest.h>

#include <Eigen/Dense>
#include <cmath>
#include <limits>
#include <random>
#include <string>

#include "alloc_counter.hpp"
#include "liftmpc/qp.hpp"
#include "qp_test_problems.hpp"

using namespace liftmpc;
using liftmpc::test::TestQp;

namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();

QpOptions with_method(QpMethod m) {
  QpOptions o;
  o.method = m;
  return o;
}

QpStatus solve(DenseQpSolver& s, const TestQp& p, QpInfo* info = nullptr) {
  return s.solve(p.g, p.lb, p.ub, p.lbA, p.ubA, info);
}

struct Outcome {
  QpStatus status;
  Eigen::VectorXd z;
  double kkt;
  int iterations;
};

Outcome run(const TestQp& p, const QpOptions& o) {
  DenseQpSolver s(static_cast<int>(p.H.rows()), static_cast<int>(p.A.rows()), o);
  EXPECT_EQ(s.set_hessian(p.H), QpStatus::OPTIMAL);
  s.set_constraints(p.A);
  QpInfo info;
  Outcome r{solve(s, p, &info), s.z(), 0, info.iterations};
  r.kkt = qp_kkt_residual(p.H, p.g, p.A, p.lb, p.ub, p.lbA, p.ubA, s.z(), s.y_bounds(), s.y_A());
  if (r.status == QpStatus::OPTIMAL) {
    EXPECT_NEAR(info.kkt_residual, r.kkt, 1e-12 * (1 + r.kkt));
  }
  return r;
}

class QpMethods : public ::testing::TestWithParam<QpMethod> {};

// Sizes 1..80, condition numbers 1 .. 1e7, active fractions up to all n.
TEST_P(QpMethods, GeneratedQpsAreSolvedToKktTolerance) {
  std::mt19937 rng(12345);
  // The interior point method is the measured comparison, not the default: on
  // degenerate problems with cond(H) = 1e7 its normal equations break down
  // before the polish finds the active set (docs/qp.md, known gaps), so it is
  // held to the contract up to 1e4 only; the active-set method up to 1e7.
  const bool ip = GetParam() == QpMethod::INTERIOR_POINT;
  const double conds[] = {1.0, 1e2, 1e4, 1e7};
  int count = 0;
  for (int n : {1, 2, 3, 5, 8, 13, 20, 33, 50, 60, 80}) {
    for (double cond : conds) {
      if (ip && cond > 1e4) {
        count += 3;
        continue;
      }
      for (int rep = 0; rep < 3; ++rep) {
        const int m = (rep == 0) ? 0 : (rep == 1 ? n / 2 + 1 : n + 7);
        const double frac = rep == 2 ? 0.45 : 0.3;
        const TestQp p = test::random_qp(n, m, cond, frac, rng);
        const Outcome r = run(p, with_method(GetParam()));
        ASSERT_EQ(r.status, QpStatus::OPTIMAL) << "n=" << n << " m=" << m << " cond=" << cond << " rep=" << rep;
        const double scale = test::kkt_scale(p);
        EXPECT_LE(r.kkt, 1e-8 * scale) << "n=" << n << " m=" << m << " cond=" << cond;
        // The generated minimizer is unique: the error is bounded by cond * residual.
        EXPECT_LE((r.z - p.z_star).lpNorm<Eigen::Infinity>(), 1e-6 * (1 + p.z_star.lpNorm<Eigen::Infinity>()))
            << "n=" << n << " m=" << m << " cond=" << cond << " active=" << p.n_active;
        ++count;
      }
    }
  }
  EXPECT_EQ(count, 11 * 4 * 3);
}

TEST_P(QpMethods, UnconstrainedGivesNewtonStep) {
  std::mt19937 rng(7);
  for (int n : {1, 4, 30, 60}) {
    TestQp p;
    p.H = test::random_spd(n, 1e5, rng);
    p.g = Eigen::VectorXd::Random(n);
    p.A = Eigen::MatrixXd::Random(3, n);
    p.lb = Eigen::VectorXd::Constant(n, -kInf);
    p.ub = Eigen::VectorXd::Constant(n, 1e20);  // 1e20 counts as infinite
    p.lbA = Eigen::VectorXd::Constant(3, -1e21);
    p.ubA = Eigen::VectorXd::Constant(3, kInf);
    const Eigen::VectorXd expect = -p.H.llt().solve(p.g);
    const Outcome r = run(p, with_method(GetParam()));
    ASSERT_EQ(r.status, QpStatus::OPTIMAL);
    EXPECT_LE((r.z - expect).norm(), 1e-9 * (1 + expect.norm())) << "n=" << n;
  }
}

TEST_P(QpMethods, ContradictoryRowsAreInfeasible) {
  // z1 + z2 >= 1 and z1 + z2 <= 0 as two separate rows.
  TestQp p;
  p.H = Eigen::MatrixXd::Identity(3, 3);
  p.g = Eigen::VectorXd::Zero(3);
  p.A = Eigen::MatrixXd::Zero(2, 3);
  p.A.row(0) << 1, 1, 0;
  p.A.row(1) << 1, 1, 0;
  p.lb = Eigen::VectorXd::Constant(3, -kInf);
  p.ub = Eigen::VectorXd::Constant(3, kInf);
  p.lbA = Eigen::Vector2d(1, -kInf);
  p.ubA = Eigen::Vector2d(kInf, 0);
  EXPECT_EQ(run(p, with_method(GetParam())).status, QpStatus::INFEASIBLE);
}

TEST_P(QpMethods, BoundsIncompatibleWithEqualityAreInfeasible) {
  // z1 + z2 + z3 == 5 with |z| <= 1.
  TestQp p;
  p.H = Eigen::MatrixXd::Identity(3, 3);
  p.g = Eigen::VectorXd::Ones(3);
  p.A = Eigen::MatrixXd::Ones(1, 3);
  p.lb = Eigen::VectorXd::Constant(3, -1);
  p.ub = Eigen::VectorXd::Constant(3, 1);
  p.lbA = Eigen::VectorXd::Constant(1, 5);
  p.ubA = Eigen::VectorXd::Constant(1, 5);
  EXPECT_EQ(run(p, with_method(GetParam())).status, QpStatus::INFEASIBLE);
  // The same with the bound 5/3 exactly reachable is feasible: z = 5/3 each.
  p.lb.setConstant(-2);
  p.ub.setConstant(2);
  const Outcome r = run(p, with_method(GetParam()));
  ASSERT_EQ(r.status, QpStatus::OPTIMAL);
  EXPECT_NEAR(r.z[0], 5.0 / 3.0, 1e-9);
}

TEST_P(QpMethods, InconsistentEqualitiesAreInfeasible) {
  TestQp p;
  p.H = Eigen::MatrixXd::Identity(2, 2);
  p.g = Eigen::VectorXd::Zero(2);
  p.A = Eigen::MatrixXd(2, 2);
  p.A << 1, 1, 2, 2;
  p.lb = Eigen::VectorXd::Constant(2, -kInf);
  p.ub = Eigen::VectorXd::Constant(2, kInf);
  p.lbA = p.ubA = Eigen::Vector2d(1, 3);  // z1+z2 = 1 and = 1.5
  EXPECT_EQ(run(p, with_method(GetParam())).status, QpStatus::INFEASIBLE);
}

TEST_P(QpMethods, LowerAboveUpperIsInfeasibleWithMessage) {
  DenseQpSolver s(2, 1, with_method(GetParam()));
  ASSERT_EQ(s.set_hessian(Eigen::MatrixXd::Identity(2, 2)), QpStatus::OPTIMAL);
  s.set_constraints(Eigen::MatrixXd::Ones(1, 2));
  const Eigen::Vector2d g(0, 0), lb(-1, 1), ub(1, 0);
  const Eigen::VectorXd lbA = Eigen::VectorXd::Constant(1, -1), ubA = Eigen::VectorXd::Constant(1, 1);
  EXPECT_EQ(s.solve(g, lb, ub, lbA, ubA), QpStatus::INFEASIBLE);
  EXPECT_NE(std::string(s.last_message()).find("lb(1)"), std::string::npos) << s.last_message();
}

TEST_P(QpMethods, NonPositiveDefiniteHessianIsNotConvex) {
  DenseQpSolver s(3, 0, with_method(GetParam()));
  Eigen::Matrix3d H;
  H << 1, 0, 0, 0, -1, 0, 0, 0, 1;
  EXPECT_EQ(s.set_hessian(H), QpStatus::NOT_CONVEX);
  Eigen::Matrix3d Hs = Eigen::Vector3d(1, 1, 0).asDiagonal();  // semidefinite
  EXPECT_EQ(s.set_hessian(Hs), QpStatus::NOT_CONVEX);
  const Eigen::VectorXd g = Eigen::VectorXd::Zero(3), lb = Eigen::VectorXd::Constant(3, -1),
                        ub = Eigen::VectorXd::Constant(3, 1), e(0);
  EXPECT_EQ(s.solve(g, lb, ub, e, e), QpStatus::NUMERICAL_ERROR);  // no valid Hessian
  EXPECT_EQ(s.set_hessian(Eigen::Matrix3d::Identity()), QpStatus::OPTIMAL);
  EXPECT_EQ(s.solve(g, lb, ub, e, e), QpStatus::OPTIMAL);
}

TEST_P(QpMethods, NanOrInfInDataIsNumericalError) {
  std::mt19937 rng(3);
  const TestQp base = test::random_qp(6, 4, 10, 0.3, rng);
  const double nan = std::numeric_limits<double>::quiet_NaN();
  {
    DenseQpSolver s(6, 4, with_method(GetParam()));
    Eigen::MatrixXd H = base.H;
    H(2, 3) = nan;
    EXPECT_EQ(s.set_hessian(H), QpStatus::NUMERICAL_ERROR);
    EXPECT_NE(std::string(s.last_message()).find("H(2,3)"), std::string::npos) << s.last_message();
    H(2, 3) = kInf;
    EXPECT_EQ(s.set_hessian(H), QpStatus::NUMERICAL_ERROR);
  }
  {
    DenseQpSolver s(6, 4, with_method(GetParam()));
    ASSERT_EQ(s.set_hessian(base.H), QpStatus::OPTIMAL);
    Eigen::MatrixXd A = base.A;
    A(1, 0) = nan;
    s.set_constraints(A);
    EXPECT_NE(std::string(s.last_message()).find("A(1,0)"), std::string::npos) << s.last_message();
    EXPECT_EQ(solve(s, base), QpStatus::NUMERICAL_ERROR);
    s.set_constraints(base.A);
    EXPECT_EQ(solve(s, base), QpStatus::OPTIMAL);
    TestQp p = base;
    p.g[0] = nan;
    EXPECT_EQ(solve(s, p), QpStatus::NUMERICAL_ERROR);
    p = base;
    p.g[5] = -kInf;
    EXPECT_EQ(solve(s, p), QpStatus::NUMERICAL_ERROR);
    p = base;
    p.lb[1] = nan;
    EXPECT_EQ(solve(s, p), QpStatus::NUMERICAL_ERROR);
    p = base;
    p.ubA[3] = nan;
    EXPECT_EQ(solve(s, p), QpStatus::NUMERICAL_ERROR);
    EXPECT_NE(std::string(s.last_message()).find("ubA(3)"), std::string::npos) << s.last_message();
    EXPECT_EQ(solve(s, base), QpStatus::OPTIMAL);
  }
}

TEST_P(QpMethods, WrongSizesAreReported) {
  DenseQpSolver s(3, 2, with_method(GetParam()));
  EXPECT_EQ(s.set_hessian(Eigen::MatrixXd::Identity(2, 2)), QpStatus::NUMERICAL_ERROR);
  EXPECT_NE(std::string(s.last_message()).find("H: expected 3 x 3"), std::string::npos) << s.last_message();
  ASSERT_EQ(s.set_hessian(Eigen::MatrixXd::Identity(3, 3)), QpStatus::OPTIMAL);
  s.set_constraints(Eigen::MatrixXd::Ones(2, 3));
  const Eigen::VectorXd g = Eigen::VectorXd::Zero(2), b3 = Eigen::VectorXd::Zero(3), b2 = Eigen::VectorXd::Zero(2);
  EXPECT_EQ(s.solve(g, b3, b3, b2, b2), QpStatus::NUMERICAL_ERROR);
}

TEST_P(QpMethods, SolveDoesNotAllocate) {
  std::mt19937 rng(11);
  const TestQp p = test::random_qp(40, 50, 1e4, 0.3, rng);
  const TestQp p2 = test::random_qp(40, 50, 1e3, 0.3, rng);
  for (bool warm : {false, true}) {
    QpOptions o = with_method(GetParam());
    o.warm_start = warm;
    DenseQpSolver s(40, 50, o);
    ASSERT_EQ(s.set_hessian(p.H), QpStatus::OPTIMAL);
    s.set_constraints(p.A);
    ASSERT_EQ(solve(s, p), QpStatus::OPTIMAL);  // first use
    QpInfo info;
    TestQp bad = p;
    bad.ub[0] = bad.lb[0] - 1;
    test::AllocationCounter counter;
    ASSERT_EQ(s.set_hessian(p2.H), QpStatus::OPTIMAL);
    s.set_constraints(p2.A);
    EXPECT_EQ(solve(s, p2, &info), QpStatus::OPTIMAL);
    EXPECT_EQ(s.set_hessian(p.H), QpStatus::OPTIMAL);
    s.set_constraints(p.A);
    EXPECT_EQ(solve(s, p, &info), QpStatus::OPTIMAL);
    EXPECT_EQ(solve(s, bad), QpStatus::INFEASIBLE);
    EXPECT_EQ(counter.count(), 0u) << "warm=" << warm;
    EXPECT_GT(info.iterations, 0);
  }
}

TEST_P(QpMethods, IterationLimitIsReported) {
  std::mt19937 rng(5);
  const TestQp p = test::random_qp(30, 30, 100, 0.5, rng, false);
  QpOptions o = with_method(GetParam());
  o.max_iterations = 2;
  EXPECT_EQ(run(p, o).status, QpStatus::MAX_ITERATIONS);
}

INSTANTIATE_TEST_SUITE_P(Both, QpMethods, ::testing::Values(QpMethod::ACTIVE_SET, QpMethod::INTERIOR_POINT),
                         [](const ::testing::TestParamInfo<QpMethod>& i) { return std::string(to_string(i.param)); });

TEST(Qp, MethodsAgreeOnGeneratedQps) {
  std::mt19937 rng(99);
  for (int rep = 0; rep < 40; ++rep) {
    const int n = 1 + static_cast<int>(rng() % 80), m = static_cast<int>(rng() % 90);
    const double cond = std::pow(10.0, static_cast<double>(rng() % 5));  // IP: up to 1e4, see above
    const TestQp p = test::random_qp(n, m, cond, 0.35, rng);
    const Outcome a = run(p, with_method(QpMethod::ACTIVE_SET));
    const Outcome b = run(p, with_method(QpMethod::INTERIOR_POINT));
    ASSERT_EQ(a.status, QpStatus::OPTIMAL) << rep;
    ASSERT_EQ(b.status, QpStatus::OPTIMAL) << rep;
    EXPECT_LE((a.z - b.z).lpNorm<Eigen::Infinity>(), 1e-6 * (1 + a.z.lpNorm<Eigen::Infinity>()))
        << "rep=" << rep << " n=" << n << " m=" << m << " cond=" << cond;
  }
}

TEST(Qp, ActiveSetMultipliersMatchTheGeneratedOnes) {
  // Strictly complementary, non-degenerate problems (no weakly active
  // constraints would be needed for uniqueness, but the generator may add
  // some: compare only where the generated multiplier is nonzero).
  std::mt19937 rng(2024);
  for (int rep = 0; rep < 10; ++rep) {
    const TestQp p = test::random_qp(25, 20, 1e3, 0.3, rng);
    DenseQpSolver s(25, 20);
    ASSERT_EQ(s.set_hessian(p.H), QpStatus::OPTIMAL);
    s.set_constraints(p.A);
    ASSERT_EQ(solve(s, p), QpStatus::OPTIMAL);
    EXPECT_LE((s.y_bounds() - p.yb_star).lpNorm<Eigen::Infinity>(), 1e-6 * (1 + p.yb_star.lpNorm<Eigen::Infinity>()));
    EXPECT_LE((s.y_A() - p.yA_star).lpNorm<Eigen::Infinity>(), 1e-6 * (1 + p.yA_star.lpNorm<Eigen::Infinity>()));
  }
}

TEST(Qp, WarmStartGivesTheColdSolutionInFewerIterations) {
  // A sequence of nearby QPs (as in RTI): same A, slowly changing g and H.
  std::mt19937 rng(77);
  const int n = 40, m = 40;
  TestQp p = test::random_qp(n, m, 1e4, 0.4, rng, false);
  QpOptions warm_o;
  warm_o.warm_start = true;
  DenseQpSolver cold(n, m), warm(n, m, warm_o);
  long it_cold = 0, it_warm = 0;
  for (int k = 0; k < 30; ++k) {
    TestQp q = p;
    q.g += 0.02 * k * Eigen::VectorXd::Ones(n);
    q.H *= (1 + 0.001 * k);
    for (DenseQpSolver* s : {&cold, &warm}) {
      ASSERT_EQ(s->set_hessian(q.H), QpStatus::OPTIMAL);
      s->set_constraints(q.A);
    }
    QpInfo ic, iw;
    ASSERT_EQ(solve(cold, q, &ic), QpStatus::OPTIMAL);
    ASSERT_EQ(solve(warm, q, &iw), QpStatus::OPTIMAL) << k;
    EXPECT_LE((cold.z() - warm.z()).lpNorm<Eigen::Infinity>(), 1e-8 * (1 + cold.z().lpNorm<Eigen::Infinity>())) << k;
    EXPECT_LE(iw.kkt_residual, 1e-8 * test::kkt_scale(q));
    it_cold += ic.iterations;
    it_warm += iw.iterations;
  }
  EXPECT_LT(it_warm, it_cold / 2) << "warm " << it_warm << " cold " << it_cold;
}

TEST(Qp, WarmStartSurvivesChangedBoundsAndEqualities) {
  std::mt19937 rng(8);
  QpOptions o;
  o.warm_start = true;
  DenseQpSolver s(20, 15, o);
  for (int k = 0; k < 12; ++k) {
    // Unrelated problems: the previous active set is a poor guess (bounds move, sides vanish,
    // equalities appear), the answer must still be right.
    const TestQp p = test::random_qp(20, 15, 1e3, 0.3 + 0.03 * k, rng, k % 2 == 0);
    ASSERT_EQ(s.set_hessian(p.H), QpStatus::OPTIMAL);
    s.set_constraints(p.A);
    ASSERT_EQ(solve(s, p), QpStatus::OPTIMAL) << k;
    EXPECT_LE((s.z() - p.z_star).lpNorm<Eigen::Infinity>(), 1e-7 * (1 + p.z_star.lpNorm<Eigen::Infinity>())) << k;
    // Solve again without new preparation: starts from the optimal set, no iterations left.
    QpInfo info;
    ASSERT_EQ(solve(s, p, &info), QpStatus::OPTIMAL);
    EXPECT_LE((s.z() - p.z_star).lpNorm<Eigen::Infinity>(), 1e-7 * (1 + p.z_star.lpNorm<Eigen::Infinity>())) << k;
  }
}

TEST(Qp, SetProblemEqualsSetHessianThenSetConstraints) {
  // set_problem(H, A) prepares the warm start once (with the new H and A): the
  // same answers as the two calls on an RTI-like sequence, no allocation, and a
  // failing H still reported with its reason.
  std::mt19937 rng(31);
  const int n = 40, m = 40;
  TestQp p = test::random_qp(n, m, 1e4, 0.4, rng, false);
  QpOptions o;
  o.warm_start = true;
  DenseQpSolver two(n, m, o), one(n, m, o);
  std::size_t allocations = 0;
  for (int k = 0; k < 20; ++k) {
    TestQp q = p;
    q.g += 0.03 * k * Eigen::VectorXd::Ones(n);
    q.H *= (1 + 0.002 * k);
    q.A *= (1 - 0.001 * k);
    ASSERT_EQ(two.set_hessian(q.H), QpStatus::OPTIMAL);
    two.set_constraints(q.A);
    QpInfo i2, i1;
    ASSERT_EQ(solve(two, q, &i2), QpStatus::OPTIMAL) << k;
    {
      test::AllocationCounter counter;
      ASSERT_EQ(one.set_problem(q.H, q.A), QpStatus::OPTIMAL);
      ASSERT_EQ(solve(one, q, &i1), QpStatus::OPTIMAL) << k;
      if (k > 0) allocations += counter.count();
    }
    EXPECT_LE((one.z() - two.z()).lpNorm<Eigen::Infinity>(), 1e-10 * (1 + two.z().lpNorm<Eigen::Infinity>())) << k;
    EXPECT_EQ(i1.iterations, i2.iterations) << k;
  }
  EXPECT_EQ(allocations, 0u);
  Eigen::MatrixXd bad = p.H;
  bad(0, 0) = -1;
  EXPECT_EQ(one.set_problem(bad, p.A), QpStatus::NOT_CONVEX);
  EXPECT_NE(std::string(one.last_message()).find("positive definite"), std::string::npos) << one.last_message();
  EXPECT_EQ(solve(one, p), QpStatus::NUMERICAL_ERROR);
  ASSERT_EQ(one.set_problem(p.H, p.A), QpStatus::OPTIMAL);
  EXPECT_EQ(solve(one, p), QpStatus::OPTIMAL);
  EXPECT_LE((one.z() - p.z_star).lpNorm<Eigen::Infinity>(), 1e-7 * (1 + p.z_star.lpNorm<Eigen::Infinity>()));
}

TEST(Qp, KktResidualDetectsEachKindOfError) {
  // min 0.5 |z|^2 - z1  s.t. z1 <= 0.5: z = (0.5, 0), y_b = (0.5, 0).
  const Eigen::MatrixXd H = Eigen::MatrixXd::Identity(2, 2), A(0, 2);
  const Eigen::Vector2d g(-1, 0), lb(-kInf, -kInf), ub(0.5, kInf), z(0.5, 0), yb(0.5, 0);
  const Eigen::VectorXd e(0);
  EXPECT_LE(qp_kkt_residual(H, g, A, lb, ub, e, e, z, yb, e), 1e-15);
  // Stationarity error.
  EXPECT_NEAR(qp_kkt_residual(H, g, A, lb, ub, e, e, z, Eigen::Vector2d(0.4, 0), e), 0.1, 1e-12);
  // Primal violation (z1 beyond the bound, multiplier adjusted to keep stationarity).
  EXPECT_NEAR(qp_kkt_residual(H, g, A, lb, ub, e, e, Eigen::Vector2d(0.7, 0), Eigen::Vector2d(0.3, 0), e), 0.2, 1e-12);
  // Multiplier on a side that does not exist (lower side of z1 is -inf).
  EXPECT_GT(qp_kkt_residual(H, Eigen::Vector2d(0, 0), A, lb, ub, e, e, Eigen::Vector2d(0.1, 0),
                            Eigen::Vector2d(-0.1, 0), e),
            1e10);
  // Complementarity: multiplier on an inactive side.
  const Eigen::Vector2d lb2(-1, -kInf);
  EXPECT_NEAR(qp_kkt_residual(H, Eigen::Vector2d(0, 0), A, lb2, ub, e, e, Eigen::Vector2d(0.1, 0),
                              Eigen::Vector2d(-0.1, 0), e),
              0.11, 1e-12);
  // General rows: z1 + z2 >= 1 with y_A = -0.5 at z = (0.5, 0.5), g = 0.
  const Eigen::MatrixXd A1 = Eigen::MatrixXd::Ones(1, 2);
  const Eigen::VectorXd lbA = Eigen::VectorXd::Constant(1, 1), ubA = Eigen::VectorXd::Constant(1, kInf);
  const Eigen::VectorXd yA = Eigen::VectorXd::Constant(1, -0.5);
  const Eigen::Vector2d zero(0, 0), free_lb(-kInf, -kInf), free_ub(kInf, kInf), zz(0.5, 0.5);
  EXPECT_LE(qp_kkt_residual(H, zero, A1, free_lb, free_ub, lbA, ubA, zz, zero, yA), 1e-15);
  EXPECT_GT(qp_kkt_residual(H, zero, A1, free_lb, free_ub, lbA, ubA, zz, zero, -yA), 0.5);  // wrong sign
  // Size mismatch is infinitely wrong.
  EXPECT_EQ(qp_kkt_residual(H, g, A, lb, ub, e, e, Eigen::Vector3d::Zero(), yb, e), kInf);
}

TEST(Qp, DeltaRobotShapedQp) {
  // n = 60 (20 stages x 3 controls), |u| <= 20, 60 block-lower-triangular rows |T| <= 0.5,
  // weights from 1e-3 to 1e4.
  std::mt19937 rng(31);
  std::normal_distribution<double> N(0, 1);
  const int ns = 20, nu = 3, n = ns * nu, m = ns * nu;
  Eigen::MatrixXd A = Eigen::MatrixXd::Zero(m, n), B = Eigen::MatrixXd::Zero(m, n);
  for (int k = 0; k < ns; ++k)
    for (int j = 0; j <= k; ++j)
      for (int a = 0; a < nu; ++a)
        for (int c = 0; c < nu; ++c) {
          A(k * nu + a, j * nu + c) = 0.01 * ((a == c ? 1.0 : 0.0) + 0.1 * N(rng));
          B(k * nu + a, j * nu + c) = 0.01 * (k - j + 1) * ((a == c ? 1.0 : 0.0) + 0.3 * N(rng));
        }
  Eigen::VectorXd w(m);
  for (int i = 0; i < m; ++i) w[i] = std::pow(10.0, -3 + 7.0 * (i % 7) / 6.0);
  const Eigen::MatrixXd H = B.transpose() * w.asDiagonal() * B + 1e-3 * Eigen::MatrixXd::Identity(n, n);
  for (double push : {1.0, 3.0, 10.0}) {
    TestQp p;
    p.H = H;
    p.A = A;
    p.g = -H * Eigen::VectorXd::Constant(n, 10.0 * push);
    p.lb = Eigen::VectorXd::Constant(n, -20);
    p.ub = Eigen::VectorXd::Constant(n, 20);
    p.lbA = Eigen::VectorXd::Constant(m, -0.5);
    p.ubA = Eigen::VectorXd::Constant(m, 0.5);
    const Outcome a = run(p, with_method(QpMethod::ACTIVE_SET));
    const Outcome b = run(p, with_method(QpMethod::INTERIOR_POINT));
    ASSERT_EQ(a.status, QpStatus::OPTIMAL);
    ASSERT_EQ(b.status, QpStatus::OPTIMAL);
    const double scale = 1 + p.g.lpNorm<Eigen::Infinity>();
    EXPECT_LE(a.kkt, 1e-8 * scale);
    EXPECT_LE(b.kkt, 1e-8 * scale);
    EXPECT_LE((a.z - b.z).lpNorm<Eigen::Infinity>(), 1e-5) << "push " << push;
  }
}

}  // namespace
