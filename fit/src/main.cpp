// liftmpc-fit: offline parameter estimation and Gauss-Newton cost verification.
// Usage: liftmpc-fit --help, liftmpc-fit SUBCOMMAND --help (and docs/fit.md).
// Exit status: 0 success, 1 a fit did not converge / a check failed, 2 bad input.
#include <CLI/CLI.hpp>

#include <array>
#include <cstdio>
#include <fstream>
#include <iostream>
#include <sstream>
#include <string>
#include <vector>

#include "liftmpc/fit/build_info.hpp"
#include "liftmpc/fit/data.hpp"
#include "liftmpc/fit/identify.hpp"
#include "liftmpc/fit/model_fit.hpp"
#include "liftmpc/json.hpp"
#include "liftmpc/version.hpp"
#ifdef LIFTMPC_FIT_HAVE_VERIFY
#include "liftmpc/fit/verify.hpp"
#include "liftmpc/problems.hpp"
#endif

namespace {

int fail(const std::string& cmd, const std::string& err, int code = 2) {
  std::cerr << "liftmpc-fit " << cmd << ": " << err << "\n";
  return code;
}

bool write_file(const std::string& path, const std::string& text, std::string* err) {
  std::ofstream f(path, std::ios::binary);
  if (!f || !(f << text)) {
    *err = path + ": cannot write file";
    return false;
  }
  return true;
}

bool read_parameters(const std::string& path, liftmpc::fit::ParameterSet* ps, std::string* err) {
  std::string text;
  return liftmpc::read_text_file(path, &text, err) &&
         liftmpc::fit::parse_parameter_json(text, path, ps, err);
}

// ------------------------------------------------------------------ simulate
struct SimulateArgs {
  std::string params, out;
  liftmpc::fit::SimulateOptions o;
};

void add_simulate(CLI::App& app, SimulateArgs& a) {
  auto* s = app.add_subcommand("simulate",
                               "A recorded delta-robot experiment (PD control of a multisine angle "
                               "reference), Gaussian noise on the recorded theta and p.");
  s->add_option("--params", a.params, "true parameters (JSON, see docs/fit.md)")->required();
  s->add_option("--out", a.out, "output CSV")->required();
  s->add_option("--noise", a.o.noise, "measurement noise sigma [rad, m]")->capture_default_str();
  s->add_option("--seed", a.o.seed, "random seed (noise, reference phases)")->capture_default_str();
  s->add_option("--duration", a.o.duration, "experiment length [s]")->capture_default_str();
  s->add_option("--Ts", a.o.Ts, "sample time [s]")->capture_default_str();
}

int run_simulate(SimulateArgs& a) {
  std::string err;
  liftmpc::fit::ParameterSet ps;
  if (!read_parameters(a.params, &ps, &err)) return fail("simulate", err);
  liftmpc::fit::Experiment e;
  if (!liftmpc::fit::simulate_experiment(ps.values, a.o, &e, &err)) return fail("simulate", err);
  std::ostringstream c1, c2;
  c1.precision(17);
  c1 << "liftmpc-fit simulate: model delta_robot, parameters";
  for (double v : ps.values) c1 << " " << v;
  c2 << "noise " << a.o.noise << ", seed " << a.o.seed << ", Ts " << a.o.Ts << ", duration " << a.o.duration;
  if (!write_file(a.out, liftmpc::fit::format_experiment_csv(e, {c1.str(), c2.str()}), &err))
    return fail("simulate", err);
  std::cout << "wrote " << e.samples() << " samples to " << a.out << "\n";
  return 0;
}

// ------------------------------------------------------------------ identify
struct IdentifyArgs {
  std::string data, out, init, ocp;
  bool full_report = false;
  bool estimate_given = false, weight_given = false;
  liftmpc::fit::IdentifyOptions o;
};

void add_identify(CLI::App& app, IdentifyArgs& a) {
  auto* s = app.add_subcommand("identify",
                               "Output-error fit over multiple-shooting segments; FIT.json has "
                               "\"model_parameters\".");
  s->add_option("--data", a.data, "recorded experiment (CSV, see docs/fit.md)")->required();
  s->add_option("--out", a.out, "output FIT.json")->required();
  s->add_option("--estimate", a.o.estimate, "parameters to estimate (comma-separated)")
      ->delimiter(',')
      ->capture_default_str();
  auto* init = s->add_option("--init", a.init,
                             "delta robot: initial guess / fixed values (parameter JSON); default: the model's defaults");
  s->add_option("--ocp", a.ocp,
                "any model: the OCP definition (JSON) whose model is fitted; its model_parameters are the initial "
                "guess and fixed values, its x_init starts unmeasured states; the CSV columns are the model's "
                "names (docs/fit.md, 'Any model'); default: none (the delta robot's experiment format)")
      ->excludes(init);
  s->add_option("--segment", a.o.segment_samples, "samples per multiple-shooting segment")->capture_default_str();
  s->add_option("--stages", a.o.stages, "Gauss-Legendre stages of the fit's integrator")->capture_default_str();
  s->add_option("--steps", a.o.steps, "integration steps per sample interval")->capture_default_str();
  s->add_option("--sigma", a.o.sigma, "known noise sigma; 0 = estimate it from the residuals")
      ->capture_default_str();
  s->add_option("--continuity-weight", a.o.continuity_weight, "segment continuity penalty weight")
      ->capture_default_str();
  s->add_option("--max-iterations", a.o.max_iterations, "Ceres iterations")->capture_default_str();
  s->add_flag("--full-report", a.full_report, "print Ceres' full report");
  s->callback([s, &a] {
    a.estimate_given = s->get_option("--estimate")->count() > 0;
    a.weight_given = s->get_option("--continuity-weight")->count() > 0;
  });
}

void print_fit(const liftmpc::fit::IdentifyResult& r, bool full_report) {
  std::cout << (full_report ? r.full_report : r.brief_report) << "\n";
  std::printf("samples %d, segments %d, unknowns %d, residuals %d, %.2f s\n", r.samples, r.segments, r.unknowns,
              r.residuals, r.seconds);
  std::printf("sigma_hat %.4g, max continuity defect %.3g\n", r.sigma_hat, r.max_continuity_defect);
  std::printf("%-8s %14s %14s %14s\n", "name", "value", "std", "initial");
  for (std::size_t i = 0; i < r.names.size(); ++i)
    std::printf("%-8s %14.8g %14.4g %14.8g\n", r.names[i].c_str(), r.value[i], r.stddev[i], r.initial[i]);
}

// identify --ocp: any model with an expression form (model_fit.hpp).
int run_identify_model(IdentifyArgs& a) {
  std::string err, text;
  if (!liftmpc::fit::read_text_file(a.ocp, &text, &err)) return fail("identify", err);
  liftmpc::OcpDefinition def;
  if (!liftmpc::from_json(text, def, &err)) return fail("identify", a.ocp + ": " + err);
  auto model = liftmpc::fit::expression_model_of(def, &err);
  if (!model) return fail("identify", a.ocp + ": " + err);
  if (!liftmpc::fit::read_text_file(a.data, &text, &err)) return fail("identify", err);
  liftmpc::fit::NamedTable table;
  if (!liftmpc::fit::parse_named_csv(text, a.data, 10, &table, &err)) return fail("identify", err);
  liftmpc::fit::ModelExperiment e;
  if (!liftmpc::fit::model_experiment(table, model->info(), a.data, &e, &err)) return fail("identify", err);
  liftmpc::fit::ModelFitOptions o;
  if (a.estimate_given) o.estimate = a.o.estimate;
  o.segment_samples = a.o.segment_samples;
  o.stages = a.o.stages;
  o.steps = a.o.steps;
  o.sigma = a.o.sigma;
  if (a.weight_given) o.continuity_weight = a.o.continuity_weight;  // else the any-model default (1e2)
  o.max_iterations = a.o.max_iterations;
  std::vector<double> x_guess = def.x_init;
  if (x_guess.empty()) x_guess.assign(static_cast<std::size_t>(model->nx()), 0.0);
  liftmpc::fit::IdentifyResult r;
  if (!liftmpc::fit::identify_model(*model, x_guess, e, o, &r, &err)) return fail("identify", err, 1);
  print_fit(r, a.full_report);
  if (!write_file(a.out, liftmpc::fit::fit_result_json(r), &err)) return fail("identify", err);
  std::cout << "wrote " << a.out << "\n";
  return r.converged ? 0 : 1;
}

int run_identify(IdentifyArgs& a) {
  if (!a.ocp.empty()) return run_identify_model(a);
  std::string err;
  if (!a.init.empty()) {
    liftmpc::fit::ParameterSet ps;
    if (!read_parameters(a.init, &ps, &err)) return fail("identify", err);
    a.o.initial = ps.values;
  }
  liftmpc::fit::Experiment e;
  if (!liftmpc::fit::load_experiment_csv(a.data, 10, &e, &err)) return fail("identify", err);
  liftmpc::fit::IdentifyResult r;
  if (!liftmpc::fit::identify(e, a.o, &r, &err)) return fail("identify", err, 1);
  print_fit(r, a.full_report);
  if (!write_file(a.out, liftmpc::fit::fit_result_json(r), &err)) return fail("identify", err);
  std::cout << "wrote " << a.out << "\n";
  return r.converged ? 0 : 1;
}

// ------------------------------------------------------------------ verify
#ifdef LIFTMPC_FIT_HAVE_VERIFY
struct VerifyArgs {
  std::string ocp, problem, write_ocp;
  std::vector<double> target, x0;
  liftmpc::fit::VerifyOptions o;
};

void add_verify(CLI::App& app, VerifyArgs& a) {
  auto* s = app.add_subcommand(
      "verify",
      "Checks the solver's least-squares cost, Jacobians and Gauss-Newton blocks against Ceres, then "
      "solves the OCP with Ceres and compares it with the solver's SQP solution. Exit status 0: all "
      "checks passed, 1: a check failed, 2: bad input.");
  auto* ocp = s->add_option("--ocp", a.ocp, "OCP definition file (liftmpc JSON); default: none (give --ocp or --problem)");
  auto* pb = s->add_option("--problem", a.problem, "a built-in OCP; default: none (give --ocp or --problem)")
                 ->check(CLI::IsMember({"delta_robot", "chain3", "chain4", "chain5"}));
  ocp->excludes(pb);
  s->add_option("--target", a.target, "delta_robot target x,y,z [m] (default 0.005,0.005,-0.565)")
      ->delimiter(',')
      ->expected(3);
  s->add_option("--x0", a.x0, "initial state a,b,... (default: the definition's x_init)")->delimiter(',');
  s->add_option("--check-iterations", a.o.check_iterations, "SQP iterations before the check point")
      ->capture_default_str();
  s->add_option("--perturb", a.o.perturbation, "relative perturbation of (X, U) at the check point")
      ->capture_default_str();
  s->add_option("--write-ocp", a.write_ocp, "also write the OCP definition checked (JSON); default: empty (not written)");
}

int run_verify(VerifyArgs& a) {
  std::string err;
  if (a.ocp.empty() == a.problem.empty()) return fail("verify", "give one of --ocp and --problem");
  a.o.x0 = a.x0;
  liftmpc::OcpDefinition def;
  if (!a.ocp.empty()) {
    std::string text;
    if (!liftmpc::read_text_file(a.ocp, &text, &err) || !liftmpc::fit::parse_ocp_json(text, a.ocp, &def, &err))
      return fail("verify", err);
  } else if (a.problem == "delta_robot") {
    // The delta robot moving from rest at the center to the target, with the
    // constraint outputs c1..c3 added to the cost.
    std::array<double, 3> target = {0.005, 0.005, -0.565};
    if (!a.target.empty()) target = {a.target[0], a.target[1], a.target[2]};
    def = liftmpc::problems::delta_robot(liftmpc::IntegratorScheme::EXACT_LIFTED, 2, 1, target);
    def.id = "delta_robot_c";
    auto& c = def.cost;
    const int ny0 = c.W.rows;
    liftmpc::Matrix W(ny0 + 3, ny0 + 3);
    for (int i = 0; i < ny0; ++i) W(i, i) = c.W(i, i);
    for (int i = 0; i < 3; ++i) W(ny0 + i, ny0 + i) = 10.0;
    c.W = W;
    c.outputs = {"c1", "c2", "c3"};
    c.yref.resize(ny0 + 3, 0.0);
  } else {  // chain3, chain4, chain5 (checked by the parser): the benchmark's chain of masses
    const int nm = a.problem[5] - '0';
    def = liftmpc::problems::chain(nm);
    if (a.o.x0.empty()) a.o.x0 = liftmpc::problems::chain_x0(nm);
  }
  if (!a.write_ocp.empty()) {
    liftmpc::OcpDefinition out = def;
    if (!a.o.x0.empty()) out.x_init = a.o.x0;  // so that the file alone reproduces the run
    if (!write_file(a.write_ocp, liftmpc::to_json(out) + "\n", &err)) return fail("verify", err);
  }
  liftmpc::fit::VerifyReport rep;
  if (!liftmpc::fit::run_verification(def, a.o, &rep, &err)) return fail("verify", err);
  std::cout << rep.text();
  return rep.ok() ? 0 : 1;
}
#endif

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"liftmpc-fit: offline tools (Ceres): parameter estimation and solver verification"};
  app.set_version_flag("--version", liftmpc::version_line("liftmpc-fit"), "print the version and exit");
  app.require_subcommand(1);
  app.fallthrough(false);
  SimulateArgs sim;
  IdentifyArgs idf;
  add_simulate(app, sim);
  add_identify(app, idf);
