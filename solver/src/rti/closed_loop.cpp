#include "liftmpc/closed_loop.hpp"

#include <ctime>

#include "liftmpc/ocp_solver.hpp"
#include "liftmpc/problems.hpp"

namespace liftmpc {

namespace {
double thread_cpu_us() {
  timespec ts{};
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
  return 1e6 * static_cast<double>(ts.tv_sec) + 1e-3 * static_cast<double>(ts.tv_nsec);
}
}  // namespace

StateEstimate delta_robot_estimate(const OcpDefinition& def, const std::vector<double>& x,
                                   const std::array<double, 3>& p_ref, uint64_t sequence) {
  StateEstimate est;
  est.ocp_id = def.id;
  est.sequence = sequence;
  est.x0 = x;
  // Parameters [l, l_arm, m, J, g, p_ref(3)]; stage yref [p(3), v(6), T(3), I(3), u(3)];
  // terminal yref [p(3), v(6)] (problems::delta_robot).
  est.parameters = def.model_parameters;
  est.yref = def.cost.yref;
  est.yref_N = def.cost.yref_N;
  for (int i = 0; i < 3; ++i) {
    if (est.parameters.size() >= 8) est.parameters[5 + i] = p_ref[i];
    if (est.yref.size() >= 3) est.yref[i] = p_ref[i];
    if (est.yref_N.size() >= 3) est.yref_N[i] = p_ref[i];
  }
  return est;
}

std::vector<ClosedLoopRecord> run_delta_robot_closed_loop(
    const OcpDefinition& def, const ClosedLoopOptions& options, std::string* error,
    const std::function<void(const ClosedLoopRecord&)>& on_sample) {
  std::vector<ClosedLoopRecord> records;
  auto solver = OcpSolver::create(def, options.exec, error);
  if (!solver) return records;
  auto plant = Simulator::create(def.model, def.model_definition, def.model_parameters, def.Ts, options.plant, error);
  if (!plant) return records;
  const int nx = solver->dims().nx, nu = solver->dims().nu;
  std::vector<double> x = problems::delta_robot_equilibrium_state();
  std::vector<double> x_next(nx);
  const auto targets = problems::delta_robot_targets();
  RtiSolution sol;
  uint64_t seq = 0;
  double prep_cpu = 0;  // the previous prepare()'s CPU time
  for (const auto& target : targets) {
    for (int s = 0; s < options.samples_per_target; ++s) {
      StateEstimate est = delta_robot_estimate(def, x, target, seq);
      const double c0 = thread_cpu_us();
      solver->feedback(est, sol);
      const double fb_cpu = thread_cpu_us() - c0;
      ClosedLoopRecord rec;
      rec.t = static_cast<double>(seq) * def.Ts;
      rec.x = x;
      rec.u = sol.u0.size() == static_cast<std::size_t>(nu) ? sol.u0 : std::vector<double>(nu, 0.0);
      rec.p_ref = target;
      rec.status = sol.status;
      rec.stats = sol.stats;
      rec.cpu_us = seq == 0 ? 0.0 : prep_cpu + fb_cpu;
      if (!plant->step(x.data(), rec.u.data(), est.parameters.data(), x_next.data())) {
        if (error) *error = "plant: " + plant->last_error();
        records.push_back(rec);
        return records;
      }
      if (on_sample) on_sample(rec);
      records.push_back(std::move(rec));
      x = x_next;
      const double c1 = thread_cpu_us();
      solver->prepare();
      prep_cpu = thread_cpu_us() - c1;
      ++seq;
    }
  }
  return records;
}

}  // namespace liftmpc
