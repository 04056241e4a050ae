// JSON forms: exact round trips, the example files, and the error messages.
#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <limits>
#include <string>

#include "liftmpc/json.hpp"
#include "liftmpc/ocp_validate.hpp"
#include "liftmpc/problems.hpp"

using namespace liftmpc;
namespace pb = liftmpc::problems;

namespace {

const double kNaN = std::numeric_limits<double>::quiet_NaN();
const double kInf = std::numeric_limits<double>::infinity();

// Bitwise equality (NaN == NaN, -0 != +0): the round trip must be exact.
bool same(double a, double b) { return std::memcmp(&a, &b, sizeof a) == 0 || (std::isnan(a) && std::isnan(b)); }
bool same(const std::vector<double>& a, const std::vector<double>& b) {
  if (a.size() != b.size()) return false;
  for (std::size_t i = 0; i < a.size(); ++i)
    if (!same(a[i], b[i])) return false;
  return true;
}
bool same(const Matrix& a, const Matrix& b) { return a.rows == b.rows && a.cols == b.cols && same(a.data, b.data); }
bool same(const Bounds& a, const Bounds& b) { return a.idx == b.idx && same(a.lower, b.lower) && same(a.upper, b.upper); }

::testing::AssertionResult same_def(const OcpDefinition& a, const OcpDefinition& b) {
#define CHECK_FIELD(cond, name) \
  if (!(cond)) return ::testing::AssertionFailure() << "field " << name << " differs";
  CHECK_FIELD(a.id == b.id, "id");
  CHECK_FIELD(a.model == b.model, "model");
  CHECK_FIELD(same(a.model_parameters, b.model_parameters), "model_parameters");
  CHECK_FIELD(a.N == b.N, "N");
  CHECK_FIELD(same(a.Ts, b.Ts), "Ts");
  CHECK_FIELD(same(a.sample_period, b.sample_period), "sample_period");
  CHECK_FIELD(a.integrator.scheme == b.integrator.scheme, "integrator.scheme");
  CHECK_FIELD(a.integrator.stages == b.integrator.stages, "integrator.stages");
  CHECK_FIELD(a.integrator.steps == b.integrator.steps, "integrator.steps");
  CHECK_FIELD(a.integrator.newton_iterations == b.integrator.newton_iterations, "integrator.newton_iterations");
  CHECK_FIELD(same(a.cost.Vx, b.cost.Vx), "cost.Vx");
  CHECK_FIELD(same(a.cost.Vu, b.cost.Vu), "cost.Vu");
  CHECK_FIELD(a.cost.outputs == b.cost.outputs, "cost.outputs");
  CHECK_FIELD(same(a.cost.W, b.cost.W), "cost.W");
  CHECK_FIELD(same(a.cost.yref, b.cost.yref), "cost.yref");
  CHECK_FIELD(same(a.cost.Vx_N, b.cost.Vx_N), "cost.Vx_N");
  CHECK_FIELD(a.cost.outputs_N == b.cost.outputs_N, "cost.outputs_N");
  CHECK_FIELD(same(a.cost.W_N, b.cost.W_N), "cost.W_N");
  CHECK_FIELD(same(a.cost.yref_N, b.cost.yref_N), "cost.yref_N");
  CHECK_FIELD(same(a.constraints.x, b.constraints.x), "constraints.x");
  CHECK_FIELD(same(a.constraints.u, b.constraints.u), "constraints.u");
  CHECK_FIELD(same(a.constraints.D, b.constraints.D), "constraints.D");
  CHECK_FIELD(same(a.constraints.lower_D, b.constraints.lower_D), "constraints.lower_D");
  CHECK_FIELD(same(a.constraints.upper_D, b.constraints.upper_D), "constraints.upper_D");
  CHECK_FIELD(same(a.constraints.x_N, b.constraints.x_N), "constraints.x_N");
  CHECK_FIELD(a.options.mode == b.options.mode, "options.mode");
  CHECK_FIELD(a.options.max_sqp_iterations == b.options.max_sqp_iterations, "options.max_sqp_iterations");
  CHECK_FIELD(same(a.options.sqp_tolerance, b.options.sqp_tolerance), "options.sqp_tolerance");
  CHECK_FIELD(a.options.max_qp_iterations == b.options.max_qp_iterations, "options.max_qp_iterations");
  CHECK_FIELD(same(a.options.hessian_regularization, b.options.hessian_regularization), "options.hessian_regularization");
  CHECK_FIELD(same(a.x_init, b.x_init), "x_init");
  CHECK_FIELD(same(a.u_init, b.u_init), "u_init");
#undef CHECK_FIELD
  return ::testing::AssertionSuccess();
}

OcpDefinition round_trip(const OcpDefinition& d, int indent = 2) {
  OcpDefinition out;
  std::string err;
  EXPECT_TRUE(from_json(to_json(d, indent), out, &err)) << err;
  return out;
}

/// Parses `text` as an OcpDefinition, expecting failure; returns the error.
std::string def_error(const std::string& text) {
  OcpDefinition d;
  std::string err;
  EXPECT_FALSE(from_json(text, d, &err)) << "accepted: " << text;
  return err;
}

bool starts_with(const std::string& s, const std::string& p) { return s.rfind(p, 0) == 0; }

}  // namespace

