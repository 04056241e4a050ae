// liftmpc-fit for any model (model_fit.hpp): data simulated by the online
// integrator (liftmpc::Simulator, Gauss-Legendre S = 4, 8 steps per sample, a
// different integrator from the fit's S = 3), fitted from the model defaults.
#include <gtest/gtest.h>

#include <sys/wait.h>

#include <cmath>
#include <cstdlib>
#include <fstream>
#include <random>
#include <sstream>

#include "liftmpc/fit/model_fit.hpp"
#include "liftmpc/json.hpp"
#include "liftmpc/simulator.hpp"

using namespace liftmpc;
using namespace liftmpc::fit;

namespace {

OcpDefinition example(const std::string& name) {
  std::ifstream f(std::string(LIFTMPC_EXAMPLES_DIR) + "/" + name + ".json");
  std::stringstream ss;
  ss << f.rdbuf();
  OcpDefinition d;
  std::string err;
  EXPECT_TRUE(from_json(ss.str(), d, &err)) << err;
  return d;
}

// CSV text of an experiment: controls u(t) (ZOH), measured columns by name
// (states or outputs of the plant), Gaussian noise sigma on every measurement.
std::string simulate_csv(const OcpDefinition& def, const std::vector<double>& truth, double Ts, int n,
                         const std::function<std::vector<double>(double)>& u_of_t,
                         const std::vector<std::string>& measured, double sigma, unsigned seed) {
  std::string err;
  auto sim = Simulator::create(def.model, def.model_definition, truth, Ts, SimulatorSettings{}, &err);
  EXPECT_TRUE(sim) << err;
  if (!sim) return {};
  const ModelInfo& info = sim->model().info();
  std::vector<double> x = def.x_init, xn(x.size()), y(static_cast<std::size_t>(info.ny()));
  std::mt19937 rng(seed);
  std::normal_distribution<double> noise(0.0, sigma);
  std::ostringstream out;
  out.precision(17);
  out << "# simulated by test_fit_model\nt";
  for (const auto& c : info.control_names) out << ',' << c;
  for (const auto& m : measured) out << ',' << m;
  out << '\n';
  for (int i = 0; i < n; ++i) {
    const double t = i * Ts;
    const std::vector<double> u = u_of_t(t);
    sim->model().outputs(x.data(), u.data(), truth.data(), y.data());
    out << t;
    for (double v : u) out << ',' << v;
    for (const auto& m : measured) {
      const auto it = std::find(info.state_names.begin(), info.state_names.end(), m);
      const double v = it != info.state_names.end() ? x[static_cast<std::size_t>(it - info.state_names.begin())]
                                                     : y[static_cast<std::size_t>(info.output_index(m))];
      out << ',' << v + (sigma > 0 ? noise(rng) : 0.0);
    }
    out << '\n';
    EXPECT_TRUE(sim->step(x.data(), u.data(), truth.data(), xn.data())) << sim->last_error();
    x = xn;
  }
  return out.str();
}

bool fit_csv(const OcpDefinition& def, const std::string& csv, const ModelFitOptions& opt, IdentifyResult* r,
             std::string* err) {
  auto model = expression_model_of(def, err);
  if (!model) return false;
  NamedTable tab;
  ModelExperiment e;
  if (!parse_named_csv(csv, "data.csv", 10, &tab, err) || !model_experiment(tab, model->info(), "data.csv", &e, err))
    return false;
  std::vector<double> xg = def.x_init;
  return identify_model(*model, xg, e, opt, r, err);
}

std::vector<double> quad_u(double t) {
  const double w = 2 * M_PI;
  return {0.55 * 9.81 * (1.0 + 0.05 * std::cos(w * 0.7 * t)), 1e-3 * std::cos(w * 0.9 * t) + 5e-4 * std::cos(w * 2.3 * t),
          1e-3 * std::cos(w * 1.1 * t) + 5e-4 * std::cos(w * 1.9 * t), 1e-3 * std::cos(w * 0.6 * t)};
}

}  // namespace

