// Models carried in the OCP definition, through a real liftmpc-service process on loopback
// (domain ids 50..59; 50-53 used): the expression delta robot is served like the compiled one, and every
// bad model definition is REJECTED with its field and reason while another OCP keeps being
// served.
#include <gtest/gtest.h>

#include <cmath>
#include <ctime>
#include <functional>
#include <memory>

#include "service_fixture.hpp"
#include "liftmpc/expression/expression_model.hpp"
#include "liftmpc/expression/reference_models.hpp"
#include "liftmpc/integrator.hpp"
#include "liftmpc/json.hpp"
#include "liftmpc/ocp_solver.hpp"
#include "liftmpc/problems.hpp"

using namespace liftmpc;
using liftmpc::ddstest::TestClient;
using namespace std::chrono_literals;

namespace {


OcpDefinition robot(const std::string& id, bool carried) {
  OcpDefinition d = problems::delta_robot(IntegratorScheme::EXACT_LIFTED, 4, 1);
  d.id = id;
  if (carried) {
    d.model = "";
    d.model_definition = delta_robot_definition();
  }
  return d;
}

// A small carried model: a mass on a spring with a first-order actuator (explicit form).
OcpDefinition small(const std::string& id) {
  OcpDefinition d;
  d.id = id;
  ModelDefinition& m = d.model_definition;
  m.name = "spring";
  m.form = "explicit";
  m.states = {"x", "v"};
  m.controls = {"u"};
  m.parameters = {"k"};
  m.parameter_defaults = {2.0};
  m.parameter_lower = {0.0};
  m.parameter_upper = {10.0};
  m.equations = {"v", "-k*x + u"};
  m.outputs = {"pos = x", "force = u"};
  d.N = 10;
  d.Ts = 0.05;
  d.cost.outputs = {"pos", "force"};
  d.cost.W = Matrix::identity(2);
  d.cost.outputs_N = {"pos"};
  d.cost.W_N = Matrix::identity(1);
  d.constraints.u = {{0}, {-5.0}, {5.0}};
  return d;
}

StateEstimate estimate_for(const OcpDefinition& def, uint64_t seq) {
  StateEstimate e;
  e.ocp_id = def.id;
  e.sequence = seq;
  e.x0 = problems::delta_robot_equilibrium_state();
  for (std::size_t i = 0; i < e.x0.size(); ++i) e.x0[i] += 1e-3 * std::sin(0.7 * static_cast<double>(seq) + static_cast<double>(i));
  return e;
}

class ExpressionService : public liftmpc::ddstest::ServiceFixture {
 protected:
  // The service on `domain`, a client that reached it, and the small OCP "good"
  // ACCEPTED and served once.
  void start_serving_good(int domain) {
    start_service(domain);
    client_ = std::make_unique<TestClient>(domain);
    TestClient& c = *client_;
    ASSERT_TRUE(c.wait_service());
    ASSERT_TRUE(c.ping());
    const OcpDefinition good = small("good");
    c.define(good);
    OcpStatus st;
    ASSERT_TRUE(c.wait_status(good.id, &st, 30s));
    ASSERT_EQ(st.code, OcpStatusCode::ACCEPTED) << st.message;
    serve_good();
  }
  // The next estimate of "good" is answered SUCCESS.
  void serve_good() {
    StateEstimate e;
    e.ocp_id = "good";
    e.sequence = ++good_seq_;
    e.x0 = {0.1, 0.0};
    const RtiSolution s = client_->solve(e);
    EXPECT_EQ(s.status, SolveStatus::SUCCESS) << s.message;
  }
  // `id` gets a REJECTED status whose message contains `message`.
  void expect_rejected(const std::string& id, const std::string& message) {
    OcpStatus st;
    ASSERT_TRUE(client_->wait_status(id, &st, 30s)) << id;
    EXPECT_EQ(st.code, OcpStatusCode::REJECTED) << id;
    EXPECT_NE(st.message.find(message), std::string::npos) << id << ": '" << st.message << "' lacks '" << message
                                                           << "'";
  }
  void TearDown() override {
    client_.reset();  // before the service stops and the shared-memory cleanup, as a test's local client
    ServiceFixture::TearDown();
  }
  std::unique_ptr<TestClient> client_;
  uint64_t good_seq_ = 0;
};

}  // namespace

