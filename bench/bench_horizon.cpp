// requires: liftmpc_solver
// liftmpc-bench horizon [--json] [--reps R] [--threads T] [--N a,b,...] [--qp dense|riccati|both]
// The cost of a longer horizon: the delta-robot closed loop of Table 2
// (single Newton, S = 4, N_s = 1, 200 samples through the 4 targets) with
// N = 10, 20, 40, 80, 160, 320 intervals (Ts = 0.02 each) for each QP path
// (dense = full condensing + active set, riccati = stage-wise interior point).
// Per N and path: preparation and feedback medians and p99 over all samples
// of R repetitions (the first sample, the set-up's preparation, is skipped),
// the QP iterations, and the ratio of (prepare + feedback) to N = 20.
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <map>
#include <string>
#include <vector>

#include "cli.hpp"
#include "liftmpc/closed_loop.hpp"
#include "liftmpc/ocp_solver.hpp"
#include "liftmpc/problems.hpp"
#include "machine.hpp"

using namespace liftmpc;
using liftmpc::bench::summarize;
using liftmpc::bench::Summary;

int liftmpc_bench_horizon(int argc, char** argv) {
  bool json = false;
  int reps = 3, threads = 1;
  std::vector<int> Ns = {10, 20, 40, 80, 160, 320};
  auto cli = liftmpc::bench::make_subcommand("horizon", "The cost of a longer horizon, per QP path (delta-robot closed loop)");
  cli.add_flag("--json", json, "print JSON instead of the table");
  cli.add_option("--reps", reps, "repetitions")->capture_default_str()->check(CLI::Range(1, 100000));
  cli.add_option("--threads", threads, "preparation threads")->capture_default_str()->check(CLI::Range(1, 1024));
  std::string qp = "both";
  cli.add_option("--qp", qp, "QP paths: dense, riccati or both")->capture_default_str()->check(CLI::IsMember({"dense", "riccati", "both"}));
  cli.add_option("--N", Ns, "horizons, comma-separated")->delimiter(',')->capture_default_str()->check(CLI::Range(1, 100000));
  if (const int rc = liftmpc::bench::parse_subcommand(cli, argc, argv); rc >= 0) return rc;
  struct Row {
    int N;
    QpSolverKind path;
    std::vector<double> prep, fb, total, qp_it, cpu, integ, qprep;
    int failures = 0;
  };
  std::vector<Row> rows;
  for (int N : Ns)
    for (QpSolverKind k : {QpSolverKind::DENSE, QpSolverKind::RICCATI})
      if (qp == "both" || (qp == "dense") == (k == QpSolverKind::DENSE)) rows.push_back({N, k, {}, {}, {}, {}, {}, {}, {}, 0});
  for (int rep = 0; rep < reps; ++rep) {
    for (Row& r : rows) {
      OcpDefinition def = problems::delta_robot(IntegratorScheme::SINGLE_NEWTON, 4, 1);
      def.N = r.N;
      ClosedLoopOptions opt;
      opt.exec.qp_solver = r.path;
      opt.exec.threads = threads;
      std::string err;
      const auto rec = run_delta_robot_closed_loop(def, opt, &err);
      if (rec.empty()) {
        std::fprintf(stderr, "horizon: N=%d %s: %s\n", r.N, to_string(r.path), err.c_str());
        return 1;
      }
      for (std::size_t i = 1; i < rec.size(); ++i) {
        const auto& s = rec[i].stats;
        if (rec[i].status != SolveStatus::SUCCESS) ++r.failures;
        r.prep.push_back(s.preparation_us);
        r.fb.push_back(s.feedback_us);
        r.total.push_back(s.total_us);
        r.qp_it.push_back(s.qp_iterations);
        r.cpu.push_back(rec[i].cpu_us);
        r.integ.push_back(s.integration_us);
        r.qprep.push_back(s.condensing_us);
      }
    }
  }
  std::map<int, double> best20;  // the faster path's total median at N = 20 (wall, and CPU time)
  for (const Row& r : rows)
    if (r.N == 20) {
      const double t = summarize(r.total).median, c = summarize(r.cpu).median;
      if (!best20.count(0) || t < best20[0]) best20[0] = t;
      if (!best20.count(1) || c < best20[1]) best20[1] = c;
    }
  const double ref = best20.count(0) ? best20[0] : 0;
  const double ref_cpu = best20.count(1) ? best20[1] : 0;
  if (json) {
    std::printf("{\"benchmark\": \"horizon\", \"machine\": \"%s\", \"threads\": %d, \"repetitions\": %d, \"rows\": [",
                bench::machine_description().c_str(), threads, reps);
  } else {
    std::printf("delta robot, single Newton S=4 Ns=1, closed loop 200 samples x %d repetitions, threads %d\n%s\n",
                reps, threads, bench::machine_description().c_str());
    std::printf("%5s %-8s %10s %10s %10s %10s %10s %8s %8s %6s %10s %8s %10s %10s\n", "N", "qp", "prep_med", "prep_p99", "fb_med",
                "fb_p99", "total_med", "qp_it", "xN20", "fail", "cpu_med", "cpuxN20", "integ_med", "qpprep_med");
  }
  bool first = true;
  for (const Row& r : rows) {
    const Summary p = summarize(r.prep), f = summarize(r.fb), t = summarize(r.total), q = summarize(r.qp_it);
    const double ratio = ref > 0 ? t.median / ref : 0;
    const Summary c = summarize(r.cpu), ig = summarize(r.integ), qpp = summarize(r.qprep);
    const double ratio_cpu = ref_cpu > 0 ? c.median / ref_cpu : 0;
    if (json) {
      std::printf("%s\n  {\"N\": %d, \"qp_solver\": \"%s\", \"preparation_median_us\": %.2f, \"preparation_p99_us\": %.2f, "
                  "\"feedback_median_us\": %.2f, \"feedback_p99_us\": %.2f, \"total_median_us\": %.2f, "
                  "\"qp_iterations_median\": %.1f, \"ratio_to_best_N20\": %.3f, \"samples\": %zu, \"failures\": %d, "
                  "\"cpu_median_us\": %.2f, \"cpu_ratio_to_best_N20\": %.3f, \"integration_median_us\": %.2f, "
                  "\"qp_preparation_median_us\": %.2f}",
                  first ? "" : ",", r.N, to_string(r.path), p.median, p.p99, f.median, f.p99, t.median, q.median, ratio,
                  t.samples, r.failures, c.median, ratio_cpu, ig.median, qpp.median);
    } else {
      std::printf("%5d %-8s %10.1f %10.1f %10.1f %10.1f %10.1f %8.1f %8.2f %6d %10.1f %8.2f %10.1f %10.1f\n", r.N,
                  to_string(r.path), p.median, p.p99, f.median, f.p99, t.median, q.median, ratio, r.failures, c.median,
                  ratio_cpu, ig.median, qpp.median);
    }
    first = false;
  }
  if (json) std::printf("\n]}\n");
  return 0;
}