TEST(Json, BenchmarkProblemsRoundTripExactly) {
  for (int indent : {2, -1}) {
    const OcpDefinition d = pb::delta_robot(IntegratorScheme::SINGLE_NEWTON, 3, 2, {0.05, -0.03, -0.6});
    EXPECT_TRUE(same_def(round_trip(d, indent), d));
    for (int nm = 3; nm <= 5; ++nm) EXPECT_TRUE(same_def(round_trip(pb::chain(nm), indent), pb::chain(nm)));
  }
}

TEST(Json, AwkwardValuesRoundTripExactly) {
  OcpDefinition d = pb::delta_robot(IntegratorScheme::STANDARD, 2, 7);
  d.Ts = 0.1 + 0.2;  // 0.30000000000000004
  d.model_parameters = {1e-300, 4.9e-324, std::numeric_limits<double>::max(), -0.0, 1.0 / 3.0, kNaN, kInf, -kInf};
  d.cost.Vx = Matrix(0, 18);           // 0 x c: only the {rows, cols, data} form is exact
  d.cost.Vu = Matrix(2, 3);
  d.cost.Vu.data.pop_back();           // inconsistent data is kept for the validator to report
  d.cost.W = Matrix(1, 1, 2.5);
  d.cost.W_N = Matrix::diagonal({1.0, kNaN, 0.0});
  d.cost.W_N(0, 1) = -0.0;             // not diagonal bitwise: written as nested arrays
  d.constraints.D = Matrix(3, 0);
  d.constraints.lower_D = {-kInf};
  d.x_init = {kNaN, -kInf};
  d.options.mode = SolverMode::SQP;
  d.integrator.scheme = static_cast<IntegratorScheme>(42);  // unnamed enum values are kept
  d.id = "quote\" backslash\\ tab\t unicode \xc3\xa9";
  EXPECT_TRUE(same_def(round_trip(d), d));
  EXPECT_TRUE(same_def(round_trip(d, -1), d));
}

TEST(Json, ExampleFilesEqualTheBenchmarkProblems) {
  const struct { const char* file; OcpDefinition def; } cases[] = {
      {"delta_robot.json", pb::delta_robot(IntegratorScheme::EXACT_LIFTED, 4, 1)},
      {"chain4.json", pb::chain(4)},
  };
  for (const auto& c : cases) {
    std::string text, err;
    ASSERT_TRUE(read_text_file(std::string(LIFTMPC_EXAMPLES_DIR) + "/" + c.file, &text, &err)) << err;
    OcpDefinition d;
    ASSERT_TRUE(from_json(text, d, &err)) << c.file << ": " << err;
    EXPECT_TRUE(same_def(d, c.def)) << c.file << " (regenerate with liftmpc_ocp_examples)";
    const OcpCheck chk = check_ocp(d);
    EXPECT_TRUE(chk.ok()) << c.file << ": " << format_errors(chk.errors);
  }
  std::string err;
  EXPECT_FALSE(read_text_file("/nonexistent/x.json", nullptr, &err));
  EXPECT_NE(err.find("cannot open"), std::string::npos);
}

