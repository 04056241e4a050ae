// liftmpc-bench integrators [--json] [--reps N] [--scheme NAME]
//
// Time per shooting interval of each integrator scheme on the delta robot
// (seed paper, Table 2 settings: S = 4, Ns = 1 and S = 3, Ns = 2, standard
// L = 5), at a realistic non-equilibrium point (moving robot, torques off the
// holding torque). Each repetition integrates 20 intervals (one RTI
// preparation's worth) with a small lifting step dw before each call, as in
// RTI; the table gives the median and minimum over repetitions, per interval,
// with the paper's Table 1 operation count and the GFLOP/s it implies. The
// model Jacobian alone (S Ns residual_jacobian calls) and the directional
// derivatives alone (S Ns residual_directional calls, 1 + nw directions) are
// timed for reference.
#include <time.h>

#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <string>
#include <vector>

#include "cli.hpp"
#include "liftmpc/integrator.hpp"
#include "liftmpc/models/delta_robot.hpp"
#include "liftmpc/registry.hpp"
#include "machine.hpp"

using namespace liftmpc;

namespace {
// CPU time of the calling thread: on a shared, loaded machine the wall-clock
// median includes time slices lost to other processes; this does not.
double thread_cpu_us() {
  timespec ts;
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
  return static_cast<double>(ts.tv_sec) * 1e6 + static_cast<double>(ts.tv_nsec) * 1e-3;
}
}  // namespace

