// liftmpc-fit: offline parameter estimation and Gauss-Newton cost verification.
// Usage: liftmpc-fit --help (and docs/fit.md).
#include <array>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <iostream>
#include <map>
#include <sstream>
#include <string>
#include <vector>

#include "liftmpc/fit/data.hpp"
#include "liftmpc/fit/identify.hpp"
#include "liftmpc/version.hpp"
#ifdef LIFTMPC_FIT_HAVE_VERIFY
#include "liftmpc/fit/verify.hpp"
#include "liftmpc/json.hpp"
#include "liftmpc/problems.hpp"
#endif

namespace {

const char* kUsage =
    "liftmpc-fit: offline tools (Ceres)\n"
    "\n"
    "  liftmpc-fit simulate --params TRUE.json --out DATA.csv [--noise SIGMA=1e-4] [--seed N=1]\n"
    "                       [--duration T=3] [--Ts 0.01]\n"
    "      a recorded delta-robot experiment (PD control of a multisine angle reference),\n"
    "      Gaussian noise SIGMA on the recorded theta and p.\n"
    "  liftmpc-fit identify --data DATA.csv --out FIT.json [--estimate l,l_arm,m,J]\n"
    "                       [--init INIT.json] [--segment N=25] [--stages 3] [--steps 1]\n"
    "                       [--sigma S] [--continuity-weight 1e3] [--max-iterations 100] [--full-report]\n"
    "      output-error fit over multiple-shooting segments; FIT.json has \"model_parameters\".\n"
    "  liftmpc-fit verify (--ocp OCP.json | --problem delta_robot|chain3|chain4|chain5)\n"
    "                     [--target x,y,z (delta_robot)] [--x0 a,b,...] [--check-iterations 2]\n"
    "                     [--perturb 0] [--write-ocp FILE]\n"
    "      checks the solver's least-squares cost, Jacobians and Gauss-Newton blocks against\n"
    "      Ceres, then solves the OCP with Ceres and compares it with the solver's SQP solution.\n"
    "      Exit status 0: all checks passed, 1: a check failed, 2: bad input.\n";

struct Args {
  std::map<std::string, std::string> kv;
  std::vector<std::string> flags;
  bool has(const std::string& k) const { return kv.count(k) != 0; }
  bool flag(const std::string& k) const {
    for (const auto& f : flags)
      if (f == k) return true;
    return false;
  }
};

int usage_error(const std::string& msg) {
  std::cerr << "liftmpc-fit: " << msg << "\n\n" << kUsage;
  return 2;
}

bool parse_args(int argc, char** argv, const std::vector<std::string>& with_value,
                const std::vector<std::string>& flags, Args* a, std::string* err) {
  for (int i = 2; i < argc; ++i) {
    const std::string k = argv[i];
    bool known = false;
    for (const auto& w : with_value)
      if (k == w) {
        if (i + 1 >= argc) {
          *err = k + ": missing value";
          return false;
        }
        a->kv[k] = argv[++i];
        known = true;
      }
    for (const auto& f : flags)
      if (k == f) {
        a->flags.push_back(k);
        known = true;
      }
    if (!known) {
      *err = "unknown option '" + k + "'";
      return false;
    }
  }
  return true;
}

bool to_double(const Args& a, const std::string& k, double* v, std::string* err) {
  if (!a.has(k)) return true;
  const std::string& s = a.kv.at(k);
  char* end = nullptr;
  *v = std::strtod(s.c_str(), &end);
  if (s.empty() || end != s.c_str() + s.size()) {
    *err = k + ": expected a number, got '" + s + "'";
    return false;
  }
  return true;
}

bool to_int(const Args& a, const std::string& k, long long* v, std::string* err) {
  if (!a.has(k)) return true;
  const std::string& s = a.kv.at(k);
  char* end = nullptr;
  *v = std::strtoll(s.c_str(), &end, 10);
  if (s.empty() || end != s.c_str() + s.size()) {
    *err = k + ": expected an integer, got '" + s + "'";
    return false;
  }
  return true;
}

bool write_file(const std::string& path, const std::string& text, std::string* err) {
  std::ofstream f(path, std::ios::binary);
  if (!f || !(f << text)) {
    *err = path + ": cannot write file";
    return false;
  }
  return true;
}

std::vector<std::string> split_list(const std::string& s) {
  std::vector<std::string> out;
  std::string cur;
  for (char c : s) {
    if (c == ',') {
      out.push_back(cur);
      cur.clear();
    } else if (c != ' ') {
      cur += c;
    }
  }
  if (!cur.empty()) out.push_back(cur);
  return out;
}

int cmd_simulate(int argc, char** argv) {
  Args a;
  std::string err;
  if (!parse_args(argc, argv, {"--params", "--out", "--noise", "--seed", "--duration", "--Ts"}, {}, &a, &err))
    return usage_error(err);
  if (!a.has("--params")) return usage_error("simulate: --params is required");
  if (!a.has("--out")) return usage_error("simulate: --out is required");
  liftmpc::fit::SimulateOptions o;
  long long seed = 1;
  if (!to_double(a, "--noise", &o.noise, &err) || !to_double(a, "--duration", &o.duration, &err) ||
      !to_double(a, "--Ts", &o.Ts, &err) || !to_int(a, "--seed", &seed, &err))
    return usage_error(err);
  o.seed = static_cast<uint64_t>(seed);
  std::string text;
  liftmpc::fit::ParameterSet ps;
  if (!liftmpc::read_text_file(a.kv["--params"], &text, &err) || !liftmpc::fit::parse_parameter_json(text, a.kv["--params"], &ps, &err)) {
    std::cerr << "liftmpc-fit simulate: " << err << "\n";
    return 2;
  }
  liftmpc::fit::Experiment e;
  if (!liftmpc::fit::simulate_experiment(ps.values, o, &e, &err)) {
    std::cerr << "liftmpc-fit simulate: " << err << "\n";
    return 2;
  }
  std::ostringstream c1, c2;
  c1.precision(17);
  c1 << "liftmpc-fit simulate: model delta_robot, parameters";
  for (double v : ps.values) c1 << " " << v;
  c2 << "noise " << o.noise << ", seed " << o.seed << ", Ts " << o.Ts << ", duration " << o.duration;
  if (!write_file(a.kv["--out"], liftmpc::fit::format_experiment_csv(e, {c1.str(), c2.str()}), &err)) {
    std::cerr << "liftmpc-fit simulate: " << err << "\n";
    return 2;
  }
  std::cout << "wrote " << e.samples() << " samples to " << a.kv["--out"] << "\n";
  return 0;
}

int cmd_identify(int argc, char** argv) {
  Args a;
  std::string err;
  if (!parse_args(argc, argv,
                  {"--data", "--out", "--estimate", "--init", "--segment", "--stages", "--steps", "--sigma",
                   "--continuity-weight", "--max-iterations"},
                  {"--full-report"}, &a, &err))
    return usage_error(err);
  if (!a.has("--data")) return usage_error("identify: --data is required");
  if (!a.has("--out")) return usage_error("identify: --out is required");
  liftmpc::fit::IdentifyOptions o;
  long long seg = o.segment_samples, st = o.stages, sp = o.steps, mi = o.max_iterations;
  if (!to_int(a, "--segment", &seg, &err) || !to_int(a, "--stages", &st, &err) || !to_int(a, "--steps", &sp, &err) ||
      !to_int(a, "--max-iterations", &mi, &err) || !to_double(a, "--sigma", &o.sigma, &err) ||
      !to_double(a, "--continuity-weight", &o.continuity_weight, &err))
    return usage_error(err);
  o.segment_samples = static_cast<int>(seg);
  o.stages = static_cast<int>(st);
  o.steps = static_cast<int>(sp);
  o.max_iterations = static_cast<int>(mi);
  if (a.has("--estimate")) o.estimate = split_list(a.kv["--estimate"]);
  if (a.has("--init")) {
    std::string text;
    liftmpc::fit::ParameterSet ps;
    if (!liftmpc::read_text_file(a.kv["--init"], &text, &err) || !liftmpc::fit::parse_parameter_json(text, a.kv["--init"], &ps, &err)) {
      std::cerr << "liftmpc-fit identify: " << err << "\n";
      return 2;
    }
    o.initial = ps.values;
  }
  liftmpc::fit::Experiment e;
  if (!liftmpc::fit::load_experiment_csv(a.kv["--data"], 10, &e, &err)) {
    std::cerr << "liftmpc-fit identify: " << err << "\n";
    return 2;
  }
  liftmpc::fit::IdentifyResult r;
  if (!liftmpc::fit::identify(e, o, &r, &err)) {
    std::cerr << "liftmpc-fit identify: " << err << "\n";
    return 1;
  }
  std::cout << (a.flag("--full-report") ? r.full_report : r.brief_report) << "\n";
  std::printf("samples %d, segments %d, unknowns %d, residuals %d, %.2f s\n", r.samples, r.segments, r.unknowns,
              r.residuals, r.seconds);
  std::printf("sigma_hat %.4g, max continuity defect %.3g\n", r.sigma_hat, r.max_continuity_defect);
  std::printf("%-8s %14s %14s %14s\n", "name", "value", "std", "initial");
  for (std::size_t i = 0; i < r.names.size(); ++i)
    std::printf("%-8s %14.8g %14.4g %14.8g\n", r.names[i].c_str(), r.value[i], r.stddev[i], r.initial[i]);
  if (!write_file(a.kv["--out"], liftmpc::fit::fit_result_json(r), &err)) {
    std::cerr << "liftmpc-fit identify: " << err << "\n";
    return 2;
  }
  std::cout << "wrote " << a.kv["--out"] << "\n";
  return r.converged ? 0 : 1;
}

#ifdef LIFTMPC_FIT_HAVE_VERIFY
int cmd_verify(int argc, char** argv) {
  Args a;
  std::string err;
  if (!parse_args(argc, argv, {"--ocp", "--problem", "--target", "--x0", "--check-iterations", "--perturb", "--write-ocp"}, {},
                  &a, &err))
    return usage_error(err);
  if (a.has("--ocp") == a.has("--problem")) return usage_error("verify: give one of --ocp and --problem");
  liftmpc::fit::VerifyOptions o;
  long long ci = o.check_iterations;
  if (!to_int(a, "--check-iterations", &ci, &err) || !to_double(a, "--perturb", &o.perturbation, &err))
    return usage_error(err);
  o.check_iterations = static_cast<int>(ci);
  if (a.has("--x0")) {
    for (const auto& s : split_list(a.kv["--x0"])) {
      char* end = nullptr;
      const double v = std::strtod(s.c_str(), &end);
      if (s.empty() || end != s.c_str() + s.size()) return usage_error("--x0: expected numbers, got '" + s + "'");
      o.x0.push_back(v);
    }
  }
  liftmpc::OcpDefinition def;
  if (a.has("--ocp")) {
    std::string text;
    if (!liftmpc::read_text_file(a.kv["--ocp"], &text, &err) || !liftmpc::fit::parse_ocp_json(text, a.kv["--ocp"], &def, &err)) {
      std::cerr << "liftmpc-fit verify: " << err << "\n";
      return 2;
    }
  } else {
    // Built-in instances: the delta robot moving from rest at the center to
    // (0.03, 0.02, -0.55) with the constraint outputs c1..c3 added to the cost,
    // and the chain of masses from the benchmark's x0.
    const std::string pb = a.kv["--problem"];
    if (pb == "delta_robot") {
      std::array<double, 3> target = {0.005, 0.005, -0.565};
      if (a.has("--target")) {
        const auto v = split_list(a.kv["--target"]);
        if (v.size() != 3) return usage_error("--target: expected x,y,z");
        for (int i = 0; i < 3; ++i) target[i] = std::strtod(v[i].c_str(), nullptr);
      }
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
    } else if (pb == "chain3" || pb == "chain4" || pb == "chain5") {
      const int nm = pb[5] - '0';
      def = liftmpc::problems::chain(nm);
      if (o.x0.empty()) o.x0 = liftmpc::problems::chain_x0(nm);
    } else {
      return usage_error("--problem: unknown problem '" + pb + "' (delta_robot, chain3, chain4, chain5)");
    }
  }
  if (a.has("--write-ocp")) {
    liftmpc::OcpDefinition out = def;
    if (!o.x0.empty()) out.x_init = o.x0;  // so that the file alone reproduces the run
    if (!write_file(a.kv["--write-ocp"], liftmpc::to_json(out) + "\n", &err)) {
      std::cerr << "liftmpc-fit verify: " << err << "\n";
      return 2;
    }
  }
  liftmpc::fit::VerifyReport rep;
  if (!liftmpc::fit::run_verification(def, o, &rep, &err)) {
    std::cerr << "liftmpc-fit verify: " << err << "\n";
    return 2;
  }
  std::cout << rep.text();
  return rep.ok() ? 0 : 1;
}
#endif

}  // namespace

int main(int argc, char** argv) {
  if (argc < 2) return usage_error("missing command");
  const std::string cmd = argv[1];
  if (cmd == "--help" || cmd == "-h" || cmd == "help") {
    std::cout << kUsage;
    return 0;
  }
  if (cmd == "--version") {  // the project's one version (liftmpc/version.hpp)
    std::cout << liftmpc::version_line("liftmpc-fit") << "\n";
    return 0;
  }
  if (cmd == "simulate") return cmd_simulate(argc, argv);
  if (cmd == "identify") return cmd_identify(argc, argv);
  if (cmd == "verify") {
#ifdef LIFTMPC_FIT_HAVE_VERIFY
    return cmd_verify(argc, argv);
#else
    std::cerr << "liftmpc-fit verify: not built (needs liftmpc_solver and liftmpc_json)\n";
    return 2;
#endif
  }
  return usage_error("unknown command '" + cmd + "'");
}
