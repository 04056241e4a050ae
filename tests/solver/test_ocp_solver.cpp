// The RTI / SQP solver on problems with known answers.
#include <gtest/gtest.h>

#include <Eigen/Dense>
#include <cmath>
#include <cstdio>

#include "alloc_counter.hpp"
#include "liftmpc/closed_loop.hpp"
#include "liftmpc/integrator.hpp"
#include "liftmpc/ocp_solver.hpp"
#include "liftmpc/problems.hpp"
#include "liftmpc/registry.hpp"

using namespace liftmpc;

namespace {

const IntegratorScheme kSchemes[] = {IntegratorScheme::STANDARD, IntegratorScheme::EXACT_LIFTED,
                                     IntegratorScheme::INEXACT_REUSE, IntegratorScheme::SIMPLIFIED_NEWTON,
                                     IntegratorScheme::SINGLE_NEWTON};

// An LTI OCP on the mass-spring-damper: quadratic cost, no constraints.
OcpDefinition lti_ocp(int N, IntegratorScheme scheme) {
  OcpDefinition d;
  d.id = "lti";
  d.model = "mass_spring";
  d.N = N;
  d.Ts = 0.1;
  d.integrator.scheme = scheme;
  d.integrator.stages = 3;
  d.integrator.steps = 2;
  d.cost.Vx = Matrix(3, 2);
  d.cost.Vx(0, 0) = 1;
  d.cost.Vx(1, 1) = 1;
  d.cost.Vu = Matrix(3, 1);
  d.cost.Vu(2, 0) = 1;
  d.cost.W = Matrix::diagonal({10.0, 1.0, 0.1});
  d.cost.Vx_N = Matrix::identity(2);
  d.cost.W_N = Matrix::diagonal({20.0, 2.0});
  d.x_init = {0.0, 0.0};
  d.options.hessian_regularization = 0;
  return d;
}

}  // namespace

TEST(OcpSolver, LtiWithoutConstraintsGivesRiccatiLqrFeedback) {
  const int N = 15;
  OcpDefinition def = lti_ocp(N, IntegratorScheme::EXACT_LIFTED);
  std::string err;
  auto solver = OcpSolver::create(def, &err);
  ASSERT_TRUE(solver) << err;

  // (A, B) of the same collocation discretization, from the integrator.
  auto model = create_model("mass_spring", {}, &err);
  ASSERT_TRUE(model) << err;
  auto integ = Integrator::create(*model, def.integrator, def.Ts, &err);
  ASSERT_TRUE(integ) << err;
  IntervalMemory mem = integ->make_memory();
  Eigen::VectorXd phi(2), x(2), u(1);
  Eigen::MatrixXd dphi(2, 3);
  x << 0.3, -0.2;
  u << 0.1;
  for (int i = 0; i < 50; ++i) integ->integrate(x.data(), u.data(), model->parameters().data(), mem, phi.data(), dphi.data());
  const Eigen::MatrixXd A = dphi.leftCols(2), B = dphi.rightCols(1);

  // Finite-horizon Riccati recursion.
  Eigen::MatrixXd Qx = Eigen::Vector2d(10.0, 1.0).asDiagonal(), R(1, 1);
  R << 0.1;
  Eigen::MatrixXd P = Eigen::Vector2d(20.0, 2.0).asDiagonal();
  Eigen::MatrixXd K;
  for (int k = N - 1; k >= 0; --k) {
    const Eigen::MatrixXd S = R + B.transpose() * P * B;
    K = S.ldlt().solve(B.transpose() * P * A);
    P = Qx + A.transpose() * P * (A - B * K);
  }
  for (int trial = 0; trial < 3; ++trial) {
    Eigen::Vector2d x0(0.5 * (trial + 1), -0.3 * trial + 0.1);
    RtiSolution sol;
    // The problem is linear-quadratic: one Gauss-Newton step is exact.
    ASSERT_EQ(solver->feedback(x0, sol), SolveStatus::SUCCESS) << sol.message;
    const double u_lqr = -(K * x0)(0);
    EXPECT_NEAR(sol.u0[0], u_lqr, 1e-9 * std::max(1.0, std::abs(u_lqr))) << "trial " << trial;
    solver->prepare(false);
  }
}

