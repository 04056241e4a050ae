// RiccatiIpmSolver (stage-wise QP, liftmpc/ocp_qp.hpp) against the dense
// active-set solver: the generated QPs of qp_test_problems.hpp as one-stage
// problems (nx = 0), random multi-stage LQ problems with state, control and
// general constraints (condensed by brute force for the dense solver), the
// special cases, and no allocation in solve().
#include <gtest/gtest.h>

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <limits>
#include <random>
#include <string>

#include "alloc_counter.hpp"
#include "liftmpc/ocp_qp.hpp"
#include "liftmpc/qp.hpp"
#include "qp_test_problems.hpp"

using namespace liftmpc;
using liftmpc::test::TestQp;

namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();

/// A dense QP as a stage-wise QP with N = 1, nx = 0: w_0 = u = z.
OcpQp as_stage_qp(const TestQp& p) {
  const int n = static_cast<int>(p.H.rows()), m = static_cast<int>(p.A.rows());
  OcpQpDims d = OcpQpDims::uniform(1, 0, n);
  for (int i = 0; i < n; ++i) d.idxb[0].push_back(i);
  d.ng[0] = m;
  OcpQp q(d);
  q.H[0] = p.H;
  q.g[0] = p.g;
  q.lb[0] = p.lb;
  q.ub[0] = p.ub;
  q.C[0] = p.A;
  q.lg[0] = p.lbA;
  q.ug[0] = p.ubA;
  return q;
}

struct Dense {
  QpStatus status;
  Eigen::VectorXd z;
};

Dense dense_solve(const TestQp& p) {
  DenseQpSolver s(static_cast<int>(p.H.rows()), static_cast<int>(p.A.rows()));
  EXPECT_EQ(s.set_hessian(p.H), QpStatus::OPTIMAL);
  s.set_constraints(p.A);
  const QpStatus st = s.solve(p.g, p.lb, p.ub, p.lbA, p.ubA);
  return {st, s.z()};
}

// Non-degenerate problems (every active constraint has a nonzero multiplier,
// equalities included) to 1e-8, all solved. With weakly active constraints
// an interior point method converges like sqrt(mu) there and may break down
// (no polish step yet, docs/qp.md): never a wrong OPTIMAL (1e-4); the
// unsolved ones are reported with a message (a regression guard on their count).
void generated_vs_active_set(bool degenerate, double tol) {
  std::mt19937 rng(degenerate ? 4243 : 4242);
  int count = 0, iters = 0, unsolved = 0;
  for (int n : {1, 2, 3, 5, 8, 13, 20, 33, 50}) {
    for (double cond : {1.0, 1e2, 1e4}) {
      for (int rep = 0; rep < 3; ++rep) {
        const int m = rep == 0 ? 0 : (rep == 1 ? n / 2 + 1 : n + 7);
        const TestQp p = test::random_qp(n, m, cond, rep == 2 ? 0.45 : 0.3, rng, true, degenerate);
        const Dense a = dense_solve(p);
        ASSERT_EQ(a.status, QpStatus::OPTIMAL);
        OcpQp q = as_stage_qp(p);
        RiccatiIpmSolver s(q.dims);
        QpInfo info;
        const QpStatus st = s.solve(q, Eigen::VectorXd(0), &info);
        ++count;
        if (degenerate && st != QpStatus::OPTIMAL) {
          ++unsolved;
          EXPECT_NE(s.last_message()[0], 0);
          continue;
        }
        ASSERT_EQ(st, QpStatus::OPTIMAL) << "n=" << n << " m=" << m << " cond=" << cond << ": " << s.last_message();
        const double err = (s.w()[0] - a.z).lpNorm<Eigen::Infinity>();
        // cond(H) = 1e4: the IPM stops at a relative residual of 1e-10, which leaves up to ~3e-8.
        const double t = cond >= 1e4 ? std::max(tol, 1e-7) : tol;
        EXPECT_LE(err, t * (1 + a.z.lpNorm<Eigen::Infinity>()))
            << "n=" << n << " m=" << m << " cond=" << cond << " rep=" << rep << " it=" << info.iterations << " err=" << err << " active=" << p.n_active << " ipm-z*=" << (s.w()[0] - p.z_star).lpNorm<Eigen::Infinity>() << " as-z*=" << (a.z - p.z_star).lpNorm<Eigen::Infinity>();
        // Multipliers in the dense convention: H z + g + y_b + A' y_A = 0.
        const double kkt = qp_kkt_residual(p.H, p.g, p.A, p.lb, p.ub, p.lbA, p.ubA, s.w()[0], s.y_bounds()[0],
                                           s.y_general()[0]);
        EXPECT_LE(kkt, tol * test::kkt_scale(p)) << "n=" << n << " m=" << m;
        iters += info.iterations;
      }
    }
  }
  std::printf("generated QPs (%s): %d, unsolved %d, mean IPM iterations %.1f\n",
              degenerate ? "degenerate" : "non-degenerate", count, unsolved,
              static_cast<double>(iters) / std::max(1, count - unsolved));
  // Known gap (docs/qp.md): 28 of these 81 break down today (reported, not wrong).
  EXPECT_LE(unsolved, degenerate ? count / 2 : 0);
}

}  // namespace