TEST(Json, WrittenFormIsReadable) {
  const std::string s = to_json(pb::delta_robot(IntegratorScheme::SIMPLIFIED_NEWTON, 4, 1));
  EXPECT_NE(s.find("\"scheme\": \"simplified\""), std::string::npos);
  EXPECT_NE(s.find("\"W\": {\n      \"diag\": [10000.0, 10000.0, 10000.0, 0.1"), std::string::npos) << s;
  EXPECT_NE(s.find("\"mode\": \"rti\""), std::string::npos);
  const std::string c = to_json(pb::chain(3));
  EXPECT_NE(c.find("\"upper\": [\"inf\", \"inf\"]"), std::string::npos);
}

TEST(Json, ThreeMatrixFormsReadTheSameMatrix) {
  const std::string base = R"({"id":"a","model":"pendulum","cost":{"W":)";
  const char* forms[] = {R"([[1, 0], [0, 2]])", R"({"rows": 2, "cols": 2, "data": [1, 0, 0, 2]})",
                         R"({"diag": [1, 2]})"};
  for (const char* f : forms) {
    OcpDefinition d;
    std::string err;
    ASSERT_TRUE(from_json(base + f + "}}", d, &err)) << f << ": " << err;
    EXPECT_TRUE(same(d.cost.W, Matrix::diagonal({1, 2}))) << f;
    EXPECT_EQ(d.N, OcpDefinition{}.N);  // missing keys keep the defaults
  }
  OcpDefinition d;
  std::string err;
  ASSERT_TRUE(from_json(R"({"cost": {"W": []}})", d, &err)) << err;
  EXPECT_TRUE(d.cost.W.empty());
}

TEST(Json, UnknownKeysAreErrorsNamingTheKey) {
  EXPECT_TRUE(starts_with(def_error(R"({"id": "a", "Nn": 3})"), "Nn: unknown key")) << def_error(R"({"Nn": 3})");
  EXPECT_TRUE(starts_with(def_error(R"({"integrator": {"stage": 3}})"), "integrator.stage: unknown key"));
  const std::string e = def_error(R"({"cost": {"Wx": [[1]]}})");
  EXPECT_TRUE(starts_with(e, "cost.Wx: unknown key")) << e;
  EXPECT_NE(e.find("W_N"), std::string::npos) << e;  // lists the expected keys
  EXPECT_TRUE(starts_with(def_error(R"({"constraints": {"u": {"idx": [0], "lowr": [1]}}})"),
                          "constraints.u.lowr: unknown key"));
  EXPECT_TRUE(starts_with(def_error(R"({"cost": {"W": {"diag": [1], "rows": 1}}})"), "cost.W.rows: unknown key"));
}

TEST(Json, WrongTypesAreErrorsNamingThePath) {
  EXPECT_TRUE(starts_with(def_error(R"({"N": "20"})"), "N: expected a 32-bit integer, got string"));
  EXPECT_TRUE(starts_with(def_error(R"({"N": 20.5})"), "N: expected a 32-bit integer"));
  EXPECT_TRUE(starts_with(def_error(R"({"N": 1e12})"), "N: expected a 32-bit integer"));
  EXPECT_TRUE(starts_with(def_error(R"({"N": 10000000000})"), "N: out of range"));
  EXPECT_TRUE(starts_with(def_error(R"({"Ts": true})"), "Ts: expected a number"));
  EXPECT_TRUE(starts_with(def_error(R"({"Ts": "infinity"})"), "Ts: expected a number"));
  EXPECT_TRUE(starts_with(def_error(R"({"cost": {"W": {"rows": 2, "cols": 2, "data": [1, 0, 0, "x"]}}})"),
                          "cost.W.data[3]: expected a number"));
  EXPECT_TRUE(starts_with(def_error(R"({"cost": {"Vx": [[1, 2], [3]]}})"), "cost.Vx[1]: row has 1 values"));
  EXPECT_TRUE(starts_with(def_error(R"({"cost": {"Vx": [[1, 2], [3, null]]}})"), "cost.Vx[1][1]: expected a number"));
  EXPECT_TRUE(starts_with(def_error(R"({"cost": {"W": {"rows": 2, "data": []}}})"), "cost.W.cols: missing"));
  EXPECT_TRUE(starts_with(def_error(R"({"cost": {"W": 3}})"), "cost.W: expected a matrix"));
  EXPECT_TRUE(starts_with(def_error(R"({"cost": {"outputs": ["px", 3]}})"), "cost.outputs[1]: expected a string"));
  EXPECT_TRUE(starts_with(def_error(R"({"constraints": {"x": {"idx": [0.5]}}})"), "constraints.x.idx[0]: expected"));
  EXPECT_TRUE(starts_with(def_error(R"({"x_init": 3})"), "x_init: expected an array"));
  EXPECT_TRUE(starts_with(def_error(R"({"integrator": []})"), "integrator: expected an object"));
  const std::string s = def_error(R"({"integrator": {"scheme": "fast"}})");
  EXPECT_TRUE(starts_with(s, "integrator.scheme: expected one of \"standard\", \"exact\", \"reuse\"")) << s;
  EXPECT_TRUE(starts_with(def_error(R"({"options": {"mode": "RTI"}})"), "options.mode: expected one of"));
  EXPECT_TRUE(starts_with(def_error(R"([1, 2])"), "json: expected an object"));
}