TEST(OcpSolver, FeedbackAndPrepareDoNotAllocate) {
  OcpDefinition def = problems::delta_robot(IntegratorScheme::SINGLE_NEWTON, 4, 1, {0.05, 0.05, -0.55});
  std::string err;
  auto solver = OcpSolver::create(def, &err);
  ASSERT_TRUE(solver) << err;
  Eigen::VectorXd x0 = Eigen::Map<const Eigen::VectorXd>(def.x_init.data(), 18);
  RtiSolution sol;
  solver->feedback(x0, sol);  // sizes the solution
  solver->prepare();
  test::AllocationCounter counter;
  for (int i = 0; i < 5; ++i) {
    solver->feedback(x0, sol);
    solver->prepare();
  }
  EXPECT_EQ(counter.count(), 0u);
  // The service's path: an estimate carrying references and parameters (the
  // same values each sample, so no re-preparation).
  StateEstimate est = delta_robot_estimate(def, def.x_init, {0.05, 0.05, -0.55}, 1);
  solver->feedback(est, sol);
  solver->prepare();
  counter.reset();
  for (int i = 0; i < 5; ++i) {
    est.sequence = 2 + i;
    solver->feedback(est, sol);
    solver->prepare();
  }
  EXPECT_EQ(counter.count(), 0u);
}

TEST(OcpSolver, ChainSqpReachesPublishedCostWithEveryScheme) {
  for (int nm : {3, 4, 5}) {
    for (IntegratorScheme scheme : kSchemes) {
      OcpDefinition def = problems::chain(nm, scheme, 3, 1);
      def.options.mode = SolverMode::SQP;
      def.options.max_sqp_iterations = 200;
      def.options.sqp_tolerance = 1e-10;
      std::string err;
      auto solver = OcpSolver::create(def, &err);
      ASSERT_TRUE(solver) << err;
      const std::vector<double> x0 = problems::chain_x0(nm);
      RtiSolution sol;
      const SolveStatus s = solver->solve_sqp(Eigen::Map<const Eigen::VectorXd>(x0.data(), x0.size()), sol);
      ASSERT_EQ(s, SolveStatus::SUCCESS) << "nm " << nm << " " << to_string(scheme) << ": " << sol.message;
      const double ref = problems::chain_reference_cost(nm);
      std::printf("chain nm=%d %-10s cost %.11f (published %.11f) in %d SQP iterations\n", nm, to_string(scheme),
                  sol.stats.cost, ref, sol.stats.sqp_iterations);
      EXPECT_NEAR(sol.stats.cost, ref, 1e-6 * ref) << "nm " << nm << " " << to_string(scheme);
      if (nm == 4) {
        // Published first control for nm = 4.
        EXPECT_NEAR(sol.u0[0], 8.384131e-2, 2e-6);
        EXPECT_NEAR(sol.u0[1], -1.253719e-1, 2e-6);
        EXPECT_NEAR(sol.u0[2], -4.220426e-2, 2e-6);
      }
    }
  }
}

TEST(OcpSolver, DeltaRobotSqpSchemesConvergeToTheSameSolution) {
  const std::array<double, 3> target{0.05, 0.05, -0.55};
  auto solve = [&](IntegratorScheme scheme, int L, Eigen::MatrixXd& X, Eigen::MatrixXd& U) {
    OcpDefinition def = problems::delta_robot(scheme, 3, 2, target);
    def.integrator.newton_iterations = L;
    def.options.mode = SolverMode::SQP;
    def.options.max_sqp_iterations = 300;
    def.options.sqp_tolerance = 1e-11;
    std::string err;
    auto solver = OcpSolver::create(def, &err);
    ASSERT_TRUE(solver) << err;
    Eigen::VectorXd x0 = Eigen::Map<const Eigen::VectorXd>(def.x_init.data(), 18);
    RtiSolution sol;
    ASSERT_EQ(solver->solve_sqp(x0, sol), SolveStatus::SUCCESS) << to_string(scheme) << ": " << sol.message;
    std::printf("delta robot %-10s SQP iterations %d, cost %.12g\n", to_string(scheme), sol.stats.sqp_iterations,
                sol.stats.cost);
    X = solver->X();
    U = solver->U();
  };
  Eigen::MatrixXd Xe, Ue, Xs, Us;
  solve(IntegratorScheme::EXACT_LIFTED, 1, Xe, Ue);
  solve(IntegratorScheme::STANDARD, 40, Xs, Us);
  EXPECT_LT((Xe - Xs).cwiseAbs().maxCoeff(), 1e-8);
  EXPECT_LT((Ue - Us).cwiseAbs().maxCoeff(), 1e-8);
  for (IntegratorScheme scheme : {IntegratorScheme::INEXACT_REUSE, IntegratorScheme::SIMPLIFIED_NEWTON,
                                  IntegratorScheme::SINGLE_NEWTON}) {
    Eigen::MatrixXd Xi, Ui;
    solve(scheme, 1, Xi, Ui);
    EXPECT_LT((Xe - Xi).cwiseAbs().maxCoeff(), 1e-8) << to_string(scheme);
    EXPECT_LT((Ue - Ui).cwiseAbs().maxCoeff(), 1e-8) << to_string(scheme);
  }
}

