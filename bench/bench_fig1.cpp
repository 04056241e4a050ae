// requires: liftmpc_solver
// liftmpc-bench fig1 [--out FILE.csv] [--iterations K]
// The seed paper's Fig. 1: SQP convergence ||W - W*||_inf per iteration for
// each integrator scheme (Gauss S = 3, N_s = 2, standard with L = 5) on the
// delta-robot OCP from the equilibrium towards p_ref = (0.05, 0.05, -0.55).
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "cli.hpp"
#include "liftmpc/ocp_solver.hpp"
#include "liftmpc/problems.hpp"

using namespace liftmpc;

int liftmpc_bench_fig1(int argc, char** argv) {
  std::string out = "fig1.csv";
  int iterations = 25;
  auto cli = liftmpc::bench::make_subcommand("fig1", "The seed paper's Fig. 1: SQP convergence per scheme");
  cli.add_option("--out", out, "output CSV")->capture_default_str();
  cli.add_option("--iterations", iterations, "SQP iterations")->capture_default_str()->check(CLI::Range(1, 100000));
  if (const int rc = liftmpc::bench::parse_subcommand(cli, argc, argv); rc >= 0) return rc;
  const std::array<double, 3> target{0.05, 0.05, -0.55};
  auto make = [&](IntegratorScheme s) {
    OcpDefinition def = problems::delta_robot(s, 3, 2, target);
    def.options.mode = SolverMode::SQP;
    std::string err;
    auto solver = OcpSolver::create(def, &err);
    if (!solver) std::fprintf(stderr, "fig1: %s\n", err.c_str());
    return solver;
  };
  const std::vector<double> x0v = problems::delta_robot_equilibrium_state();
  const Eigen::Map<const Eigen::VectorXd> x0(x0v.data(), 18);
  // W*: exact lifted SQP converged tightly.
  auto ref = make(IntegratorScheme::EXACT_LIFTED);
  if (!ref) return 1;
  RtiSolution sol;
  ref->solve_sqp(x0, sol, 200);
  const Eigen::MatrixXd Xs = ref->X(), Us = ref->U();

  const IntegratorScheme schemes[] = {IntegratorScheme::STANDARD, IntegratorScheme::EXACT_LIFTED,
                                      IntegratorScheme::INEXACT_REUSE, IntegratorScheme::SIMPLIFIED_NEWTON,
                                      IntegratorScheme::SINGLE_NEWTON};
  std::vector<std::vector<double>> dist(5);
  for (int s = 0; s < 5; ++s) {
    auto solver = make(schemes[s]);
    if (!solver) return 1;
    auto distance = [&] {
      return std::max((solver->X() - Xs).cwiseAbs().maxCoeff(), (solver->U() - Us).cwiseAbs().maxCoeff());
    };
    dist[s].push_back(distance());
    for (int k = 0; k < iterations; ++k) {
      solver->solve_sqp(x0, sol, 1);
      dist[s].push_back(distance());
    }
  }
  std::ofstream f(out);
  f << "iteration,standard,exact,reuse,simplified,single\n";
  std::printf("%4s %12s %12s %12s %12s %12s\n", "it", "standard", "exact", "reuse", "simplified", "single");
  for (int k = 0; k <= iterations; ++k) {
    f << k;
    std::printf("%4d", k);
    for (int s = 0; s < 5; ++s) {
      f << "," << dist[s][k];
      std::printf(" %12.3e", dist[s][k]);
    }
    f << "\n";
    std::printf("\n");
  }
  std::printf("wrote %s\n", out.c_str());
  return 0;
}
