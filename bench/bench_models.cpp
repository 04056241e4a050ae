// liftmpc-bench models [--reps R] [--json] [--interpreter]
//
// Model evaluation cost, expression form (compiled at run time from a ModelDefinition,
// models/include/liftmpc/expression/) against the compiled functor (ceres::Jet forward
// mode): residual, residual_jacobian, residual_directional (1 + nx + nu dense directions,
// the integrators' eq. 12b shape), outputs_jacobian, for the delta robot and the chain
// nm = 4; one integrate() call (S = 4, Ns = 1) of every scheme with either model; and the
// Table 2 closed loop (delta robot, single Newton, S = 4, 200 samples) with the model carried
// in the definition against the compiled one: RTI step medians, end errors, active bounds.
// Times are thread CPU time per call: median and p99 over R samples of a batch of calls,
// the two forms interleaved. --interpreter: the expression models of the per-call and
// integrate rows run their tapes in the interpreter instead of their machine code
// (ExpressionLimits::native_code = false; the table2 rows compile the carried model as the
// service does, with machine code).
#include <time.h>

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <functional>
#include <random>
#include <string>
#include <vector>

#include "cli.hpp"
#include "liftmpc/expression/expression_model.hpp"
#include "liftmpc/expression/reference_models.hpp"
#include "liftmpc/closed_loop.hpp"
#include "liftmpc/integrator.hpp"
#include "liftmpc/problems.hpp"
#include "liftmpc/models/delta_robot.hpp"
#include "liftmpc/registry.hpp"
#include "machine.hpp"

using namespace liftmpc;
using liftmpc::bench::summarize;

namespace {

double thread_cpu_us() {
  timespec ts;
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
  return static_cast<double>(ts.tv_sec) * 1e6 + static_cast<double>(ts.tv_nsec) * 1e-3;
}

struct Timing {
  std::string model, what;
  bench::Summary compiled, expression;
};

// Median / p99 of per-call times of f() (batch calls per sample), a and b interleaved.
void time_pair(const std::function<void()>& a, const std::function<void()>& b, int reps, int batch,
               bench::Summary& sa, bench::Summary& sb) {
  std::vector<double> ta, tb;
  for (int i = 0; i < batch; ++i) a(), b();  // warm up
  for (int r = 0; r < reps; ++r) {
    double t0 = thread_cpu_us();
    for (int i = 0; i < batch; ++i) a();
    ta.push_back((thread_cpu_us() - t0) / batch);
    t0 = thread_cpu_us();
    for (int i = 0; i < batch; ++i) b();
    tb.push_back((thread_cpu_us() - t0) / batch);
  }
  sa = summarize(ta);
  sb = summarize(tb);
}

struct Setup {
  std::string name;
  std::unique_ptr<Model> compiled, expression;
  std::vector<double> x, u;
};

}  // namespace