TEST(OcpSolver, InvalidEstimatesAreRejectedWithoutSideEffects) {
  OcpDefinition def = problems::delta_robot(IntegratorScheme::EXACT_LIFTED, 4, 1);
  std::string err;
  auto solver = OcpSolver::create(def, &err);
  ASSERT_TRUE(solver) << err;
  const Eigen::MatrixXd X_before = solver->X();
  RtiSolution sol;
  StateEstimate est;
  est.ocp_id = def.id;
  est.x0.assign(17, 0.0);
  EXPECT_EQ(solver->feedback(est, sol), SolveStatus::INVALID_INPUT);
  EXPECT_NE(sol.message.find("x0"), std::string::npos) << sol.message;
  est.x0 = def.x_init;
  est.x0[4] = std::nan("");
  EXPECT_EQ(solver->feedback(est, sol), SolveStatus::INVALID_INPUT);
  EXPECT_NE(sol.message.find("x0"), std::string::npos) << sol.message;
  est.x0 = def.x_init;
  est.parameters = {1.0, 2.0};
  EXPECT_EQ(solver->feedback(est, sol), SolveStatus::INVALID_INPUT);
  EXPECT_NE(sol.message.find("parameters"), std::string::npos) << sol.message;
  EXPECT_EQ((solver->X() - X_before).cwiseAbs().maxCoeff(), 0.0);
  est.parameters.clear();
  EXPECT_EQ(solver->feedback(est, sol), SolveStatus::SUCCESS) << sol.message;
}

TEST(OcpSolver, InvalidDefinitionsAreRejectedByName) {
  std::string err;
  OcpDefinition def = problems::delta_robot(IntegratorScheme::SINGLE_NEWTON, 2, 1);
  EXPECT_FALSE(OcpSolver::create(def, &err));
  EXPECT_NE(err.find("integrator.stages"), std::string::npos) << err;
  def = problems::delta_robot(IntegratorScheme::EXACT_LIFTED, 4, 1);
  def.model = "no_such_robot";
  EXPECT_FALSE(OcpSolver::create(def, &err));
  EXPECT_NE(err.find("model"), std::string::npos) << err;
}

TEST(OcpSolver, InfeasibleQpIsReportedAndTheIterateKept) {
  OcpDefinition def = problems::delta_robot(IntegratorScheme::EXACT_LIFTED, 4, 1);
  // The torque may change by at most 20 * 0.02 = 0.4 per interval: start far
  // outside the torque bound so that stage 1 cannot reach it.
  std::string err;
  auto solver = OcpSolver::create(def, &err);
  ASSERT_TRUE(solver) << err;
  std::vector<double> x0 = def.x_init;
  x0[12] = 3.0;
  const Eigen::MatrixXd X_before = solver->X();
  RtiSolution sol;
  EXPECT_EQ(solver->feedback(Eigen::Map<const Eigen::VectorXd>(x0.data(), 18), sol), SolveStatus::QP_INFEASIBLE);
  EXPECT_EQ((solver->X() - X_before).cwiseAbs().maxCoeff(), 0.0);
}

namespace {

/// A few RTI samples of the delta robot from a perturbed start; the solutions.
std::vector<RtiSolution> run_rti(const OcpDefinition& def, const ExecutionOptions& exec, int samples) {
  std::string err;
  auto solver = OcpSolver::create(def, exec, &err);
  EXPECT_TRUE(solver) << err;
  std::vector<RtiSolution> out;
  if (!solver) return out;
  Eigen::VectorXd x0 = Eigen::Map<const Eigen::VectorXd>(def.x_init.data(), static_cast<Eigen::Index>(def.x_init.size()));
  for (int i = 0; i < samples; ++i) {
    RtiSolution sol = solver->make_solution();
    x0(3) += 0.002;  // a moving estimate
    solver->feedback(x0, sol);
    solver->prepare();
    out.push_back(sol);
  }
  return out;
}

}  // namespace