TEST(Json, SyntaxErrorsDuplicatesAndLimits) {
  const std::string e = def_error("{\"N\": 20,\n \"Ts\": }");
  EXPECT_TRUE(starts_with(e, "json: parse error at line 2")) << e;
  EXPECT_TRUE(starts_with(def_error(""), "json: "));
  EXPECT_TRUE(starts_with(def_error(R"({"N": 20, "N": 30})"), "N: duplicate key"));
  EXPECT_TRUE(starts_with(def_error(R"({"cost": {"W": [[1]], "W": [[2]]}})"), "cost.W: duplicate key"));
  EXPECT_TRUE(starts_with(def_error(std::string(200, '[') + std::string(200, ']')), "json: nested deeper"));
  std::string big = R"({"cost": {"W": {"diag": [)";
  for (int i = 0; i < 5000; ++i) big += i ? ",1" : "1";
  EXPECT_TRUE(starts_with(def_error(big + "]}}}"), "cost.W.diag: more than 4096 values"));
  // A failed parse leaves the output untouched.
  OcpDefinition d = pb::chain(3);
  EXPECT_FALSE(from_json(R"({"N": "x"})", d, nullptr));
  EXPECT_EQ(d.id, "chain3");
}

TEST(Json, NumbersBeyondTheDoubleRangeNameTheFieldAndThePosition) {
  // nlohmann's lexer throws out_of_range (no position) on such a number: the reader
  // names the field being read and where the number starts.
  std::string e = def_error("{\"id\": \"a\",\n \"Ts\": 1e400}");
  EXPECT_TRUE(starts_with(e, "Ts: number outside the range of a double")) << e;
  EXPECT_NE(e.find("at line 2, column 8 ('1e400')"), std::string::npos) << e;
  EXPECT_EQ(e.find("json.exception"), std::string::npos) << e;
  e = def_error(R"({"x_init": [0, 1, -2e308, 3]})");
  EXPECT_TRUE(starts_with(e, "x_init[2]: number outside the range of a double")) << e;
  EXPECT_NE(e.find("column 19 ('-2e308')"), std::string::npos) << e;
  e = def_error(R"({"cost": {"Vx": [[1, 2], [3, 1e99999]]}})");
  EXPECT_TRUE(starts_with(e, "cost.Vx[1][1]: number outside the range of a double")) << e;
  // A string holding such a number is not a number token.
  e = def_error(R"({"id": "1e400", "constraints": {"u": {"idx": [0], "lower": [1e400]}}})");
  EXPECT_TRUE(starts_with(e, "constraints.u.lower[0]: number outside")) << e;
  EXPECT_NE(e.find("column 61"), std::string::npos) << e;
  // The largest finite double is read (and the validation decides about it).
  OcpDefinition d;
  std::string err;
  EXPECT_TRUE(from_json(R"({"Ts": 1.7976931348623157e308})", d, &err)) << err;
  EXPECT_EQ(d.Ts, std::numeric_limits<double>::max());
  // Estimates too.
  StateEstimate est;
  EXPECT_FALSE(from_json(R"({"ocp_id": "a", "x0": [1e309]})", est, &err));
  EXPECT_TRUE(starts_with(err, "x0[0]: number outside the range of a double")) << err;
}