TEST(FitModel, QuadrotorMassAndInertiasFromNoisyPositionsAndAngles) {
  const OcpDefinition def = example("quadrotor");  // defaults m 0.5, g 9.81, I 0.0023, 0.0023, 0.004
  const std::vector<double> truth = {0.55, 9.81, 0.0025, 0.0021, 0.0045};
  const double sigma = 1e-4;
  const std::string csv = simulate_csv(def, truth, 0.02, 151, quad_u, {"px", "py", "pz", "phi", "theta", "psi"},
                                       sigma, 7);
  ModelFitOptions opt;
  opt.estimate = {"m", "Ixx", "Iyy", "Izz"};
  IdentifyResult r;
  std::string err;
  ASSERT_TRUE(fit_csv(def, csv, opt, &r, &err)) << err;
  EXPECT_TRUE(r.converged) << r.brief_report;
  EXPECT_EQ(r.model, "quadrotor");
  ASSERT_EQ(r.names.size(), 4u);
  const std::vector<double> want = {0.55, 0.0025, 0.0021, 0.0045};
  for (std::size_t k = 0; k < 4; ++k) {
    EXPECT_GT(r.stddev[k], 0.0) << r.names[k];
    EXPECT_LT(std::abs(r.value[k] - want[k]), 4.0 * r.stddev[k]) << r.names[k] << " " << r.value[k];
    EXPECT_LT(std::abs(r.value[k] - want[k]), 0.02 * want[k]) << r.names[k] << " " << r.value[k];
  }
  EXPECT_NEAR(r.sigma_hat, sigma, 0.2 * sigma);
  EXPECT_DOUBLE_EQ(r.model_parameters[1], 9.81);  // g was not estimated
  std::cerr << "quadrotor: m " << r.value[0] << " +- " << r.stddev[0] << ", Ixx " << r.value[1] << " +- "
            << r.stddev[1] << ", Iyy " << r.value[2] << " +- " << r.stddev[2] << ", Izz " << r.value[3] << " +- "
            << r.stddev[3] << "; " << r.iterations << " iterations, " << r.seconds << " s\n";
  // FIT.json carries the model's name and parameters in its order.
  const std::string js = fit_result_json(r);
  EXPECT_NE(js.find("\"model\": \"quadrotor\""), std::string::npos) << js.substr(0, 200);
}

TEST(FitModel, UnicycleDragFromOutputsNoiseFreeIsExact) {
  const OcpDefinition def = example("unicycle");  // c_drag default 0.1
  auto u_of_t = [](double t) { return std::vector<double>{0.5 + 0.3 * std::sin(1.3 * t), 0.4 * std::sin(0.7 * t)}; };
  const std::string csv = simulate_csv(def, {0.3}, 0.1, 60, u_of_t, {"x_pos", "y_pos", "speed"}, 0.0, 1);
  IdentifyResult r;
  std::string err;
  ModelFitOptions opt;  // default: every physical parameter (c_drag)
  opt.stages = 4;
  opt.steps = 4;
  ASSERT_TRUE(fit_csv(def, csv, opt, &r, &err)) << err;
  ASSERT_EQ(r.names, std::vector<std::string>{"c_drag"});
  // Only the two integrators' discretization errors separate data and model.
  EXPECT_NEAR(r.value[0], 0.3, 1e-6) << r.brief_report;
  EXPECT_LT(r.sigma_hat, 1e-7);
}