TEST(OcpSolver, PreparationThreadsGiveBitIdenticalResults) {
  for (IntegratorScheme scheme : {IntegratorScheme::SINGLE_NEWTON, IntegratorScheme::EXACT_LIFTED}) {
    OcpDefinition def = problems::delta_robot(scheme, 4, 1, {0.05, 0.05, -0.55});
    ExecutionOptions serial;
    const std::vector<RtiSolution> ref = run_rti(def, serial, 6);
    for (int threads : {2, 3}) {
      ExecutionOptions par;
      par.threads = threads;
      const std::vector<RtiSolution> got = run_rti(def, par, 6);
      ASSERT_EQ(got.size(), ref.size());
      for (std::size_t i = 0; i < ref.size(); ++i) {
        EXPECT_EQ(got[i].status, ref[i].status);
        EXPECT_TRUE(got[i].U == ref[i].U) << "threads=" << threads << " sample " << i;  // bitwise
        EXPECT_TRUE(got[i].X == ref[i].X) << "threads=" << threads << " sample " << i;
        EXPECT_EQ(got[i].stats.cost, ref[i].stats.cost);
        EXPECT_EQ(got[i].stats.kkt_residual, ref[i].stats.kkt_residual);
      }
    }
  }
}

TEST(OcpSolver, ThreadsOptionIsValidatedAndReported) {
  OcpDefinition def = problems::delta_robot(IntegratorScheme::SINGLE_NEWTON, 4, 1);
  std::string err;
  ExecutionOptions e;
  e.threads = 0;
  EXPECT_FALSE(OcpSolver::create(def, e, &err));
  EXPECT_NE(err.find("threads"), std::string::npos) << err;
  e.threads = 2;
  auto s = OcpSolver::create(def, e, &err);
  ASSERT_TRUE(s) << err;
  EXPECT_EQ(s->threads(), 2);
}

TEST(OcpSolver, MadeSolutionIsSizedAndFeedbackIntoItDoesNotAllocate) {
  OcpDefinition def = problems::delta_robot(IntegratorScheme::SINGLE_NEWTON, 4, 1, {0.05, 0.05, -0.55});
  for (int threads : {1, 2}) {
    ExecutionOptions e;
    e.threads = threads;
    std::string err;
    auto solver = OcpSolver::create(def, e, &err);
    ASSERT_TRUE(solver) << err;
    RtiSolution sol = solver->make_solution();
    EXPECT_EQ(sol.u0.size(), 3u);
    EXPECT_EQ(sol.U.size(), static_cast<std::size_t>(def.N) * 3);
    EXPECT_EQ(sol.X.size(), static_cast<std::size_t>(def.N + 1) * 18);
    StateEstimate est = delta_robot_estimate(def, def.x_init, {0.05, 0.05, -0.55}, 1);
    est.ocp_id = def.id;
    solver->feedback(est, sol);  // the references change once: re-preparation
    solver->prepare();
    // The calling thread's allocations (with threads = 2 it runs half of the
    // intervals itself; the helper runs the same code).
    test::AllocationCounter counter;
    for (int i = 0; i < 5; ++i) {
      est.sequence = 2 + i;
      solver->feedback(est, sol);
      solver->prepare();
    }
    EXPECT_EQ(counter.count(), 0u) << "threads=" << threads;
    EXPECT_EQ(sol.status, SolveStatus::SUCCESS) << sol.message;
  }
}

