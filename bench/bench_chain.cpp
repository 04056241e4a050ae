// requires: liftmpc_solver
// liftmpc-bench chain [--nm 3|4|5] [--iterations K] [--reps R] [--scheme NAME] [--threads T]
//                     [--json FILE|-]
//
// acados' chain-of-masses problem (benchmark spec section 2, the acados C
// example nonlinear_chain_ocp_nlp): N = 15, Ts = 0.25, Gauss-Legendre S = 3
// (GL3) with one integration step, linear least squares, |u| <= 10, the wall
// y >= -0.01, x0 and xref of the spec. acados times every call of
// ocp_nlp_solve (tic/toc around it); with SQP_RTI a call is one RTI iteration
// at the fixed x0: linearize (integrate) + condense + QP + step. Here one call
// is the same iteration: prepare(false) (no shift: x0 is fixed) + feedback(x0),
// timed with a monotonic clock around both. Each repetition starts from the
// spec's initial guess (x_k = xref, u_k = 0) with a fresh solver (acados' loop
// re-initializes its guess every repetition) and makes K calls; the first call
// of a repetition carries the lifted schemes' initial exact step and is
// reported apart. The cost after K calls is checked against the published
// optimum (RTI at fixed x0 is the full-step Gauss-Newton SQP).
#include <cmath>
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
#include "machine.hpp"

using namespace liftmpc;
using liftmpc::bench::summarize;

namespace {

struct Row {
  const char* name;
  IntegratorScheme scheme;
  int newton_iterations;
  double acados_us;       // acados side by side (benchmark spec), < 0: none
  const char* acados_what;
  std::vector<double> call, integration, condensing, qp, feedback, first_call;
  double final_cost = 0;
  int failures = 0;
};

}  // namespace

