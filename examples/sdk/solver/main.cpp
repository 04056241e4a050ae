// Smallest in-process liftmpc::OcpSolver consumer:
//   liftmpc-solver-example FILE.json [steps]
// Reads the OCP (JSON form, docs/ocp.md), prepares, and runs `steps` (default 5)
// real-time iterations from the definition's x_init, printing u0 and the timings.
// Exit codes: 0 ok, 1 a step did not succeed, 2 bad arguments or a rejected OCP.
#include <cstdlib>
#include <iostream>
#include <string>

#include <liftmpc/json.hpp>
#include <liftmpc/ocp_solver.hpp>
#include <liftmpc/version.hpp>

int main(int argc, char** argv) {
  if (argc < 2) {
    std::cerr << "usage: liftmpc-solver-example FILE.json [steps]\n";
    return 2;
  }
  const int steps = argc > 2 ? std::atoi(argv[2]) : 5;
  std::string text, error;
  liftmpc::OcpDefinition def;
  if (!liftmpc::read_text_file(argv[1], &text, &error) || !liftmpc::from_json(text, def, &error)) {
    std::cerr << argv[1] << ": " << error << "\n";
    return 2;
  }
  auto solver = liftmpc::OcpSolver::create(def, &error);
  if (!solver) {
    std::cerr << "rejected: " << error << "\n";
    return 2;
  }
  std::cout << "liftmpc " << liftmpc::kVersion << ": " << def.id << " (" << def.model << "), nx "
            << solver->dims().nx << ", nu " << solver->dims().nu << ", N " << def.N << "\n";
  liftmpc::StateEstimate est;
  est.ocp_id = def.id;
  est.x0 = def.x_init;
  liftmpc::RtiSolution sol;
  solver->prepare();
  for (int k = 0; k < steps; ++k) {
    est.sequence = static_cast<uint64_t>(k);
    if (solver->feedback(est, sol) != liftmpc::SolveStatus::SUCCESS) {
      std::cerr << "step " << k << ": " << liftmpc::to_string(sol.status) << " " << sol.message << "\n";
      return 1;
    }
    std::cout << "step " << k << ": u0 =";
    for (double u : sol.u0) std::cout << " " << u;
    std::cout << "  (feedback " << sol.stats.feedback_us << " us, cost " << sol.stats.cost << ")\n";
    solver->prepare();
  }
  return 0;
}