TEST_F(ExpressionService, CarriedDeltaRobotSolvesLikeTheCompiledOne) {
  start_service(50);
  TestClient c(50);
  ASSERT_TRUE(c.wait_service());
  ASSERT_TRUE(c.ping());
  const OcpDefinition def = robot("expr_robot", true);
  c.define(def);
  OcpStatus st;
  ASSERT_TRUE(c.wait_status(def.id, &st, 30s));
  ASSERT_EQ(st.code, OcpStatusCode::ACCEPTED) << st.message;
  EXPECT_EQ(st.dims.nx, 18);
  EXPECT_EQ(st.dims.nz, 3);
  std::string err;
  auto compiled = OcpSolver::create(robot("compiled", false), &err);
  ASSERT_TRUE(compiled) << err;
  RtiSolution ref;
  for (uint64_t k = 1; k <= 10; ++k) {
    StateEstimate e = estimate_for(def, k);
    const RtiSolution s = c.solve(e);
    e.ocp_id = "compiled";
    compiled->feedback(e, ref);
    compiled->prepare(true);
    ASSERT_EQ(s.status, SolveStatus::SUCCESS) << s.message;
    ASSERT_EQ(s.u0.size(), ref.u0.size());
    for (std::size_t i = 0; i < s.u0.size(); ++i) EXPECT_NEAR(s.u0[i], ref.u0[i], 1e-9) << "sample " << k;
    for (std::size_t i = 0; i < s.X.size(); ++i) EXPECT_NEAR(s.X[i], ref.X[i], 1e-9) << "sample " << k;
  }
}

TEST_F(ExpressionService, BadModelDefinitionsRejectedWithTheFieldWhileOthersKeepRunning) {
  ASSERT_NO_FATAL_FAILURE(start_serving_good(51));
  TestClient& c = *client_;
  struct Bad {
    std::string id, message;
    std::function<void(OcpDefinition&)> edit;
  };
  const std::vector<Bad> bad = {
      {"syntax", "model_definition.equations[1]: column 8: expected a number, a name, '(' or '-', got end of expression",
       [](OcpDefinition& d) { d.model_definition.equations[1] = "-k*x + "; }},
      {"unknown", "model_definition.equations[1]: column 8: unknown name 'w' (known: x, v, u, k, pi)",
       [](OcpDefinition& d) { d.model_definition.equations[1] = "-k*x + w"; }},
      {"twice", "model_definition.controls[0]: 'v' is declared twice (first as model_definition.states[1])",
       [](OcpDefinition& d) { d.model_definition.controls = {"v"}; }},
      {"count", "model_definition.equations: expected 2 equations (2 differential right-hand sides + 0 algebraic), got 1",
       [](OcpDefinition& d) { d.model_definition.equations.pop_back(); }},
      {"der_control", "model_definition.equations[1]: column 5: der() of 'u', which is a control; der() takes a differential state",
       [](OcpDefinition& d) {
         d.model_definition.form = "implicit";
         d.model_definition.equations = {"der(x) - v", "der(u) + k*x"};
       }},
      {"terminal_u", "cost.outputs_N", [](OcpDefinition& d) { d.cost.outputs_N = {"force"}; }},
      {"default_range", "model_definition.parameter_defaults[0] (k): 20 is outside the admissible range [0, 10]",
       [](OcpDefinition& d) { d.model_definition.parameter_defaults = {20.0}; }},
      {"nan_at_guess", "model_definition.equations[1]: evaluates to nan at x_init, u = 0",
       [](OcpDefinition& d) {
         d.model_definition.equations[1] = "-k*x + u + log(x)";
         d.x_init = {-1.0, 0.0};
       }},
      {"index2", "model_definition.equations: the Jacobian with respect to (der(x), z) is singular at x = 0 (x_init is empty), u = 0 (rank 2 of 3; the DAE has index > 1 there, or is underdetermined)",
       [](OcpDefinition& d) {
         d.model_definition.algebraic_states = {"w"};
         d.model_definition.equations = {"v", "-k*x + u + w", "x"};
       }},
      {"too_long", "model_definition.equations[1]: longer than the limit of 4096 characters (limits.max_string_length)",
       [](OcpDefinition& d) { d.model_definition.equations[1] = "x" + std::string(5000, ' '); }},
      {"too_deep", "model_definition.equations[1]: column 33: nesting deeper than the limit of 64 (limits.max_depth)",
       [](OcpDefinition& d) { d.model_definition.equations[1] = std::string(100, '(') + "x" + std::string(100, ')'); }},
      {"both", "model_definition: not used with a compiled model: leave 'model' empty to carry a model, or leave 'model_definition' empty to use 'pendulum'",
       [](OcpDefinition& d) { d.model = "pendulum"; }},
      {"none", "model: empty: name a compiled model or carry one in model_definition",
       [](OcpDefinition& d) { d.model_definition = {}; }},
      {"param_value", "model_parameters[0]: (k) -1 outside the admissible range [0, 10]",
       [](OcpDefinition& d) { d.model_parameters = {-1.0}; }},
  };
  for (const auto& b : bad) {
    OcpDefinition d = small(b.id);
    b.edit(d);
    c.define(d);
    serve_good();  // interleaved with the bad definitions
  }
  for (const auto& b : bad) ASSERT_NO_FATAL_FAILURE(expect_rejected(b.id, b.message));
  serve_good();
}

