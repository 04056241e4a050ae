// The memory estimate that check_ocp compares with OcpLimits::kMaxMemoryBytes
// (and that a service budget can use) against the heap an OcpSolver really
// holds after setup and a first RTI step, measured by the allocation hook of
// tests/support: within 20% for problems of different shapes.
#include <gtest/gtest.h>

#include <cmath>
#include <string>

#include "alloc_counter.hpp"
#include "liftmpc/ocp_solver.hpp"
#include "liftmpc/ocp_validate.hpp"
#include "liftmpc/problems.hpp"

using namespace liftmpc;
namespace pb = liftmpc::problems;

namespace {

struct Measured {
  double estimate = 0;
  double held = 0;  ///< bytes held by the solver after create + prepare + feedback
};

Measured measure(const OcpDefinition& d, const std::vector<double>& x0) {
  Measured m;
  const OcpCheck c = check_ocp(d);
  EXPECT_TRUE(c.ok()) << format_errors(c.errors);
  m.estimate = c.memory_bytes;
  // The caller's solution, sized before the measurement: only what the solver holds counts.
  RtiSolution out;
  out.ocp_id.reserve(64);
  out.message.reserve(256);
  out.u0.assign(static_cast<std::size_t>(c.dims.nu), 0.0);
  out.U.assign(static_cast<std::size_t>(c.dims.N) * c.dims.nu, 0.0);
  out.X.assign(static_cast<std::size_t>(c.dims.N + 1) * c.dims.nx, 0.0);
  const long long before = test::thread_live_bytes();
  {
    std::string err;
    auto solver = OcpSolver::create(d, &err);
    EXPECT_TRUE(solver) << err;
    if (!solver) return m;
    solver->prepare();
    StateEstimate e;
    e.ocp_id = d.id;
    e.x0 = x0;
    solver->feedback(e, out);
    solver->prepare();
    m.held = static_cast<double>(test::thread_live_bytes() - before);
  }
  return m;
}

std::string describe(const OcpDefinition& d) {
  return d.model + " N=" + std::to_string(d.N) + " S=" + std::to_string(d.integrator.stages) +
         " Ns=" + std::to_string(d.integrator.steps) + " scheme=" + to_string(d.integrator.scheme);
}

}  // namespace

TEST(MemoryEstimate, WithinTwentyPercentOfWhatTheSolverHolds) {
  std::vector<std::pair<OcpDefinition, std::vector<double>>> defs;
  const auto delta_x0 = pb::delta_robot_equilibrium_state();
  defs.push_back({pb::delta_robot(IntegratorScheme::EXACT_LIFTED, 4, 1), delta_x0});
  defs.push_back({pb::delta_robot(IntegratorScheme::SINGLE_NEWTON, 3, 2), delta_x0});
  defs.push_back({pb::delta_robot(IntegratorScheme::STANDARD, 2, 4), delta_x0});
  {
    OcpDefinition d = pb::delta_robot(IntegratorScheme::INEXACT_REUSE, 4, 1);
    d.N = 80;  // long horizon: the condensed QP dominates
    defs.push_back({d, delta_x0});
  }
  defs.push_back({pb::chain(4), pb::chain_x0(4)});
  {
    OcpDefinition d = pb::chain(5, IntegratorScheme::SIMPLIFIED_NEWTON);
    d.N = 40;
    defs.push_back({d, pb::chain_x0(5)});
  }
  {
    // Beyond riccati_crossover_N: the Riccati path (ExecutionOptions AUTO).
    OcpDefinition d = pb::delta_robot(IntegratorScheme::EXACT_LIFTED, 4, 1);
    d.N = 150;
    defs.push_back({d, delta_x0});
  }
  for (auto& [d, x0] : defs) {
    d.id = "memory";
    const Measured m = measure(d, x0);
    ASSERT_GT(m.held, 0) << describe(d);
    const double ratio = m.estimate / m.held;
    std::printf("%-55s estimate %10.0f B, held %10.0f B, ratio %.3f\n", describe(d).c_str(), m.estimate, m.held,
                ratio);
    EXPECT_LE(std::abs(m.estimate - m.held), 0.2 * m.held)
        << describe(d) << ": estimate " << m.estimate << " B, held " << m.held << " B";
  }
}

TEST(MemoryEstimate, InvalidSizesGiveNoEstimate) {
  OcpDefinition d = pb::delta_robot(IntegratorScheme::EXACT_LIFTED, 4, 1);
  d.N = 0;
  EXPECT_EQ(check_ocp(d).memory_bytes, 0.0);
}
