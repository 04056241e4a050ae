// requires: liftmpc_solver
// liftmpc-bench table2 [--json FILE|-] [--reps R] [--only SCHEME:S:NS] [--qp auto|dense|riccati] [--threads T]
// The seed paper's Table 2 on this machine: the delta-robot closed loop of
// the benchmark (200 samples) for every scheme, S = 4 / N_s = 1 and
// S = 3 / N_s = 2, repetitions interleaved; medians per RTI step.
#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <string>
#include <vector>

#include "cli.hpp"
#include "liftmpc/closed_loop.hpp"
#include "liftmpc/problems.hpp"
#include "machine.hpp"

using namespace liftmpc;
using liftmpc::bench::summarize;

namespace {

struct Row {
  int S, Ns;
  IntegratorScheme scheme;
  double paper_int_ms, paper_rti_ms;  // seed paper Table 2 (i7-3720QM, ACADO); < 0: n/a
  double acado_median_us;             // ACADO side by side on a 2-vCPU EPYC VM (benchmark spec, issue 11)
  double goal_us;                     // issue 11: <= 0.4x ACADO (single S=4: 250 us)
  std::vector<double> integration, condensing, qp, feedback, preparation, rti, cpu;
  int active = 0;
  double end_err_mm[4] = {0, 0, 0, 0};
};

}  // namespace