// The held-out bad definitions of issue 10 that are validation rules, through the service:
// ids at and beyond the documented length limit, sampling times far outside a physical
// range, and model parameters (or an x_init) that admit no consistent configuration; each
// REJECTED with its field while another OCP keeps being served. (Numbers beyond the double
// range never reach the wire: the JSON reader names their field and position,
// tests/ocp/test_ocp_json.cpp.)
TEST_F(ExpressionService, HeldOutBadDefinitionsRejectedWithTheField) {
  ASSERT_NO_FATAL_FAILURE(start_serving_good(53));
  TestClient& c = *client_;
  // At the limit: accepted.
  OcpDefinition at_limit = small(std::string(kMaxIdLength, 'a'));
  c.define(at_limit);
  OcpStatus st;
  ASSERT_TRUE(c.wait_status(at_limit.id, &st, 30s));
  EXPECT_EQ(st.code, OcpStatusCode::ACCEPTED) << st.message;
  struct Bad {
    OcpDefinition def;
    std::string message;
  };
  std::vector<Bad> bad;
  bad.push_back({small(std::string(kMaxIdLength + 1, 'a')), "id: longer than 128 characters (129)"});
  for (double ts : {1e-300, 1e-12, 1e5}) {
    OcpDefinition d = small("ts" + std::to_string(bad.size()));
    d.Ts = ts;
    bad.push_back({d, "Ts: must be in [1e-09, 10000] s, got "});
  }
  {
    OcpDefinition d = robot("reach", false);  // l = 0.3: the default reference is out of reach
    d.model_parameters[0] = 0.3;
    bad.push_back({d, "model_parameters: the reference p_ref = (0, 0, -0.565685424949238) admits no consistent "
                      "configuration with l = 0.3, l_arm = 0.2"});
  }
  {
    OcpDefinition d = robot("pose", false);  // l = 0.7: reachable, but x_init is a pose of l = 0.6
    d.model_parameters[0] = 0.7;
    bad.push_back({d, "x_init: not a consistent configuration of the delta robot with l = 0.7, l_arm = 0.2"});
  }
  for (const auto& b : bad) {
    c.define(b.def);
    serve_good();
  }
  for (const auto& b : bad) ASSERT_NO_FATAL_FAILURE(expect_rejected(b.def.id, b.message));
  serve_good();
}

// The non-compiled examples (examples/unicycle.json, examples/quadrotor.json): read from
// their JSON files, defined on a running service, solved, and driven towards their target
// in a short closed loop (plant = the same model, simulated in process).
TEST_F(ExpressionService, ExampleModelsFromJsonDefinedSolvedAndDriven) {
  start_service(52);
  TestClient c(52);
  ASSERT_TRUE(c.wait_service());
  ASSERT_TRUE(c.ping());
  for (const char* file : {"unicycle.json", "quadrotor.json"}) {
    SCOPED_TRACE(file);
    std::string text, err;
    OcpDefinition def;
    ASSERT_TRUE(read_text_file(std::string(LIFTMPC_EXAMPLES_DIR) + "/" + file, &text, &err)) << err;
    ASSERT_TRUE(from_json(text, def, &err)) << err;
    ASSERT_TRUE(def.model.empty());
    ASSERT_TRUE(def.model_definition.carried());
    c.define(def);
    OcpStatus st;
    ASSERT_TRUE(c.wait_status(def.id, &st, 30s));
    ASSERT_EQ(st.code, OcpStatusCode::ACCEPTED) << st.message;
    auto model = ExpressionModel::create(def.model_definition, {}, &err);
    ASSERT_TRUE(model) << err;
    IntegratorSettings ps;
    ps.scheme = IntegratorScheme::STANDARD;
    ps.stages = 4;
    ps.steps = 4;
    ps.newton_iterations = 10;
    auto plant = Integrator::create(*model, ps, def.Ts, &err);
    ASSERT_TRUE(plant) << err;
    auto mem = plant->make_memory();
    std::vector<double> x = def.x_init, xn(x.size()), dphi(x.size() * (x.size() + model->nu()));
    const double d0 = std::hypot(x[0] - def.cost.yref_N[0], x[1] - def.cost.yref_N[1]);
    for (uint64_t k = 1; k <= 40; ++k) {
      StateEstimate e;
      e.ocp_id = def.id;
      e.sequence = k;
      e.x0 = x;
      const RtiSolution s = c.solve(e);
      ASSERT_EQ(s.status, SolveStatus::SUCCESS) << "sample " << k << ": " << s.message;
      const auto r = plant->integrate(x.data(), s.u0.data(), model->parameters().data(), mem, xn.data(), dphi.data());
      ASSERT_TRUE(r.ok()) << r.message;
      x = xn;
    }
    const double d1 = std::hypot(x[0] - def.cost.yref_N[0], x[1] - def.cost.yref_N[1]);
    EXPECT_LT(d1, 0.5 * d0) << "did not approach the target: " << d0 << " -> " << d1;
  }
}