TEST(RiccatiIpm, GeneratedQpsMatchTheActiveSetSolutionTo1e8) { generated_vs_active_set(false, 1e-8); }
TEST(RiccatiIpm, DegenerateGeneratedQpsAreSolvedTo1e4OrReported) { generated_vs_active_set(true, 1e-4); }

// Warm start (RiccatiIpmOptions::warm_start, as the RTI path uses it): a run of
// neighbouring QPs (the gradient moves a little from one to the next, as between
// RTI samples), each solved from the previous solution's multipliers, matches
// the active-set solution to 1e-8 like the cold start. (On these generic QPs the
// warm start saves nothing: 9-16 iterations against 9.7 cold for floors 1e-1..1e-4,
// with the cold restarts of the abandoned warm starts counted; on the delta
// robot's RTI QPs it saves 2 of 8, docs/qp.md.)
TEST(RiccatiIpm, WarmStartOnNeighbouringQpsMatchesTheActiveSetSolution) {
  std::mt19937 rng(4244);
  std::normal_distribution<double> nd(0.0, 1.0);
  int warm_it = 0, cold_it = 0, solved = 0;
  for (int n : {3, 8, 20, 33}) {
    for (double cond : {1.0, 1e2}) {
      const TestQp p0 = test::random_qp(n, n / 2 + 1, cond, 0.3, rng, true, false);
      OcpQp q = as_stage_qp(p0);
      RiccatiIpmOptions wo;
      wo.warm_start = true;
      wo.warm_floor = 1e-3;
      RiccatiIpmSolver warm(q.dims, wo), cold(q.dims);
      TestQp p = p0;
      for (int step = 0; step < 6; ++step) {
        for (int i = 0; i < n; ++i) p.g[i] = p0.g[i] + 1e-3 * step * nd(rng);
        q.g[0] = p.g;
        QpOptions qo;
        qo.max_iterations = static_cast<int>(10 * (n + p.A.rows()) + 100);
        DenseQpSolver ds(n, static_cast<int>(p.A.rows()), qo);
        ASSERT_EQ(ds.set_hessian(p.H), QpStatus::OPTIMAL);
        ds.set_constraints(p.A);
        const Dense a{ds.solve(p.g, p.lb, p.ub, p.lbA, p.ubA), ds.z()};
        ASSERT_EQ(a.status, QpStatus::OPTIMAL) << "n=" << n << " step " << step << ": " << ds.last_message();
        QpInfo wi, ci;
        ASSERT_EQ(warm.solve(q, Eigen::VectorXd(0), &wi), QpStatus::OPTIMAL) << warm.last_message();
        ASSERT_EQ(cold.solve(q, Eigen::VectorXd(0), &ci), QpStatus::OPTIMAL) << cold.last_message();
        const double scale = 1 + a.z.lpNorm<Eigen::Infinity>();
        EXPECT_LE((warm.w()[0] - a.z).lpNorm<Eigen::Infinity>(), 1e-8 * scale) << "n=" << n << " step " << step;
        EXPECT_LE((cold.w()[0] - a.z).lpNorm<Eigen::Infinity>(), 1e-8 * scale) << "n=" << n << " step " << step;
        if (step > 0) warm_it += wi.iterations, cold_it += ci.iterations, ++solved;
      }
    }
  }
  std::printf("neighbouring QPs: %d, mean IPM iterations warm %.2f, cold %.2f\n", solved,
              static_cast<double>(warm_it) / solved, static_cast<double>(cold_it) / solved);
  EXPECT_GT(solved, 0);
}

// ------------------------------------------------ RiccatiActiveSetSolver
//
// The primal-dual active set solver on the Riccati recursion (the RTI path's
// solver): the same generated QPs against the dense active-set solver, random
// multi-stage problems against the dense solver on the whole stage-wise QP
// (dynamics and x_0 as equality rows), prepare at one x_0 + solve at another
// against a fresh solve, and no allocation in prepare() / solve().