TEST(Json, ParsedDefinitionsAreValidatedWithFieldNames) {
  // The JSON layer accepts well-typed nonsense; check_ocp names it.
  OcpDefinition d;
  std::string err;
  ASSERT_TRUE(from_json(R"({"id": "x", "model": "chain", "N": 0, "Ts": "nan",
                           "cost": {"W": {"rows": 3, "cols": 3, "data": [1]}},
                           "constraints": {"u": {"idx": [0], "lower": [3], "upper": [2]}}})",
                        d, &err))
      << err;
  const std::string s = format_errors(check_ocp(d).errors);
  for (const char* f : {"N: ", "Ts: not finite (nan)", "cost.W: data has 1 values", "constraints.u.lower[0]: greater than upper (3 > 2)"})
    EXPECT_NE(s.find(f), std::string::npos) << f << " in " << s;
}

TEST(Json, EstimateSolutionStatusRoundTrip) {
  StateEstimate e;
  e.ocp_id = "delta";
  e.sequence = std::numeric_limits<uint64_t>::max();
  e.stamp_ns = std::numeric_limits<int64_t>::min();
  e.x0 = pb::delta_robot_equilibrium_state();
  e.yref = {0.1, kNaN};
  e.parameters = {1, 2, 3};
  StateEstimate e2;
  std::string err;
  ASSERT_TRUE(from_json(to_json(e), e2, &err)) << err;
  EXPECT_EQ(e2.ocp_id, e.ocp_id);
  EXPECT_EQ(e2.sequence, e.sequence);
  EXPECT_EQ(e2.stamp_ns, e.stamp_ns);
  EXPECT_TRUE(same(e2.x0, e.x0));
  EXPECT_TRUE(same(e2.yref, e.yref));
  EXPECT_TRUE(same(e2.parameters, e.parameters));
  EXPECT_FALSE(from_json(R"({"sequence": -1})", e2, &err));
  EXPECT_TRUE(starts_with(err, "sequence: expected a non-negative integer")) << err;
  EXPECT_FALSE(from_json(R"({"x_0": []})", e2, &err));
  EXPECT_TRUE(starts_with(err, "x_0: unknown key")) << err;

  RtiSolution s;
  s.ocp_id = "delta";
  s.sequence = 7;
  s.stamp_ns = 123456789;
  s.status = SolveStatus::QP_INFEASIBLE;
  s.message = "x0[2]: not finite";
  s.u0 = {1.5, -2.25, 1e-17};
  s.U = {1, 2, 3, 4};
  s.X = {0.1, 0.2};
  s.stats.feedback_us = 41.7;
  s.stats.qp_iterations = 12;
  s.stats.kkt_residual = 3.3e-9;
  RtiSolution s2;
  ASSERT_TRUE(from_json(to_json(s), s2, &err)) << err;
  EXPECT_EQ(s2.status, s.status);
  EXPECT_EQ(s2.message, s.message);
  EXPECT_TRUE(same(s2.u0, s.u0));
  EXPECT_TRUE(same(s2.U, s.U));
  EXPECT_TRUE(same(s2.X, s.X));
  EXPECT_EQ(s2.stats.feedback_us, s.stats.feedback_us);
  EXPECT_EQ(s2.stats.qp_iterations, 12);
  EXPECT_EQ(s2.stats.kkt_residual, s.stats.kkt_residual);
  EXPECT_NE(to_json(s).find("\"QP_INFEASIBLE\""), std::string::npos);
  EXPECT_FALSE(from_json(R"({"status": "OK"})", s2, &err));
  EXPECT_TRUE(starts_with(err, "status: expected one of \"SUCCESS\"")) << err;

  OcpStatus st;
  st.ocp_id = "chain4";
  st.code = OcpStatusCode::REJECTED;
  st.message = "N: must be in 1..2000, got 0";
  st.dims = {18, 0, 3, 5, 21, 18, 15};
  OcpStatus st2;
  ASSERT_TRUE(from_json(to_json(st, 0), st2, &err)) << err;
  EXPECT_EQ(st2.code, st.code);
  EXPECT_EQ(st2.message, st.message);
  EXPECT_EQ(st2.dims.ny, 21);
  EXPECT_EQ(st2.dims.N, 15);
  EXPECT_EQ(st2.dims.np, 5);
  EXPECT_FALSE(from_json(R"({"dims": {"nx": 1, "nq": 2}})", st2, &err));
  EXPECT_TRUE(starts_with(err, "dims.nq: unknown key")) << err;
}
