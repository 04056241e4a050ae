// Bad expression definitions: each rejected with the field, the place and the reason.
#include <gtest/gtest.h>

#include <cmath>

#include "liftmpc/expression/expression_model.hpp"
#include "liftmpc/expression/reference_models.hpp"

using namespace liftmpc;

namespace {

ModelDefinition small() {
  ModelDefinition d;
  d.states = {"x", "v"};
  d.algebraic_states = {"w"};
  d.controls = {"u"};
  d.parameters = {"k"};
  d.parameter_defaults = {2.0};
  d.parameter_lower = {0.0};
  d.parameter_upper = {10.0};
  d.parameter_kinds = {"physical"};
  d.parameter_docs = {"stiffness"};
  d.form = "implicit";
  d.equations = {"der(x) - v", "der(v) = -k*x + w + u", "w - 0.1*v"};
  d.outputs = {"pos = x", "force = u"};
  return d;
}

std::string error_of(const ModelDefinition& d, const ExpressionLimits& lim = {}) {
  std::string err;
  auto p = compile_model(d, &err, lim);
  if (p) return "(accepted)";
  return err;
}

TEST(ExpressionErrors, SmallModelCompiles) {
  std::string err;
  auto m = ExpressionModel::create(small(), {}, &err);
  ASSERT_TRUE(m) << err;
  EXPECT_EQ(m->info().output_uses_u, (std::vector<bool>{false, true}));
}

TEST(ExpressionErrors, SyntaxErrorsNameEquationColumnAndExpectation) {
  auto d = small();
  d.equations[1] = "der(v) = -k*x + (w + u";
  EXPECT_EQ(error_of(d), "model_definition.equations[1]: column 23: expected ')' to close '(' at column 17, got end of expression");
  d.equations[1] = "der(v) - k*";
  EXPECT_EQ(error_of(d), "model_definition.equations[1]: column 12: expected a number, a name, '(' or '-', got end of expression");
  d.equations[1] = "der(v) - k x";
  EXPECT_EQ(error_of(d), "model_definition.equations[1]: column 12: expected an operator (+ - * / ^) or the end, got 'x'");
  d.equations[1] = "der(v) - 2k";
  EXPECT_EQ(error_of(d), "model_definition.equations[1]: column 11: expected an operator after the number, got 'k'");
  d.equations[1] = "der(v) - 1e";
  EXPECT_EQ(error_of(d), "model_definition.equations[1]: column 12: expected the digits of an exponent, got end of expression");
  d.equations[1] = "der(v) - 1e999";
  EXPECT_EQ(error_of(d), "model_definition.equations[1]: column 10: number '1e999' is out of range");
  d.equations[1] = "der(v) - atan2(x)";
  EXPECT_EQ(error_of(d), "model_definition.equations[1]: column 10: atan2() takes 2 arguments, got 1");
  d.equations[1] = "der(v) - sin x";
  EXPECT_EQ(error_of(d), "model_definition.equations[1]: column 14: expected '(' after function sin, got 'x'");
  d.equations[1] = "der(v) - $";
  EXPECT_EQ(error_of(d), "model_definition.equations[1]: column 10: expected a number, a name, '(' or '-', got '$'");
  d.equations[1] = "der(v) - x = u = w";
  EXPECT_EQ(error_of(d), "model_definition.equations[1]: column 16: expected an operator (+ - * / ^) or the end, got '='");
}

TEST(ExpressionErrors, UnknownNamesListTheKnownOnes) {
  auto d = small();
  d.equations[1] = "der(v) + k*y";
  EXPECT_EQ(error_of(d), "model_definition.equations[1]: column 12: unknown name 'y' (known: x, v, w, u, k, pi)");
  d.equations[1] = "der(v) + foo(x)";
  EXPECT_EQ(error_of(d).substr(0, 77),
            "model_definition.equations[1]: column 10: unknown function 'foo' (functions: ");
  d.equations[1] = "der(v) + k(x)";
  EXPECT_EQ(error_of(d), "model_definition.equations[1]: column 10: 'k' is a parameter, not a function");
}

TEST(ExpressionErrors, DeclaredTwiceAndReserved) {
  auto d = small();
  d.controls = {"x"};
  EXPECT_EQ(error_of(d), "model_definition.controls[0]: 'x' is declared twice (first as model_definition.states[0])");
  d = small();
  d.parameters[0] = "w";
  EXPECT_EQ(error_of(d), "model_definition.parameters[0]: 'w' is declared twice (first as model_definition.algebraic_states[0])");
  d = small();
  d.states[1] = "sin";
  EXPECT_EQ(error_of(d), "model_definition.states[1]: 'sin' is reserved (a function or constant of the language)");
  d = small();
  d.states[1] = "2v";
  EXPECT_EQ(error_of(d), "model_definition.states[1]: '2v' is not a valid name (a letter or '_', then letters, digits, '_')");
  d = small();
  d.outputs[1] = "pos = u";
  EXPECT_EQ(error_of(d), "model_definition.outputs[1]: output 'pos' is declared twice");
  d = small();
  d.definitions = {"k = 2*x"};
  EXPECT_EQ(error_of(d), "model_definition.definitions[0]: 'k' is declared twice (first as model_definition.parameters[0])");
  d.definitions = {"2*x"};
  EXPECT_EQ(error_of(d), "model_definition.definitions[0]: column 1: expected a name, then '=' and an expression, got '2'");
  d.definitions = {"q 2*x"};
  EXPECT_EQ(error_of(d), "model_definition.definitions[0]: column 3: expected '=' after the name 'q', got '2'");
  d.definitions = {"q = q + 1"};
  EXPECT_EQ(error_of(d), "model_definition.definitions[0]: column 5: unknown name 'q' (known: x, v, w, u, k, pi)");
}

TEST(ExpressionErrors, DerOfNonStateAndMisplacedDer) {
  auto d = small();
  d.equations[2] = "der(w) - v";
  EXPECT_EQ(error_of(d), "model_definition.equations[2]: column 5: der() of 'w', which is an algebraic state; der() takes a differential state");
  d.equations[2] = "der(u) - v";
  EXPECT_EQ(error_of(d), "model_definition.equations[2]: column 5: der() of 'u', which is a control; der() takes a differential state");
  d = small();
  d.outputs[0] = "pos = der(x)";
  EXPECT_EQ(error_of(d), "model_definition.outputs[0]: depends on der(); outputs are functions of the states x, controls u and parameters p");
  d = small();
  d.outputs[0] = "pos = w";
  EXPECT_EQ(error_of(d), "model_definition.outputs[0]: depends on an algebraic state; outputs are functions of the states x, controls u and parameters p");
  d = small();
  d.form = "sideways";
  EXPECT_EQ(error_of(d), "model_definition.form: must be \"explicit\" or \"implicit\", got \"sideways\"");
  d.form = "explicit";
  d.equations = {"v", "der(x)", "w - v"};
  EXPECT_EQ(error_of(d), "model_definition.equations[1]: uses der(); in the explicit form equation 1 is the right-hand side F in der(v) = F");
  d.equations = {"v", "x = 1", "w - v"};
  EXPECT_EQ(error_of(d), "model_definition.equations[1]: column 3: '=' is not allowed here (write the expression only)");
}

TEST(ExpressionErrors, EquationCountsAndStructure) {
  auto d = small();
  d.equations.pop_back();
  EXPECT_EQ(error_of(d), "model_definition.equations: expected 3 equations (2 differential + 1 algebraic), got 2");
  d = small();
  d.equations[2] = "v - 1";
  EXPECT_EQ(error_of(d), "(accepted)");  // w still appears in equation 1
  d.equations[1] = "der(v) + k*x";
  EXPECT_EQ(error_of(d), "model_definition.equations: algebraic state 'w' appears in no equation (index > 1 or underdetermined)");
  d = small();
  d.equations[0] = "x - v";
  EXPECT_EQ(error_of(d), "model_definition.equations: der(x) appears in no equation (the DAE must determine every derivative)");
  d = small();
  d.states.clear();
  EXPECT_EQ(error_of(d), "model_definition.states: at least one differential state is required");
}

TEST(ExpressionErrors, Parameters) {
  auto d = small();
  d.parameter_defaults[0] = 11;
  EXPECT_EQ(error_of(d), "model_definition.parameter_defaults[0] (k): 11 is outside the admissible range [0, 10]");
  d.parameter_defaults[0] = NAN;
  EXPECT_EQ(error_of(d), "model_definition.parameter_defaults[0] (k): must be finite, got nan");
  d = small();
  d.parameter_lower[0] = 20;
  EXPECT_EQ(error_of(d), "model_definition.parameter_lower[0]: 20 is above the upper bound 10");
  d = small();
  d.parameter_kinds[0] = "structural";
  EXPECT_EQ(error_of(d), "model_definition.parameter_kinds[0]: must be \"physical\" or \"online\", got \"structural\" (a defined model's dimensions come from its lists)");
  d = small();
  d.parameter_defaults.clear();
  EXPECT_EQ(error_of(d), "model_definition.parameter_defaults: expected 1 values (one per parameter), got 0");
  d = small();
  d.parameter_upper = {1, 2};
  EXPECT_EQ(error_of(d), "model_definition.parameter_upper: expected 1 values (one per parameter, or none), got 2");
  d = small();
  d.parameter_lower.clear();
  d.parameter_upper.clear();
  d.parameter_kinds.clear();
  d.parameter_docs.clear();
  EXPECT_EQ(error_of(d), "(accepted)");
  std::string err;
  EXPECT_FALSE(ExpressionModel::create(small(), {12.0}, &err));
  EXPECT_EQ(err, "model_parameters[0] (k): 12 outside the admissible range [0, 10]");
  EXPECT_FALSE(ExpressionModel::create(small(), {1.0, 2.0}, &err));
  EXPECT_EQ(err, "model_parameters: expected 0 (defaults) or 1 values, got 2");
}

TEST(ExpressionErrors, ConstantsThatAreNotFinite) {
  auto d = small();
  d.equations[2] = "w - v + log(0)";
  EXPECT_EQ(error_of(d), "model_definition.equations[2]: a constant subexpression evaluates to -inf");
  d.equations[2] = "w - v + 1/(1-1)";
  EXPECT_EQ(error_of(d), "model_definition.equations[2]: a constant subexpression evaluates to inf");
}

TEST(ExpressionErrors, LimitsAreNamed) {
  auto d = small();
  ExpressionLimits lim;
  lim.max_string_length = 20;
  d.equations[1] = "der(v) + k*x + w + u + 0";
  EXPECT_EQ(error_of(d, lim), "model_definition.equations[1]: longer than the limit of 20 characters (limits.max_string_length)");
  lim = {};
  lim.max_symbols = 4;
  EXPECT_EQ(error_of(small(), lim), "model_definition: 7 declared names exceed the limit of 4 (limits.max_symbols)");
  lim = {};
  lim.max_depth = 10;
  d = small();
  d.equations[2] = "w - " + std::string(20, '(') + "v" + std::string(20, ')');
  EXPECT_EQ(error_of(d, lim), "model_definition.equations[2]: column 10: nesting deeper than the limit of 10 (limits.max_depth)");
  // A hostile expression nests 100000 deep: refused by the depth limit, no stack overflow.
  d.equations[2] = std::string(3000, '-') + "v";
  lim = {};
  lim.max_string_length = 1 << 20;
  EXPECT_NE(error_of(d, lim).find("(limits.max_depth)"), std::string::npos);
  lim = {};
  lim.max_operations = 10;
  d = small();
  d.equations[2] = "w - v*v*v*v*v*v*v*v";
  EXPECT_EQ(error_of(d, lim), "model_definition.equations[2]: program size exceeds the limit of 10 operations (limits.max_operations)");
  lim = {};
  lim.max_derivative_entries = 10;
  EXPECT_EQ(error_of(delta_robot_definition(), lim),
            "model_definition: the derivative program exceeds the limit of 10 entries (limits.max_derivative_entries)");
}

TEST(ExpressionErrors, CheckAtAPoint) {
  auto d = small();
  d.equations[2] = "w - log(x)";
  std::string err;
  auto m = ExpressionModel::create(d, {}, &err);
  ASSERT_TRUE(m) << err;
  const double x[2] = {-1.0, 0.0}, z = 0, u = 0, k = 2;
  EXPECT_EQ(m->check_at(x, &z, &u, &k, "model_definition", "x_init"),
            "model_definition.equations[2]: evaluates to nan at x_init");
  // An index-2 pendulum-like structure: w only in a differential equation, the algebraic
  // equation has no w -> [f_xdot f_z] singular.
  d = small();
  d.equations[2] = "x - 1";
  m = ExpressionModel::create(d, {}, &err);
  ASSERT_TRUE(m) << err;
  const double x1[2] = {1.0, 0.0};
  EXPECT_EQ(m->check_at(x1, &z, &u, &k, "model_definition", "x_init"),
            "model_definition.equations: the Jacobian with respect to (der(x), z) is singular at x_init (rank 2 of 3; the DAE has index > 1 there, or is underdetermined)");
  EXPECT_EQ(m->check_at(x1, &z, &u, &k, "model_definition", "x_init").empty(), false);
  m = ExpressionModel::create(small(), {}, &err);
  EXPECT_EQ(m->check_at(x1, &z, &u, &k, "model_definition", "x_init"), "");
}

}  // namespace