TEST(OcpSolver, StageTermsAreTheCostThePreparationUsed) {
  // One cost assembly: the verification access reproduces the stored
  // Gauss-Newton terms (J' W J, J' W r) and the objective at the iterate.
  OcpDefinition def = problems::delta_robot(IntegratorScheme::SINGLE_NEWTON, 4, 1, {0.05, 0.05, -0.55});
  std::string err;
  auto solver = OcpSolver::create(def, &err);
  ASSERT_TRUE(solver) << err;
  solver->prepare(false);
  double total = 0;
  for (int k = 0; k <= def.N; ++k) {
    const OcpSolver::StageTerms t = solver->stage_terms(k);
    const Eigen::MatrixXd Q = t.J.transpose() * t.W * t.J;
    const Eigen::VectorXd q = t.J.transpose() * t.W * t.r;
    EXPECT_LE((Q - t.Q).lpNorm<Eigen::Infinity>(), 1e-9 * (1 + Q.lpNorm<Eigen::Infinity>())) << k;
    EXPECT_LE((q - t.q).lpNorm<Eigen::Infinity>(), 1e-9 * (1 + q.lpNorm<Eigen::Infinity>())) << k;
    total += 0.5 * t.r.dot(t.W * t.r);
  }
  EXPECT_NEAR(total, solver->cost(), 1e-10 * (1 + total));
}

// ------------------------------------------------------------ QP paths

namespace {
ExecutionOptions with_qp(QpSolverKind k) {
  ExecutionOptions e;
  e.qp_solver = k;
  return e;
}
}  // namespace

TEST(OcpSolverQpPaths, RiccatiGivesTheLqrFeedbackLikeTheDensePath) {
  const int N = 15;
  OcpDefinition def = lti_ocp(N, IntegratorScheme::EXACT_LIFTED);
  std::string err;
  auto dense = OcpSolver::create(def, with_qp(QpSolverKind::DENSE), &err);
  auto ric = OcpSolver::create(def, with_qp(QpSolverKind::RICCATI), &err);
  ASSERT_TRUE(dense && ric) << err;
  EXPECT_EQ(ric->qp_solver(), QpSolverKind::RICCATI);
  for (int trial = 0; trial < 3; ++trial) {
    Eigen::Vector2d x0(0.5 * (trial + 1), -0.3 * trial + 0.1);
    RtiSolution a = dense->make_solution(), b = ric->make_solution();
    ASSERT_EQ(dense->feedback(x0, a), SolveStatus::SUCCESS) << a.message;
    ASSERT_EQ(ric->feedback(x0, b), SolveStatus::SUCCESS) << b.message;
    for (std::size_t i = 0; i < a.U.size(); ++i) EXPECT_NEAR(a.U[i], b.U[i], 1e-9 * (1 + std::abs(a.U[i])));
    for (std::size_t i = 0; i < a.X.size(); ++i) EXPECT_NEAR(a.X[i], b.X[i], 1e-9 * (1 + std::abs(a.X[i])));
    EXPECT_NEAR(a.stats.kkt_residual, b.stats.kkt_residual, 1e-9);
    dense->prepare(false);
    ric->prepare(false);
  }
}

TEST(OcpSolverQpPaths, ChainSqpOptimumWithRiccati) {
  for (int nm : {3, 4}) {
    OcpDefinition def = problems::chain(nm, IntegratorScheme::EXACT_LIFTED, 3, 1);
    def.options.mode = SolverMode::SQP;
    def.options.max_sqp_iterations = 200;
    def.options.sqp_tolerance = 1e-10;
    std::string err;
    auto dense = OcpSolver::create(def, with_qp(QpSolverKind::DENSE), &err);
    auto ric = OcpSolver::create(def, with_qp(QpSolverKind::RICCATI), &err);
    ASSERT_TRUE(dense && ric) << err;
    const std::vector<double> x0 = problems::chain_x0(nm);
    const Eigen::Map<const Eigen::VectorXd> x(x0.data(), static_cast<Eigen::Index>(x0.size()));
    RtiSolution a, b;
    ASSERT_EQ(dense->solve_sqp(x, a), SolveStatus::SUCCESS) << a.message;
    ASSERT_EQ(ric->solve_sqp(x, b), SolveStatus::SUCCESS) << b.message;
    const double ref = problems::chain_reference_cost(nm);
    EXPECT_NEAR(b.stats.cost, ref, 1e-6 * ref) << "nm " << nm;
    for (std::size_t i = 0; i < a.U.size(); ++i) EXPECT_NEAR(a.U[i], b.U[i], 1e-8 * (1 + std::abs(a.U[i]))) << i;
    for (std::size_t i = 0; i < a.X.size(); ++i) EXPECT_NEAR(a.X[i], b.X[i], 1e-8 * (1 + std::abs(a.X[i]))) << i;
  }
}