#ifdef LIFTMPC_FIT_HAVE_VERIFY
  VerifyArgs ver;
  add_verify(app, ver);
#endif
  app.add_subcommand("build-info",
                     "The solver/models build this binary runs (Eigen ABI, ISA) and the Ceres library "
                     "it talks to (docs/fit.md, \"One solver build\").");
  if (argc >= 2 && argv[1][0] != '-') {
    bool known = false;
    std::string names;
    for (const auto* sub : app.get_subcommands({})) {
      known = known || sub->get_name() == argv[1];
      names += (names.empty() ? "" : ", ") + sub->get_name();
    }
    if (!known) return fail(argv[1], "unknown command (known: " + names + "; see liftmpc-fit --help)");
  }
  for (CLI::App* sub : app.get_subcommands({}))
    sub->set_version_flag("--version", liftmpc::version_line("liftmpc-fit"), "print the version and exit");
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    // --help / --version: 0; a usage error: the message, a --help hint and 2. An
    // unknown option is named first (CLI11 would report a missing required one).
    if (e.get_exit_code() != 0) {
      const auto extra = app.remaining(true);
      if (!extra.empty()) return fail(argv[1], "unknown option or argument '" + extra.front() + "' (see --help)");
    }
    return app.exit(e) == 0 ? 0 : 2;
  }
  const std::string cmd = app.get_subcommands().front()->get_name();
  if (cmd == "simulate") return run_simulate(sim);
  if (cmd == "identify") return run_identify(idf);
#ifdef LIFTMPC_FIT_HAVE_VERIFY
  if (cmd == "verify") return run_verify(ver);
#endif
  std::cout << liftmpc::fit::build_info_text();
  return 0;
}