int liftmpc_bench_integrators(int argc, char** argv) {
  bool json = false;
  int reps = 2000;
  std::string only;  // --scheme: run one scheme only (standard, exact, reuse, simplified, single)
  auto cli = liftmpc::bench::make_subcommand("integrators", "One integration step per scheme (delta robot)");
  cli.add_flag("--json", json, "print JSON instead of the table");
  cli.add_option("--reps", reps, "repetitions")->capture_default_str()->check(CLI::Range(1, 100000000));
  cli.add_option("--scheme", only, "run one scheme only (standard, exact, reuse, simplified, single); default: all");
  if (const int rc = liftmpc::bench::parse_subcommand(cli, argc, argv); rc >= 0) return rc;
  std::string err;
  auto model = create_model("delta_robot", {}, &err);
  if (!model) {
    std::fprintf(stderr, "%s\n", err.c_str());
    return 1;
  }
  const int nx = model->nx(), nu = model->nu(), N = 20;
  // Realistic point: simulate 0.3 s from a consistent rest state with torques
  // off the holding torque, so that the robot moves (|v| ~ 1).
  std::vector<double> x, u = {0.5, -0.2, 0.1};
  if (!delta_robot_consistent_state({0.05, 0.05, -0.55}, model->parameters(), x, nullptr, false,
                                    &err)) {
    std::fprintf(stderr, "%s\n", err.c_str());
    return 1;
  }
  x[12] += 0.35;
  x[13] -= 0.23;
  x[14] += 0.02;
  {
    IntegratorSettings s;
    s.scheme = IntegratorScheme::STANDARD;
    s.newton_iterations = 10;
    auto sim = Integrator::create(*model, s, 0.02, &err);
    auto mem = sim->make_memory();
    std::vector<double> phi(nx), d(nx * (nx + nu));
    for (int k = 0; k < 15; ++k) {
      sim->integrate(x.data(), u.data(), nullptr, mem, phi.data(), d.data());
      x = phi;
    }
  }
  const std::vector<double> dx(nx, 1e-7), du(nu, 1e-6);

  struct Row {
    std::string scheme;
    int S, Ns;
    double median_us, min_us, cpu_us, flops, gflops, rti20_us, model_us, dir_us;
  };
  std::vector<Row> rows;
  std::vector<IntegratorScheme> schemes;  // every scheme of the table (liftmpc/schemes.hpp)
  for (const auto& info : kIntegratorSchemes) schemes.push_back(info.value);
  for (auto [S, Ns] : {std::pair{4, 1}, std::pair{3, 2}}) {
    // Model Jacobians alone: S Ns evaluations per interval.
    double model_us = 0;
    {
      auto ws = model->make_workspace();
      std::vector<double> xd(nx, 0.01), z(3, 0.1), f(21), J(21 * model->n_jac_cols());
      std::vector<double> t;
      for (int r = 0; r < std::max(reps / 4, 50); ++r) {
        const double t0 = bench::now_us();
        for (int k = 0; k < N * S * Ns; ++k)
          model->residual_jacobian(xd.data(), x.data(), z.data(), u.data(),
                                   model->parameters().data(), f.data(), J.data(), *ws);
        t.push_back((bench::now_us() - t0) / N);
      }
      model_us = bench::summarize(t).median;
    }
    // Directional derivatives alone (the inexact schemes' eq. 12b): S Ns calls
    // of residual_directional with 1 + nw directions per interval.
    double dir_us = 0;
    {
      auto ws = model->make_workspace();
      const int nz = model->nz(), nd = 1 + nx + nu;
      std::vector<double> xd(nx, 0.01), z(nz, 0.1), f(model->nk()), df(model->nk() * nd);
      std::vector<double> sk(nx * nd, 0.3), sx(nx * nd, -0.2), sz(nz * nd, 0.1), su(nu * nd, 0.0);
      std::vector<double> t;
      for (int r = 0; r < std::max(reps / 4, 50); ++r) {
        const double t0 = bench::now_us();
        for (int k = 0; k < N * S * Ns; ++k)
          model->residual_directional(xd.data(), x.data(), z.data(), u.data(),
                                      model->parameters().data(), nd, sk.data(), sx.data(),
                                      sz.data(), su.data(), f.data(), df.data(), *ws);
        t.push_back((bench::now_us() - t0) / N);
      }
      dir_us = bench::summarize(t).median;
    }
    for (auto sc : schemes) {
      if (!only.empty() && only != to_string(sc)) continue;
      if (!scheme_info(sc)->supports(S)) continue;
      IntegratorSettings s;
      s.scheme = sc;
      s.stages = S;
      s.steps = Ns;
      s.newton_iterations = 5;
      auto in = Integrator::create(*model, s, 0.02, &err);
      if (!in) {
        std::fprintf(stderr, "%s\n", err.c_str());
        return 1;
      }
      std::vector<IntervalMemory> mems;
      for (int k = 0; k < N; ++k) mems.push_back(in->make_memory());
      std::vector<double> phi(nx), d(nx * (nx + nu));
      for (int k = 0; k < N; ++k)
        for (int it = 0; it < 5; ++it)
          in->integrate(x.data(), u.data(), nullptr, mems[k], phi.data(), d.data());
      std::vector<double> t, tc;
      t.reserve(reps);
      tc.reserve(reps);
      bool ok = true;
      for (int r = 0; r < reps; ++r) {
        const double t0 = bench::now_us(), c0 = thread_cpu_us();
        for (int k = 0; k < N; ++k) {
          in->lift(mems[k], dx.data(), du.data());
          ok &= in->integrate(x.data(), u.data(), nullptr, mems[k], phi.data(), d.data()).ok();
        }
        t.push_back((bench::now_us() - t0) / N);
        tc.push_back((thread_cpu_us() - c0) / N);
      }
      if (!ok) {
        std::fprintf(stderr, "integration failed for %s\n", to_string(sc));
        return 1;
      }
      const auto sm = bench::summarize(t);
      const double cpu = bench::summarize(tc).median;
      Row row{to_string(sc), S, Ns, sm.median, sm.min, cpu, in->table1_flops(),
              in->table1_flops() / (sm.median * 1e3), sm.median * N, model_us, dir_us};
      rows.push_back(row);
    }
  }
  const std::string machine = bench::machine_description();
  if (json) {
    std::printf("{\n  \"benchmark\": \"integrators\",\n  \"model\": \"delta_robot\",\n");
    std::printf("  \"machine\": \"%s\",\n  \"repetitions\": %d,\n  \"intervals\": %d,\n  \"rows\": [\n",
                machine.c_str(), reps, N);
    for (std::size_t i = 0; i < rows.size(); ++i) {
      const auto& r = rows[i];
      std::printf("    {\"scheme\": \"%s\", \"S\": %d, \"Ns\": %d, \"median_us\": %.3f, "
                  "\"min_us\": %.3f, \"cpu_median_us\": %.3f, \"table1_flops\": %.0f, \"gflops\": %.3f, "
                  "\"per_20_intervals_us\": %.1f, \"model_jacobians_us\": %.3f, "
                  "\"model_directional_us\": %.3f}%s\n",
                  r.scheme.c_str(), r.S, r.Ns, r.median_us, r.min_us, r.cpu_us, r.flops, r.gflops,
                  r.rti20_us, r.model_us, r.dir_us, i + 1 < rows.size() ? "," : "");
    }
    std::printf("  ]\n}\n");
    return 0;
  }
  std::printf("Integrators on the delta robot (nx=18, nz=3, nu=3), Ts = 0.02, %d reps x %d intervals\n",
              reps, N);
  std::printf("machine: %s\n\n", machine.c_str());
  std::printf("| S, Ns | scheme | median us/interval | min us | CPU median us | x20 intervals us | Table 1 flops | GFLOP/s (Table 1 / median) | model Jacobians us | model directional us |\n");
  std::printf("| --- | --- | --- | --- | --- | --- | --- | --- | --- | --- |\n");
  for (const auto& r : rows)
    std::printf("| %d, %d | %-10s | %8.2f | %8.2f | %8.2f | %8.1f | %10.0f | %6.2f | %6.2f | %6.2f |\n",
                r.S, r.Ns, r.scheme.c_str(), r.median_us, r.min_us, r.cpu_us, r.rti20_us, r.flops,
                r.gflops, r.model_us, r.dir_us);
  return 0;
}