TEST(OcpSolverQpPaths, DeltaRobotRtiStepsAgreeWithActiveBounds) {
  // A target that saturates the torque bounds for part of the horizon; both
  // paths run the same RTI iterations from the same start.
  for (int N : {10, 40}) {
    OcpDefinition def = problems::delta_robot(IntegratorScheme::SINGLE_NEWTON, 4, 1, {0.1, -0.08, -0.5});
    def.N = N;
    const std::vector<RtiSolution> a = run_rti(def, with_qp(QpSolverKind::DENSE), 8);
    const std::vector<RtiSolution> b = run_rti(def, with_qp(QpSolverKind::RICCATI), 8);
    ASSERT_EQ(a.size(), b.size());
    for (std::size_t s = 0; s < a.size(); ++s) {
      ASSERT_EQ(a[s].status, SolveStatus::SUCCESS) << a[s].message;
      ASSERT_EQ(b[s].status, SolveStatus::SUCCESS) << b[s].message;
      // 1e-8 relative to the largest entry (torques reach the bound 20).
      double du = 0, dx = 0, su = 0, sx = 0;
      for (std::size_t i = 0; i < a[s].U.size(); ++i) {
        du = std::max(du, std::abs(a[s].U[i] - b[s].U[i]));
        su = std::max(su, std::abs(a[s].U[i]));
      }
      for (std::size_t i = 0; i < a[s].X.size(); ++i) {
        dx = std::max(dx, std::abs(a[s].X[i] - b[s].X[i]));
        sx = std::max(sx, std::abs(a[s].X[i]));
      }
      EXPECT_LE(du, 1e-8 * (1 + su)) << "N=" << N << " sample " << s;
      EXPECT_LE(dx, 1e-8 * (1 + sx)) << "N=" << N << " sample " << s;
    }
  }
}

TEST(OcpSolverQpPaths, RiccatiFeedbackAndPrepareDoNotAllocate) {
  OcpDefinition def = problems::delta_robot(IntegratorScheme::SINGLE_NEWTON, 4, 1, {0.05, 0.05, -0.55});
  def.N = 40;
  std::string err;
  auto solver = OcpSolver::create(def, with_qp(QpSolverKind::RICCATI), &err);
  ASSERT_TRUE(solver) << err;
  Eigen::VectorXd x0 = Eigen::Map<const Eigen::VectorXd>(def.x_init.data(), 18);
  RtiSolution sol = solver->make_solution();
  solver->feedback(x0, sol);
  solver->prepare();
  test::AllocationCounter counter;
  for (int i = 0; i < 5; ++i) {
    solver->feedback(x0, sol);
    solver->prepare();
  }
  EXPECT_EQ(counter.count(), 0u);
  EXPECT_EQ(sol.status, SolveStatus::SUCCESS) << sol.message;
}

TEST(OcpSolverQpPaths, AutoPicksByHorizon) {
  std::string err;
  OcpDefinition def = problems::delta_robot(IntegratorScheme::SINGLE_NEWTON, 4, 1);
  const int cross = riccati_crossover_N(18, 3);
  def.N = std::max(1, cross - 1);
  auto a = OcpSolver::create(def, &err);
  ASSERT_TRUE(a) << err;
  EXPECT_EQ(a->qp_solver(), QpSolverKind::DENSE);
  def.N = cross;
  auto b = OcpSolver::create(def, &err);
  ASSERT_TRUE(b) << err;
  EXPECT_EQ(b->qp_solver(), QpSolverKind::RICCATI);
}

TEST(OcpSolverQpPaths, RiccatiReportsAnInfeasibleQp) {
  OcpDefinition def = problems::delta_robot(IntegratorScheme::EXACT_LIFTED, 4, 1);
  std::string err;
  auto solver = OcpSolver::create(def, with_qp(QpSolverKind::RICCATI), &err);
  ASSERT_TRUE(solver) << err;
  std::vector<double> x0 = def.x_init;
  x0[12] = 3.0;
  const Eigen::MatrixXd X_before = solver->X();
  RtiSolution sol;
  const SolveStatus s = solver->feedback(Eigen::Map<const Eigen::VectorXd>(x0.data(), 18), sol);
  EXPECT_TRUE(s == SolveStatus::QP_INFEASIBLE || s == SolveStatus::QP_MAX_ITERATIONS) << to_string(s);
  EXPECT_EQ((solver->X() - X_before).cwiseAbs().maxCoeff(), 0.0);
}