int liftmpc_bench_models(int argc, char** argv) {
  int reps = 200;
  bool json = false, interpreter = false;
  auto cli = liftmpc::bench::make_subcommand("models", "Expression vs compiled models");
  cli.add_option("--reps", reps, "repetitions")->capture_default_str()->check(CLI::Range(5, 100000000));
  cli.add_flag("--json", json, "print JSON instead of the table");
  cli.add_flag("--interpreter", interpreter,
               "per-call and integrate rows: the expression tapes interpreted, not as machine code");
  if (const int rc = liftmpc::bench::parse_subcommand(cli, argc, argv); rc >= 0) return rc;
  std::string err;
  ExpressionLimits limits;
  limits.native_code = !interpreter;
  std::vector<Setup> setups;
  {
    Setup s;
    s.name = "delta_robot";
    s.compiled = create_model("delta_robot", {}, &err);
    s.expression = ExpressionModel::create(delta_robot_definition(), {}, &err, limits);
    if (!s.compiled || !s.expression) {
      std::fprintf(stderr, "models: %s\n", err.c_str());
      return 1;
    }
    delta_robot_consistent_state({0.05, 0.05, -0.55}, s.compiled->parameters(), s.x, nullptr, false, &err);
    s.x[12] += 0.05;
    s.u = {0.5, -0.2, 0.1};
    setups.push_back(std::move(s));
  }
  {
    Setup s;
    s.name = "chain_nm4";
    s.compiled = create_model("chain", {4, 0.03, 1.0, 0.033, 9.81}, &err);
    s.expression = ExpressionModel::create(chain_definition(4), {}, &err, limits);
    if (!s.compiled || !s.expression) {
      std::fprintf(stderr, "models: %s\n", err.c_str());
      return 1;
    }
    s.x.assign(18, 0.0);
    for (int i = 0; i < 3; ++i) s.x[6 * i] = 0.25 * (i + 1), s.x[6 * i + 2] = -0.05 * (i + 1);
    s.u = {0.1, -0.2, 0.3};
    setups.push_back(std::move(s));
  }
  std::vector<Timing> rows;
  for (Setup& s : setups) {
    Model& C = *s.compiled;
    Model& E = *s.expression;
    const int nx = C.nx(), nz = C.nz(), nu = C.nu(), nk = C.nk(), nc = C.n_jac_cols(), ny = C.ny();
    const int ndir = 1 + nx + nu;
    std::mt19937 rng(3);
    std::uniform_real_distribution<double> U(-1, 1);
    std::vector<double> xd(nx), z(nz), f(nk), J(nk * nc), df(nk * ndir), y(ny + 1), H((ny + 1) * (nx + nu));
    std::vector<double> sxd(nx * ndir), sx(nx * ndir), sz(nz * ndir), su(nu * ndir);
    for (auto* v : {&xd, &z, &sxd, &sx, &sz, &su})
      for (double& a : *v) a = U(rng);
    auto wc = C.make_workspace(), we = E.make_workspace();
    const double* pc = C.parameters().data();
    const double* pe = E.parameters().data();
    const int batch = 200;
    auto add = [&](const char* what, const std::function<void(Model&, ModelWorkspace&, const double*)>& fn) {
      Timing t{s.name, what, {}, {}};
      time_pair([&] { fn(C, *wc, pc); }, [&] { fn(E, *we, pe); }, reps, batch, t.compiled, t.expression);
      rows.push_back(t);
    };
    add("residual", [&](Model& m, ModelWorkspace&, const double* p) {
      m.residual(xd.data(), s.x.data(), z.data(), s.u.data(), p, f.data());
    });
    add("jacobian", [&](Model& m, ModelWorkspace& w, const double* p) {
      m.residual_jacobian(xd.data(), s.x.data(), z.data(), s.u.data(), p, f.data(), J.data(), w);
    });
    // A new point on every call (two alternating der(x)): the expression model reuses its
    // Jacobian's pass at an unchanged point, which a benchmark at one point would measure.
    const std::vector<double> xd2 = [&] {
      auto v = xd;
      v[0] += 0.125;
      return v;
    }();
    unsigned flip = 0;
    add(("directional x" + std::to_string(ndir)).c_str(), [&](Model& m, ModelWorkspace& w, const double* p) {
      const double* xdp = (++flip & 1u) ? xd2.data() : xd.data();
      m.residual_directional(xdp, s.x.data(), z.data(), s.u.data(), p, ndir, sxd.data(), sx.data(),
                             nz ? sz.data() : nullptr, su.data(), f.data(), df.data(), w);
    });
    if (ny > 0)
      add("outputs_jacobian", [&](Model& m, ModelWorkspace& w, const double* p) {
        m.outputs_jacobian(s.x.data(), s.u.data(), p, y.data(), H.data(), w);
      });
    // One integrate() call per scheme, S = 4, Ns = 1, lifting between calls as in RTI.
    const IntegratorScheme schemes[] = {IntegratorScheme::STANDARD, IntegratorScheme::EXACT_LIFTED,
                                        IntegratorScheme::INEXACT_REUSE, IntegratorScheme::SIMPLIFIED_NEWTON,
                                        IntegratorScheme::SINGLE_NEWTON};
    for (auto sc : schemes) {
      IntegratorSettings st;
      st.scheme = sc;
      st.stages = 4;
      st.steps = 1;
      const double Ts = s.name == "delta_robot" ? 0.02 : 0.25 / 4;
      auto ic = Integrator::create(C, st, Ts, &err);
      auto ie = Integrator::create(E, st, Ts, &err);
      if (!ic || !ie) {
        std::fprintf(stderr, "models: %s\n", err.c_str());
        return 1;
      }
      auto mc = ic->make_memory(), me = ie->make_memory();
      std::vector<double> phi(nx), dphi(nx * (nx + nu)), dx(nx, 1e-6), du(nu, -1e-6);
      auto run = [&](Integrator& in, IntervalMemory& mem, const double* p) {
        in.integrate(s.x.data(), s.u.data(), p, mem, phi.data(), dphi.data());
        in.lift(mem, dx.data(), du.data());
      };
      Timing t{s.name, std::string("integrate ") + to_string(sc), {}, {}};
      time_pair([&] { run(*ic, mc, pc); }, [&] { run(*ie, me, pe); }, std::max(5, reps / 4), 20, t.compiled,
                t.expression);
      rows.push_back(t);
    }
  }
  // Table 2, single Newton S = 4: the whole RTI loop, carried model vs compiled model.
  struct Loop {
    std::vector<double> rti, integration;
    int active = 0;
    double end_err_mm[4] = {0, 0, 0, 0};
  } loops[2];
  const int loop_reps = std::max(1, reps / 60);
  for (int rep = 0; rep < loop_reps; ++rep) {
    for (int which = 0; which < 2; ++which) {
      OcpDefinition def = problems::delta_robot(IntegratorScheme::SINGLE_NEWTON, 4, 1);
      if (which == 1) {
        def.model = "";
        def.model_definition = delta_robot_definition();
      }
      const auto rec = run_delta_robot_closed_loop(def, ClosedLoopOptions{}, &err);
      if (rec.size() != 200) {
        std::fprintf(stderr, "models: closed loop (%s) failed: %s\n", which ? "expression" : "compiled", err.c_str());
        return 1;
      }
      Loop& L = loops[which];
      for (std::size_t i = 1; i < rec.size(); ++i) {
        L.rti.push_back(rec[i].stats.total_us);
        L.integration.push_back(rec[i].stats.integration_us);
      }
      if (rep == 0) {
        for (const auto& x : rec) {
          bool on = false;
          for (int j = 0; j < 3; ++j) on = on || std::abs(x.x[12 + j]) > 0.5 - 1e-6;
          L.active += on;
        }
        for (int t = 0; t < 4; ++t) {
          const auto& x = rec[50 * t + 49];
          double e = 0;
          for (int j = 0; j < 3; ++j) e = std::max(e, std::abs(x.x[3 + j] - x.p_ref[j]));
          L.end_err_mm[t] = 1e3 * e;
        }
      }
    }
  }
  const auto rc = summarize(loops[0].rti), re = summarize(loops[1].rti);
  const auto ic = summarize(loops[0].integration), ie = summarize(loops[1].integration);
  rows.push_back({"delta_robot", "table2 single S=4 rti", rc, re});
  rows.push_back({"delta_robot", "table2 single S=4 integr", ic, ie});
  const std::string machine = bench::machine_description();
  if (json) {
    std::printf("{\"machine\": \"%s\", \"reps\": %d, \"interpreter\": %s, \"rows\": [", machine.c_str(), reps,
                interpreter ? "true" : "false");
    for (std::size_t i = 0; i < rows.size(); ++i) {
      const auto& r = rows[i];
      std::printf("%s\n  {\"model\": \"%s\", \"what\": \"%s\", \"compiled_us\": %.4f, \"expression_us\": %.4f, "
                  "\"compiled_p99_us\": %.4f, \"expression_p99_us\": %.4f, \"ratio\": %.3f}",
                  i ? "," : "", r.model.c_str(), r.what.c_str(), r.compiled.median, r.expression.median,
                  r.compiled.p99, r.expression.p99, r.expression.median / r.compiled.median);
    }
    std::printf("\n]}\n");
    return 0;
  }
  std::printf("Model evaluation, expression (%s) vs compiled (thread CPU time per call, %d samples) on %s\n\n",
              interpreter ? "tapes interpreted; table2: machine code" : "tapes as machine code", reps,
              machine.c_str());
  std::printf("%-12s %-26s %12s %12s %12s %12s %8s\n", "model", "call", "compiled us", "p99", "expr us", "p99",
              "ratio");
  for (const auto& r : rows)
    std::printf("%-12s %-26s %12.3f %12.3f %12.3f %12.3f %8.2f\n", r.model.c_str(), r.what.c_str(),
                r.compiled.median, r.compiled.p99, r.expression.median, r.expression.p99,
                r.expression.median / r.compiled.median);
  std::printf("\nclosed loop (200 samples x %d): torque-bound active samples compiled %d, expression %d; "
              "end errors [mm] compiled", loop_reps, loops[0].active, loops[1].active);
  for (double e : loops[0].end_err_mm) std::printf(" %.6f", e);
  std::printf(", expression");
  for (double e : loops[1].end_err_mm) std::printf(" %.6f", e);
  std::printf("\n");
  return 0;
}
