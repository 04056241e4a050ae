// The delta-robot closed loop of the benchmark (the seed paper's Fig. 2).
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>

#include "liftmpc/closed_loop.hpp"
#include "liftmpc/problems.hpp"

using namespace liftmpc;

namespace {

struct Case {
  IntegratorScheme scheme;
  int stages, steps;
};

double position_error(const ClosedLoopRecord& r) {
  double e = 0;
  for (int i = 0; i < 3; ++i) e = std::max(e, std::abs(r.x[3 + i] - r.p_ref[i]));
  return e;
}

std::vector<ClosedLoopRecord> run(const OcpDefinition& def) {
  std::string err;
  ClosedLoopOptions opt;
  auto rec = run_delta_robot_closed_loop(def, opt, &err);
  EXPECT_EQ(rec.size(), 200u) << err;
  return rec;
}

}  // namespace

TEST(ClosedLoop, DeltaRobotRtiTracksTargetsWithinBoundsAndCloseToSqp) {
  // The reference: a fully converged SQP controller.
  OcpDefinition sqp_def = problems::delta_robot(IntegratorScheme::EXACT_LIFTED, 4, 1);
  sqp_def.options.mode = SolverMode::SQP;
  sqp_def.options.max_sqp_iterations = 100;
  sqp_def.options.sqp_tolerance = 1e-10;
  const auto sqp = run(sqp_def);
  ASSERT_EQ(sqp.size(), 200u);

  const Case cases[] = {{IntegratorScheme::STANDARD, 4, 1},          {IntegratorScheme::EXACT_LIFTED, 4, 1},
                        {IntegratorScheme::SIMPLIFIED_NEWTON, 4, 1}, {IntegratorScheme::SINGLE_NEWTON, 4, 1},
                        {IntegratorScheme::STANDARD, 3, 2},          {IntegratorScheme::EXACT_LIFTED, 3, 2},
                        {IntegratorScheme::INEXACT_REUSE, 3, 2},     {IntegratorScheme::SIMPLIFIED_NEWTON, 3, 2},
                        {IntegratorScheme::SINGLE_NEWTON, 3, 2}};
  for (const Case& c : cases) {
    const OcpDefinition def = problems::delta_robot(c.scheme, c.stages, c.steps);
    const auto rec = run(def);
    ASSERT_EQ(rec.size(), 200u);
    int active = 0;
    double max_violation = 0, max_dev = 0;
    for (std::size_t i = 0; i < rec.size(); ++i) {
      EXPECT_EQ(rec[i].status, SolveStatus::SUCCESS) << to_string(c.scheme) << " sample " << i;
      bool on_bound = false;
      for (int j = 0; j < 3; ++j) {
        const double T = rec[i].x[12 + j];
        max_violation = std::max(max_violation, std::abs(T) - 0.5);
        if (std::abs(T) > 0.5 - 1e-6) on_bound = true;
      }
      active += on_bound;
      for (int j = 0; j < 3; ++j) max_dev = std::max(max_dev, std::abs(rec[i].x[3 + j] - sqp[i].x[3 + j]));
    }
    // Position error at the end of each 1 s move (the sample before the next target).
    double end_err[4];
    for (int t = 0; t < 4; ++t) {
      const std::size_t last = 50 * t + 49;
      // The plant state after the last control of this target: the first
      // sample of the next target (or the final state) carries it.
      end_err[t] = position_error(rec[last]);
    }
    std::printf("%-10s S=%d Ns=%d: end errors %.3f %.3f %.3f %.3f mm, bound active on %d samples, "
                "max violation %.2e, max |p - p_sqp| %.2e m\n",
                to_string(c.scheme), c.stages, c.steps, 1e3 * end_err[0], 1e3 * end_err[1], 1e3 * end_err[2],
                1e3 * end_err[3], active, std::max(0.0, max_violation), max_dev);
    for (int t = 0; t < 4; ++t) EXPECT_LT(end_err[t], 1e-3) << to_string(c.scheme) << " target " << t;
    EXPECT_GT(active, 0) << to_string(c.scheme);
    EXPECT_LT(max_violation, 1e-6) << to_string(c.scheme);
    EXPECT_LT(max_dev, 1e-3) << to_string(c.scheme);
  }
}