int liftmpc_bench_chain(int argc, char** argv) {
  int nm = 4, iterations = 20, reps = 30, threads = 1;
  std::string only, json_path;
  auto cli = liftmpc::bench::make_subcommand("chain", "The chain of masses benchmark");
  cli.add_option("--nm", nm, "masses (3, 4 or 5: the published data)")->capture_default_str();
  cli.add_option("--iterations", iterations, "iterations")->capture_default_str()->check(CLI::Range(2, 1000000));
  cli.add_option("--reps", reps, "repetitions")->capture_default_str()->check(CLI::Range(1, 1000000));
  cli.add_option("--scheme", only, "run one scheme only; default: all");
  std::string qp_path_option = "auto";
  cli.add_option("--qp", qp_path_option, "QP path: auto (the solver's choice by N), dense or riccati")
      ->capture_default_str()
      ->check(CLI::IsMember({"auto", "dense", "riccati"}));
  cli.add_option("--threads", threads, "solver threads")->capture_default_str()->check(CLI::Range(1, 256));
  auto* json_opt = liftmpc::bench::add_json_option(cli, json_path);
  if (const int rc = liftmpc::bench::parse_subcommand(cli, argc, argv); rc >= 0) return rc;
  liftmpc::bench::finish_json_option(json_opt, json_path);
  if (nm < 3 || nm > 5) {
    std::fprintf(stderr, "--nm: must be 3, 4 or 5 (the published data), got %d\n", nm);
    return 2;
  }
  using S = IntegratorScheme;
  // acados figures (HPIPM, full condensing, GL3 1 step) from the benchmark spec, nm = 4 only.
  const bool peer = nm == 4;
  std::vector<Row> rows = {
      {"single", S::SINGLE_NEWTON, 1, peer ? 313.0 : -1.0, "lifted IRK", {}, {}, {}, {}, {}, {}},
      {"simplified", S::SIMPLIFIED_NEWTON, 1, peer ? 313.0 : -1.0, "lifted IRK", {}, {}, {}, {}, {}, {}},
      {"exact", S::EXACT_LIFTED, 1, peer ? 313.0 : -1.0, "lifted IRK", {}, {}, {}, {}, {}, {}},
      {"standard", S::STANDARD, 3, peer ? 457.0 : -1.0, "IRK 3 Newton it.", {}, {}, {}, {}, {}, {}},
  };
  const std::vector<double> x0v = problems::chain_x0(nm);
  const Eigen::Map<const Eigen::VectorXd> x0(x0v.data(), static_cast<Eigen::Index>(x0v.size()));
  const double ref_cost = problems::chain_reference_cost(nm);
  std::string qp_path = "?";
  for (int rep = 0; rep < reps; ++rep) {
    for (Row& r : rows) {
      if (!only.empty() && only != r.name) continue;
      OcpDefinition def = problems::chain(nm, r.scheme, 3, 1);
      def.integrator.newton_iterations = r.newton_iterations;
      std::string err;
      ExecutionOptions exec;
      exec.threads = threads;
      exec.qp_solver = qp_path_option == "dense" ? QpSolverKind::DENSE : (qp_path_option == "riccati" ? QpSolverKind::RICCATI : QpSolverKind::AUTO);
      auto solver = OcpSolver::create(def, exec, &err);
      if (!solver) {
        std::fprintf(stderr, "chain: %s: %s\n", r.name, err.c_str());
        return 1;
      }
      qp_path = to_string(solver->qp_solver());
      RtiSolution sol = solver->make_solution();
      for (int k = 0; k < iterations; ++k) {
        const double t0 = bench::now_us();
        solver->prepare(false);
        const SolveStatus st = solver->feedback(x0, sol);
        const double t = bench::now_us() - t0;
        if (st != SolveStatus::SUCCESS) ++r.failures;
        if (k == 0) {
          r.first_call.push_back(t);
          continue;
        }
        r.call.push_back(t);
        r.integration.push_back(sol.stats.integration_us);
        r.condensing.push_back(sol.stats.condensing_us);
        r.qp.push_back(sol.stats.qp_us);
        r.feedback.push_back(sol.stats.feedback_us);
      }
      solver->prepare(false);  // cost at the final iterate
      r.final_cost = solver->cost();
    }
  }
  const std::string machine = bench::machine_description();
  std::printf("Chain of masses nm = %d (nx = %d, nu = 3), N = 15, Ts = 0.25, GL3 1 step; %d reps x %d RTI calls "
              "at fixed x0 (first call apart); QP path %s, %d preparation thread(s)\nmachine: %s\n\n",
              nm, 6 * (nm - 1), reps, iterations, qp_path.c_str(), threads, machine.c_str());
  std::printf("| scheme | integration median / p99 | condensing + QP prep median / p99 | QP median / p99 | "
              "RTI call median / p99 | min | first call median | cost after %d calls (ref %.11f) | acados | ratio |\n",
              iterations, ref_cost);
  std::printf("| --- | --- | --- | --- | --- | --- | --- | --- | --- | --- |\n");
  for (const Row& r : rows) {
    if (r.call.empty()) continue;
    const auto in = summarize(r.integration), cd = summarize(r.condensing), qp = summarize(r.qp),
               c = summarize(r.call), f = summarize(r.first_call);
    char peer_s[64] = "n/a", ratio[32] = "n/a";
    if (r.acados_us > 0) {
      std::snprintf(peer_s, sizeof peer_s, "%.0f (%s)", r.acados_us, r.acados_what);
      std::snprintf(ratio, sizeof ratio, "%.2f", c.median / r.acados_us);
    }
    std::printf("| %s%s | %.1f / %.1f | %.1f / %.1f | %.1f / %.1f | **%.1f** / %.1f | %.1f | %.1f | %.11f%s | %s | %s |\n",
                r.name, r.scheme == S::STANDARD ? " L=3" : "", in.median, in.p99, cd.median, cd.p99, qp.median,
                qp.p99, c.median, c.p99, c.min, f.median, r.final_cost,
                std::abs(r.final_cost - ref_cost) <= 1e-6 * ref_cost ? "" : " (MISMATCH)", peer_s, ratio);
    if (r.failures) std::printf("  %s: %d calls did not return SUCCESS\n", r.name, r.failures);
  }
  if (!json_path.empty()) {
    std::string js = "{\"benchmark\": \"chain\", \"nm\": " + std::to_string(nm) + ", \"machine\": \"" + machine +
                     "\", \"qp_path\": \"" + qp_path + "\", \"threads\": " + std::to_string(threads) +
                     ", \"reps\": " + std::to_string(reps) + ", \"iterations\": " + std::to_string(iterations) +
                     ", \"reference_cost\": " + std::to_string(ref_cost) + ", \"rows\": [";
    bool firstrow = true;
    for (const Row& r : rows) {
      if (r.call.empty()) continue;
      const auto in = summarize(r.integration), cd = summarize(r.condensing), qp = summarize(r.qp),
                 c = summarize(r.call), f = summarize(r.first_call);
      char buf[1024];
      std::snprintf(buf, sizeof buf,
                    "%s\n  {\"scheme\": \"%s\", \"newton_iterations\": %d, \"integration_us\": %.2f, "
                    "\"integration_p99_us\": %.2f, \"condensing_us\": %.2f, \"condensing_p99_us\": %.2f, "
                    "\"qp_us\": %.2f, \"qp_p99_us\": %.2f, \"call_us\": %.2f, \"call_p99_us\": %.2f, "
                    "\"call_min_us\": %.2f, \"first_call_us\": %.2f, \"samples\": %zu, \"final_cost\": %.12f, "
                    "\"failures\": %d, \"acados_us\": %.1f}",
                    firstrow ? "" : ",", r.name, r.newton_iterations, in.median, in.p99, cd.median, cd.p99,
                    qp.median, qp.p99, c.median, c.p99, c.min, f.median, c.samples, r.final_cost, r.failures,
                    r.acados_us);
      firstrow = false;
      js += buf;
    }
    js += "\n]}\n";
    if (json_path == "-") {
      std::fputs(js.c_str(), stdout);
    } else {
      std::ofstream(json_path) << js;
      std::printf("\nwrote %s\n", json_path.c_str());
    }
  }
  for (const Row& r : rows)
    if (!r.call.empty() && (r.failures || !(std::abs(r.final_cost - ref_cost) <= 1e-6 * ref_cost))) return 1;
  return 0;
}