namespace {

struct AsRun {
  int count = 0, optimal = 0;
};

AsRun generated_with_active_set(bool degenerate, double tol) {
  std::mt19937 rng(degenerate ? 4343 : 4342);
  AsRun run;
  for (int n : {1, 2, 3, 5, 8, 13, 20, 33, 50}) {
    for (double cond : {1.0, 1e2, 1e4}) {
      for (int rep = 0; rep < 3; ++rep) {
        const int m = rep == 0 ? 0 : (rep == 1 ? n / 2 + 1 : n + 7);
        const TestQp p = test::random_qp(n, m, cond, rep == 2 ? 0.45 : 0.3, rng, true, degenerate);
        const Dense a = dense_solve(p);
        EXPECT_EQ(a.status, QpStatus::OPTIMAL);
        OcpQp q = as_stage_qp(p);
        RiccatiActiveSetSolver s(q.dims);
        QpInfo info;
        const QpStatus st = s.solve(q, Eigen::VectorXd(0), &info);
        ++run.count;
        if (st != QpStatus::OPTIMAL) {
          EXPECT_EQ(st, QpStatus::MAX_ITERATIONS) << s.last_message();
          EXPECT_NE(s.last_message()[0], 0);
          continue;
        }
        ++run.optimal;
        const double err = (s.w()[0] - a.z).lpNorm<Eigen::Infinity>();
        EXPECT_LE(err, tol * (1 + a.z.lpNorm<Eigen::Infinity>()))
            << "n=" << n << " m=" << m << " cond=" << cond << " rep=" << rep << " err=" << err;
        const double kkt = qp_kkt_residual(p.H, p.g, p.A, p.lb, p.ub, p.lbA, p.ubA, s.w()[0], s.y_bounds()[0],
                                           s.y_general()[0]);
        EXPECT_LE(kkt, tol * test::kkt_scale(p)) << "n=" << n << " m=" << m << " cond=" << cond;
      }
    }
  }
  std::printf("generated QPs (%s) with the Riccati active set: %d, OPTIMAL %d (the rest MAX_ITERATIONS)\n",
              degenerate ? "degenerate" : "non-degenerate", run.count, run.optimal);
  return run;
}

/// A random stage-wise QP: nx states, nu controls, box bounds on u (all
/// stages) and on two states (stages >= 1), one general row per stage k < N.
OcpQp random_ocp_qp(int N, int nx, int nu, std::mt19937& rng, double bound) {
  std::normal_distribution<double> nd(0.0, 1.0);
  OcpQpDims d = OcpQpDims::uniform(N, nx, nu);
  for (int k = 0; k <= N; ++k) {
    if (k < N)
      for (int j = 0; j < nu; ++j) d.idxb[k].push_back(nx + j);
    if (k >= 1)
      for (int j = 0; j < std::min(2, nx); ++j) d.idxb[k].push_back(j);
    d.ng[k] = k < N ? 1 : 0;
  }
  OcpQp q(d);
  for (int k = 0; k <= N; ++k) {
    const int n = k < N ? nx + nu : nx;
    Eigen::MatrixXd M(n, n);
    for (int i = 0; i < n; ++i)
      for (int j = 0; j < n; ++j) M(i, j) = nd(rng);
    q.H[k] = M * M.transpose() / n + 0.1 * Eigen::MatrixXd::Identity(n, n);
    for (int i = 0; i < n; ++i) q.g[k][i] = nd(rng);
    if (k < N) {
      for (int i = 0; i < nx; ++i)
        for (int j = 0; j < nx + nu; ++j) q.BA[k](i, j) = (j < nx ? (i == j ? 1.0 : 0.0) : 0.0) + 0.3 * nd(rng);
      for (int i = 0; i < nx; ++i) q.b[k][i] = 0.1 * nd(rng);
      for (int j = 0; j < n; ++j) q.C[k](0, j) = nd(rng);
      q.lg[k][0] = -2 * bound;
      q.ug[k][0] = 2 * bound;
    }
    for (int i = 0; i < static_cast<int>(d.idxb[k].size()); ++i) {
      q.lb[k][i] = -bound;
      q.ub[k][i] = bound;
    }
  }
  return q;
}

/// The stage-wise QP as one dense QP: z = [w_0; ...; w_N], the dynamics and
/// x_0 = x0 as equality rows, the bounds and general rows as rows.
Dense dense_ocp_solve(const OcpQp& q, const Eigen::VectorXd& x0) {
  const OcpQpDims& d = q.dims;
  const int N = d.N, nx = d.nx, nw = d.nx + d.nu;
  const int n = N * nw + nx;
  int m = nx + N * nx;
  for (int k = 0; k <= N; ++k) m += static_cast<int>(d.idxb[k].size()) + d.ng[k];
  Eigen::MatrixXd H = Eigen::MatrixXd::Zero(n, n), A = Eigen::MatrixXd::Zero(m, n);
  Eigen::VectorXd g(n), lbA(m), ubA(m);
  const Eigen::VectorXd lb = Eigen::VectorXd::Constant(n, -kInf), ub = Eigen::VectorXd::Constant(n, kInf);
  int r = 0;
  for (int k = 0; k <= N; ++k) {
    const int off = k * nw, nk = k < N ? nw : nx;
    H.block(off, off, nk, nk) = q.H[k];
    g.segment(off, nk) = q.g[k];
    for (std::size_t i = 0; i < d.idxb[k].size(); ++i, ++r) {
      A(r, off + d.idxb[k][i]) = 1;
      lbA[r] = q.lb[k][static_cast<Eigen::Index>(i)];
      ubA[r] = q.ub[k][static_cast<Eigen::Index>(i)];
    }
    for (int i = 0; i < d.ng[k]; ++i, ++r) {
      A.block(r, off, 1, nk) = q.C[k].row(i);
      lbA[r] = q.lg[k][i];
      ubA[r] = q.ug[k][i];
    }
    if (k < N)
      for (int i = 0; i < nx; ++i, ++r) {
        A.block(r, off, 1, nw) = q.BA[k].row(i);
        A(r, off + nw + i) = -1;
        lbA[r] = ubA[r] = -q.b[k][i];
      }
  }
  for (int i = 0; i < nx; ++i, ++r) {
    A(r, i) = 1;
    lbA[r] = ubA[r] = x0[i];
  }
  QpOptions o;
  o.max_iterations = 10 * (n + m) + 100;
  DenseQpSolver s(n, m, o);
  EXPECT_EQ(s.set_hessian(H), QpStatus::OPTIMAL);
  s.set_constraints(A);
  const QpStatus st = s.solve(g, lb, ub, lbA, ubA);  // INFEASIBLE for some draws (skipped by the caller)
  return {st, s.z()};
}

double stage_error(const RiccatiActiveSetSolver& s, const OcpQp& q, const Eigen::VectorXd& z, double* scale) {
  const int N = q.dims.N, nw = q.dims.nx + q.dims.nu;
  double e = 0;
  *scale = 1 + z.lpNorm<Eigen::Infinity>();
  for (int k = 0; k <= N; ++k)
    e = std::max(e, (s.w()[k] - z.segment(k * nw, s.w()[k].size())).lpNorm<Eigen::Infinity>());
  return e;
}

}  // namespace