int liftmpc_bench_table2(int argc, char** argv) {
  std::string json_path;
  int reps = 5;
  std::string only;  // e.g. "single:4:1": one row (profiling)
  auto cli = liftmpc::bench::make_subcommand("table2", "The seed paper's Table 2: delta-robot closed loop per scheme");
  auto* json_opt = liftmpc::bench::add_json_option(cli, json_path);
  cli.add_option("--reps", reps, "repetitions (interleaved)")->capture_default_str()->check(CLI::Range(1, 100000));
  std::string qp_path_option = "auto";
  cli.add_option("--qp", qp_path_option, "QP path: auto (the solver's choice by N), dense or riccati")
      ->capture_default_str()
      ->check(CLI::IsMember({"auto", "dense", "riccati"}));
  int threads = 1;
  cli.add_option("--threads", threads, "preparation threads of the solver (ExecutionOptions::threads; 1 = serial)")
      ->capture_default_str()
      ->check(CLI::Range(1, 256));
  cli.add_option("--only", only, "one row only, SCHEME:S:NS (e.g. single:4:1; profiling); default: empty, all rows");
  if (const int rc = liftmpc::bench::parse_subcommand(cli, argc, argv); rc >= 0) return rc;
  liftmpc::bench::finish_json_option(json_opt, json_path);
  using S = IntegratorScheme;
  // Published figures: the seed paper's Table 2 and ACADO's medians from the benchmark spec.
  // ACADO: medians of the side-by-side run (HEAD, FULL_CONDENSING_N2 + qpOASES, -O3 -march=native,
  // interleaved with liftmpc, 33 rounds; reuse: ACADO's 2015 code, earlier run). Goals: issue 11.
  std::vector<Row> rows = {
      {4, 1, S::STANDARD, 12.84, 13.41, 3997, 0.4 * 3997, {}, {}, {}, {}, {}, {}, {}},
      {4, 1, S::EXACT_LIFTED, 5.92, 6.52, 2055, 0.4 * 2055, {}, {}, {}, {}, {}, {}, {}},
      {4, 1, S::SIMPLIFIED_NEWTON, 3.05, 3.66, 1065, 0.4 * 1065, {}, {}, {}, {}, {}, {}, {}},
      {4, 1, S::SINGLE_NEWTON, 1.71, 2.31, 816, 250, {}, {}, {}, {}, {}, {}, {}},
      {3, 2, S::STANDARD, 11.30, 11.90, 3398, 0.4 * 3398, {}, {}, {}, {}, {}, {}, {}},
      {3, 2, S::EXACT_LIFTED, 5.96, 6.55, 2177, 0.4 * 2177, {}, {}, {}, {}, {}, {}, {}},
      {3, 2, S::INEXACT_REUSE, 5.07, 5.67, 3066, 0.4 * 3066, {}, {}, {}, {}, {}, {}, {}},
      {3, 2, S::SIMPLIFIED_NEWTON, 3.14, 3.77, 1278, 0.4 * 1278, {}, {}, {}, {}, {}, {}, {}},
      {3, 2, S::SINGLE_NEWTON, 2.54, 3.15, 1125, 0.4 * 1125, {}, {}, {}, {}, {}, {}, {}},
  };
  if (!only.empty()) {
    std::vector<Row> kept;
    for (const Row& r : rows) {
      std::string lower = to_string(r.scheme);
      for (char& c : lower) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
      const std::string key = std::string(lower) + ":" + std::to_string(r.S) + ":" + std::to_string(r.Ns);
      if (key == only) kept.push_back(r);
    }
    if (kept.empty()) {
      std::fprintf(stderr, "table2: --only %s matches no row (SCHEME:S:NS, e.g. single_newton:4:1)\n", only.c_str());
      return 2;
    }
    rows = kept;
  }
  ClosedLoopOptions opt;
  opt.exec.threads = threads;
  opt.exec.qp_solver = qp_path_option == "dense" ? QpSolverKind::DENSE : (qp_path_option == "riccati" ? QpSolverKind::RICCATI : QpSolverKind::AUTO);
  for (int rep = 0; rep < reps; ++rep) {
    for (Row& r : rows) {
      const OcpDefinition def = problems::delta_robot(r.scheme, r.S, r.Ns);
      std::string err;
      const auto rec = run_delta_robot_closed_loop(def, opt, &err);
      if (rec.size() != 200) {
        std::fprintf(stderr, "table2: %s S=%d Ns=%d failed: %s\n", to_string(r.scheme), r.S, r.Ns, err.c_str());
        return 1;
      }
      for (std::size_t i = 0; i < rec.size(); ++i) {
        const auto& s = rec[i].stats;
        if (i == 0) continue;  // the first preparation is the set-up's
        r.integration.push_back(s.integration_us);
        r.condensing.push_back(s.condensing_us);
        r.qp.push_back(s.qp_us);
        r.feedback.push_back(s.feedback_us);
        r.preparation.push_back(s.preparation_us);
        r.rti.push_back(s.total_us);
        r.cpu.push_back(rec[i].cpu_us);
      }
      if (rep == 0) {
        for (const auto& x : rec) {
          bool on = false;
          for (int j = 0; j < 3; ++j) on = on || std::abs(x.x[12 + j]) > 0.5 - 1e-6;
          r.active += on;
        }
        for (int t = 0; t < 4; ++t) {
          const auto& x = rec[50 * t + 49];
          double e = 0;
          for (int j = 0; j < 3; ++j) e = std::max(e, std::abs(x.x[3 + j] - x.p_ref[j]));
          r.end_err_mm[t] = 1e3 * e;
        }
      }
    }
  }
  const std::string machine = bench::machine_description();
  std::printf("Table 2 (delta robot, N = 20, Ts = 0.02, 200-sample closed loop x %d reps, %d preparation thread(s)) on %s\n",
              reps, threads, machine.c_str());
  std::printf("medians in us; paper: ms on i7-3720QM (ACADO 2015); ACADO: side-by-side median us, 2-vCPU EPYC VM;\n"
              "ratio = rti / ACADO, goal = issue 11 (<= 0.4x ACADO; single S=4 <= 250 us)\n\n");
  std::printf("%-4s %-11s %9s %9s %9s %9s %9s %9s %9s %9s | %8s %8s %6s %6s %6s | %7s %7s | %6s %s\n", "S,Ns", "scheme",
              "integr", "condense", "prep", "qp", "feedback", "rti", "rti_p99", "rti_min", "rti_max", "ACADO", "ratio",
              "goal", "met", "speedup", "paper", "active", "end err mm                 | cpu med / min");
  for (const Row& r : rows) {
    const auto it = summarize(r.integration), cd = summarize(r.condensing), pr = summarize(r.preparation),
               qp = summarize(r.qp), fb = summarize(r.feedback), rt = summarize(r.rti);
    double std_int = 0, paper_std = 0;
    for (const Row& o : rows)
      if (o.S == r.S && o.scheme == S::STANDARD) {
        std_int = summarize(o.integration).median;
        paper_std = o.paper_int_ms;
      }
    std::printf("%d,%d  %-11s %9.1f %9.1f %9.1f %9.1f %9.1f %9.1f %9.1f %9.1f | %8.1f %8.0f %6.2f %6.0f %6s | %7.2f %7.2f | %6d %.3f %.3f %.3f %.3f | %7.1f / %7.1f\n",
                r.S, r.Ns, to_string(r.scheme), it.median, cd.median, pr.median, qp.median, fb.median, rt.median,
                rt.p99, rt.min, rt.max, r.acado_median_us, rt.median / r.acado_median_us, r.goal_us,
                rt.median <= r.goal_us ? "yes" : "no", std_int / it.median, paper_std / r.paper_int_ms, r.active,
                r.end_err_mm[0], r.end_err_mm[1], r.end_err_mm[2], r.end_err_mm[3], summarize(r.cpu).median,
                summarize(r.cpu).min);
  }
  std::printf("\ncpu = the controller thread's CPU time per RTI step (prepare + feedback with the estimate's checks;\n"
              "preemption left out: the figure to compare on a loaded machine)\n");
  if (!json_path.empty()) {
    std::string js = "{\"machine\": \"" + machine + "\", \"reps\": " + std::to_string(reps) + ", \"threads\": " + std::to_string(threads) + ", \"rows\": [";
    for (std::size_t i = 0; i < rows.size(); ++i) {
      const Row& r = rows[i];
      const auto it = summarize(r.integration), qp = summarize(r.qp), rt = summarize(r.rti),
                 fb = summarize(r.feedback), pr = summarize(r.preparation), cd = summarize(r.condensing);
      char buf[1024];
      std::snprintf(buf, sizeof buf,
                    "%s\n  {\"S\": %d, \"Ns\": %d, \"scheme\": \"%s\", \"integration_us\": %.2f, \"condensing_us\": %.2f, "
                    "\"qp_us\": %.2f, \"feedback_us\": %.2f, \"preparation_us\": %.2f, \"rti_us\": %.2f, "
                    "\"samples\": %zu, \"min_us\": %.2f, \"max_us\": %.2f, \"p99_us\": %.2f, \"acado_us\": %.0f, "
                    "\"ratio\": %.3f, \"goal_us\": %.1f, \"torque_bound_active\": %d, \"cpu_median_us\": %.2f, \"cpu_min_us\": %.2f}",
                    i ? "," : "", r.S, r.Ns, to_string(r.scheme), it.median, cd.median, qp.median, fb.median,
                    pr.median, rt.median, rt.samples, rt.min, rt.max, rt.p99, r.acado_median_us,
                    rt.median / r.acado_median_us, r.goal_us, r.active, summarize(r.cpu).median, summarize(r.cpu).min);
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
  return 0;
}