TEST(FitModel, BadInputNamesTheColumnOrField) {
  const OcpDefinition uni = example("unicycle");
  auto model = expression_model_of(uni, nullptr);
  ASSERT_TRUE(model);
  auto check = [&](const std::string& csv, const std::string& want) {
    NamedTable tab;
    ModelExperiment e;
    std::string err;
    const bool ok = parse_named_csv(csv, "d.csv", 2, &tab, &err) && model_experiment(tab, model->info(), "d.csv", &e, &err);
    EXPECT_FALSE(ok) << csv;
    EXPECT_NE(err.find(want), std::string::npos) << err;
  };
  check("t,a,omega,px,spead\n0,0,0,0,0\n1,0,0,0,0\n", "column 'spead' is neither a differential state (px, py, theta, v)");
  check("t,a,px\n0,0,0\n1,0,0\n", "missing control column 'omega'");
  check("t,a,omega\n0,0,0\n1,0,0\n", "no measured column");
  check("a,omega,px\n0,0,0\n1,0,0\n", "missing column 't'");
  check("t,a,omega,px\n0,0,0,0\n0,0,0,1\n", "times must be strictly increasing");

  std::string err;
  OcpDefinition chain;
  chain.model = "chain";
  EXPECT_FALSE(expression_model_of(chain, &err));
  EXPECT_NE(err.find("'chain' has no expression form"), std::string::npos) << err;

  NamedTable tab;
  ModelExperiment e;
  ASSERT_TRUE(parse_named_csv("t,a,omega,px\n0,0,0,0\n1,0,0,0\n2,0,0,0\n", "d.csv", 2, &tab, &err));
  ASSERT_TRUE(model_experiment(tab, model->info(), "d.csv", &e, &err)) << err;
  IdentifyResult r;
  ModelFitOptions opt;
  opt.estimate = {"mass"};
  EXPECT_FALSE(identify_model(*model, uni.x_init, e, opt, &r, &err));
  EXPECT_NE(err.find("estimate: unknown parameter 'mass' of model 'unicycle'"), std::string::npos) << err;
  opt.estimate = {"c_drag", "c_drag"};
  EXPECT_FALSE(identify_model(*model, uni.x_init, e, opt, &r, &err));
  EXPECT_NE(err.find("given twice"), std::string::npos) << err;
  opt.estimate = {};
  EXPECT_FALSE(identify_model(*model, {0.0}, e, opt, &r, &err));
  EXPECT_NE(err.find("x_init: expected 4 values"), std::string::npos) << err;
}

// The command line: liftmpc-fit identify --ocp (exit 0, FIT.json usable as the
// OCP's model_parameters), and a bad column (exit 2, the message names it).
TEST(FitModel, CommandLineFitsAnyModelAndNamesBadColumns) {
  const OcpDefinition def = example("unicycle");
  auto u_of_t = [](double t) { return std::vector<double>{0.5 + 0.3 * std::sin(1.3 * t), 0.4 * std::sin(0.7 * t)}; };
  char tmpl[] = "/tmp/liftmpc-fit-model-XXXXXX";
  ASSERT_NE(mkdtemp(tmpl), nullptr);
  const std::string dir = tmpl, data = dir + "/data.csv", bad = dir + "/bad.csv", out = dir + "/fit.json";
  std::ofstream(data) << simulate_csv(def, {0.25}, 0.1, 60, u_of_t, {"x_pos", "y_pos"}, 0.0, 1);
  {
    std::ofstream b(bad);
    b << "t,a,omega,x_poz\n";
    for (int i = 0; i < 12; ++i) b << 0.1 * i << ",0,0,0\n";
  }
  const std::string fit = LIFTMPC_FIT_BIN, ocp = std::string(LIFTMPC_EXAMPLES_DIR) + "/unicycle.json";
  const std::string log = dir + "/log.txt";
  int rc = std::system((fit + " identify --ocp " + ocp + " --data " + data + " --out " + out + " --stages 4 --steps 4 > " +
                        log + " 2>&1").c_str());
  ASSERT_TRUE(WIFEXITED(rc));
  EXPECT_EQ(WEXITSTATUS(rc), 0);
  std::ifstream f(out);
  std::stringstream ss;
  ss << f.rdbuf();
  const std::string js = ss.str();
  const auto pos = js.find("\"model_parameters\"");
  ASSERT_NE(pos, std::string::npos) << js;
  const double c = std::strtod(js.c_str() + js.find('[', pos) + 1, nullptr);
  EXPECT_NEAR(c, 0.25, 1e-6) << js.substr(0, 300);
  rc = std::system((fit + " identify --ocp " + ocp + " --data " + bad + " --out " + out + " > " + log + " 2>&1").c_str());
  ASSERT_TRUE(WIFEXITED(rc));
  EXPECT_EQ(WEXITSTATUS(rc), 2);
  std::ifstream lf(log);
  std::stringstream ls;
  ls << lf.rdbuf();
  EXPECT_NE(ls.str().find("column 'x_poz' is neither a differential state"), std::string::npos) << ls.str();
  std::system(("rm -rf " + dir).c_str());
}