TEST(RiccatiActiveSet, GeneratedQpsMatchTheActiveSetSolutionTo1e8) {
  const AsRun r = generated_with_active_set(false, 1e-8);
  // The primal-dual active-set rule may cycle on dense generic QPs (then
  // MAX_ITERATIONS, the RTI path falls back to the interior point); most settle.
  EXPECT_GE(r.optimal, r.count * 3 / 4);
}

TEST(RiccatiActiveSet, DegenerateGeneratedQpsAreNeverAWrongOptimal) {
  const AsRun r = generated_with_active_set(true, 1e-8);
  EXPECT_GE(r.optimal, r.count / 2);
}

TEST(RiccatiActiveSet, MultiStageQpsMatchTheDenseSolutionAndThePreparedStepIsExact) {
  std::mt19937 rng(4345);
  std::normal_distribution<double> nd(0.0, 1.0);
  int cases = 0, fast = 0;
  for (int N : {1, 3, 10, 25}) {
    for (int nx : {1, 3, 6}) {
      for (int nu : {1, 2}) {
        for (double bound : {0.3, 1.0, 100.0}) {
          const OcpQp q = random_ocp_qp(N, nx, nu, rng, bound);
          Eigen::VectorXd xa(nx), xb(nx);
          for (int i = 0; i < nx; ++i) xa[i] = 0.2 * nd(rng), xb[i] = xa[i] + 0.02 * nd(rng);
          for (int i = 0; i < std::min(2, nx); ++i) xa[i] = std::clamp(xa[i], -bound, bound), xb[i] = std::clamp(xb[i], -bound, bound);
          const Dense da = dense_ocp_solve(q, xa), db = dense_ocp_solve(q, xb);
          if (da.status != QpStatus::OPTIMAL || db.status != QpStatus::OPTIMAL) continue;  // infeasible draw
          // Cold (no working set) with up to ~60 active constraints: one change
          // at a time after the first few, so allow many changes.
          RiccatiActiveSetOptions o;
          o.max_changes = 300;
          RiccatiActiveSetSolver s(q.dims, o);
          QpInfo info;
          ASSERT_EQ(s.solve(q, xa, &info), QpStatus::OPTIMAL) << "N=" << N << " nx=" << nx << ": " << s.last_message();
          double sc = 0;
          const double ea = stage_error(s, q, da.z, &sc);
          EXPECT_LE(ea, 1e-8 * sc) << "N=" << N << " nx=" << nx << " nu=" << nu;
          // Prepared at xa, solved at xb (the RTI split): equal to the dense solve at xb.
          ASSERT_EQ(s.prepare(q, xa), QpStatus::OPTIMAL) << s.last_message();
          ASSERT_EQ(s.solve(xb, &info), QpStatus::OPTIMAL) << s.last_message();
          const double eb = stage_error(s, q, db.z, &sc);
          EXPECT_LE(eb, 1e-8 * sc) << "N=" << N << " nx=" << nx << " nu=" << nu << " bound=" << bound;
          fast += info.iterations == 1;
          ++cases;
        }
      }
    }
  }
  std::printf("multi-stage QPs: %d, solved at the new x0 by the prepared forward sweep alone: %d\n", cases, fast);
  EXPECT_GE(cases, 50);
  EXPECT_GT(fast, 0);
  EXPECT_LT(fast, cases);  // the set also changed in some: the slow path is exercised
}

