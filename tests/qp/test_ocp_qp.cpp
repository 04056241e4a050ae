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