TEST(RiccatiActiveSet, ReportsBadInputAndSolveWithoutPrepare) {
  std::mt19937 rng(4346);
  OcpQp q = random_ocp_qp(4, 3, 2, rng, 1.0);
  RiccatiActiveSetSolver s(q.dims);
  Eigen::VectorXd x0 = Eigen::VectorXd::Zero(3);
  EXPECT_EQ(s.solve(x0), QpStatus::NUMERICAL_ERROR);  // not prepared
  EXPECT_NE(std::string(s.last_message()).find("prepare"), std::string::npos);
  q.lb[2][0] = 2;
  q.ub[2][0] = 1;
  EXPECT_EQ(s.prepare(q, x0), QpStatus::INFEASIBLE);
  EXPECT_NE(std::string(s.last_message()).find("lower > upper"), std::string::npos);
  q.lb[2][0] = -1;
  q.H[1](0, 0) = std::numeric_limits<double>::quiet_NaN();
  EXPECT_EQ(s.prepare(q, x0), QpStatus::NUMERICAL_ERROR);
  q.H[1](0, 0) = 1;
  EXPECT_EQ(s.prepare(q, Eigen::VectorXd::Zero(2)), QpStatus::NUMERICAL_ERROR);  // wrong size
  EXPECT_EQ(s.prepare(q, x0), QpStatus::OPTIMAL) << s.last_message();
  EXPECT_EQ(s.solve(Eigen::VectorXd::Constant(3, std::numeric_limits<double>::infinity())), QpStatus::NUMERICAL_ERROR);
}

TEST(RiccatiActiveSet, PrepareAndSolveDoNotAllocate) {
  std::mt19937 rng(4347);
  std::normal_distribution<double> nd(0.0, 1.0);
  OcpQp q = random_ocp_qp(20, 6, 2, rng, 0.5);
  RiccatiActiveSetOptions o;
  o.max_changes = 300;
  RiccatiActiveSetSolver s(q.dims, o);
  Eigen::VectorXd x0 = Eigen::VectorXd::Constant(6, 0.1), x1 = x0;
  ASSERT_EQ(s.solve(q, x0), QpStatus::OPTIMAL) << s.last_message();
  test::AllocationCounter counter;
  int changes = 0;
  for (int i = 0; i < 10; ++i) {
    for (int k = 0; k <= 20; ++k) q.g[k] *= 1.05;
    for (int j = 0; j < 6; ++j) x1[j] = x0[j] + 0.05 * nd(rng);
    x1[0] = std::clamp(x1[0], -0.5, 0.5);
    x1[1] = std::clamp(x1[1], -0.5, 0.5);
    if (i % 3 == 0) s.shift_working_set();
    ASSERT_EQ(s.prepare(q, x0), QpStatus::OPTIMAL) << s.last_message();
    changes += s.last_changes();
    ASSERT_EQ(s.solve(x1), QpStatus::OPTIMAL) << s.last_message();
  }
  EXPECT_EQ(counter.count(), 0u);
  EXPECT_GT(changes, 0);  // the working set changed (the factorization from a stage was run)
}
