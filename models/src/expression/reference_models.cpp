// Expression forms of the compiled models (see reference_models.hpp).
#include "liftmpc/expression/reference_models.hpp"

#include <charconv>

#include "liftmpc/models/chain.hpp"
#include "liftmpc/models/delta_robot.hpp"
#include "liftmpc/models/pendulum.hpp"

namespace liftmpc {

namespace {
std::string num(double v) {
  char buf[64];
  const auto r = std::to_chars(buf, buf + sizeof buf, v);
  return std::string(buf, r.ptr);
}
std::string paren(double v) { return v < 0 ? "(" + num(v) + ")" : num(v); }
void set_parameters(ModelDefinition& d, const std::vector<ParameterInfo>& ps) {
  for (const auto& p : ps) {
    d.parameters.push_back(p.name);
    d.parameter_defaults.push_back(p.default_value);
    d.parameter_lower.push_back(p.lower);
    d.parameter_upper.push_back(p.upper);
    d.parameter_kinds.push_back(p.kind == ParameterKind::ONLINE ? "online" : "physical");
    d.parameter_docs.push_back(p.doc);
  }
}
}  // namespace

ModelDefinition delta_robot_definition() {
  using namespace delta_robot_detail;
  const ModelInfo info = DeltaRobot::make_info(nullptr);
  ModelDefinition d;
  d.name = "delta_robot_expr";
  d.states = info.state_names;
  d.algebraic_states = info.algebraic_names;
  d.controls = info.control_names;
  set_parameters(d, info.parameters);
  d.form = "implicit";
  auto def = [&](const std::string& n, const std::string& e) { d.definitions.push_back(n + " = " + e); };
  for (int k = 0; k < 3; ++k) {
    const std::string K = std::to_string(k + 1), th = "theta" + K, dth = "dtheta" + K;
    const std::string ca = paren(kCosAlpha[k]), sa = paren(kSinAlpha[k]);
    const std::string nca = paren(-kCosAlpha[k]), nsa = paren(-kSinAlpha[k]);
    // R_k a_k and R_k a_k'
    def("rax" + K, "l_arm*(" + ca + "*cos(" + th + "))");
    def("ray" + K, "l_arm*(" + sa + "*cos(" + th + "))");
    def("raz" + K, "l_arm*sin(" + th + ")");
    def("rapx" + K, "l_arm*(" + nca + "*sin(" + th + "))");
    def("rapy" + K, "l_arm*(" + nsa + "*sin(" + th + "))");
    def("rapz" + K, "l_arm*cos(" + th + ")");
    def("dx" + K, "px - rax" + K);
    def("dy" + K, "py - ray" + K);
    def("dz" + K, "pz - raz" + K);
    def("ddx" + K, "vx - rapx" + K + "*" + dth);
    def("ddy" + K, "vy - rapy" + K + "*" + dth);
    def("ddz" + K, "vz - rapz" + K + "*" + dth);
    def("gth" + K, "-2*(dx" + K + "*rapx" + K + " + dy" + K + "*rapy" + K + " + dz" + K + "*rapz" + K + ")");
    def("h" + K, "2*(ddx" + K + "*ddx" + K + " + ddy" + K + "*ddy" + K + " + ddz" + K + "*ddz" + K + ") + 2*" +
                     dth + "*" + dth + "*(dx" + K + "*rax" + K + " + dy" + K + "*ray" + K + " + dz" + K + "*raz" +
                     K + ")");
  }
  const char* q[6] = {"theta1", "theta2", "theta3", "px", "py", "pz"};
  const char* v[6] = {"dtheta1", "dtheta2", "dtheta3", "vx", "vy", "vz"};
  for (int i = 0; i < 6; ++i) d.equations.push_back(std::string("der(") + q[i] + ") - " + v[i]);
  for (int k = 1; k <= 3; ++k) {
    const std::string K = std::to_string(k);
    d.equations.push_back("der(dtheta" + K + ") + (gth" + K + "*z" + K + " - T" + K + ")/J");
  }
  const char* c[3] = {"x", "y", "z"};
  for (int i = 0; i < 3; ++i) {
    std::string s = std::string("der(v") + c[i] + ") + (2*d" + c[i] + "1*z1 + 2*d" + c[i] + "2*z2 + 2*d" + c[i] +
                    "3*z3)/m";
    if (i == 2) s += " + g";
    d.equations.push_back(s);
  }
  for (int k = 1; k <= 3; ++k) {
    const std::string K = std::to_string(k);
    d.equations.push_back("gth" + K + "*der(dtheta" + K + ") + 2*(dx" + K + "*der(vx) + dy" + K + "*der(vy) + dz" +
                          K + "*der(vz)) + h" + K);
  }
  for (int k = 1; k <= 3; ++k) {
    const std::string K = std::to_string(k);
    d.equations.push_back("der(T" + K + ") - dT" + K);
  }
  for (int i = 0; i < 3; ++i)
    d.equations.push_back(std::string("der(I") + std::to_string(i + 1) + ") = p" + c[i] + " - p_ref_" + c[i]);
  for (int i = 0; i < 6; ++i) d.outputs.push_back(std::string(q[i]) + " = " + q[i]);
  for (int k = 1; k <= 3; ++k) {
    const std::string K = std::to_string(k);
    d.outputs.push_back("c" + K + " = dx" + K + "*dx" + K + " + dy" + K + "*dy" + K + " + dz" + K + "*dz" + K + " - l*l");
  }
  return d;
}

ModelDefinition chain_definition(int nm, EquationForm form) {
  const ModelInfo info = Chain::make_info(nullptr);
  ModelDefinition d;
  d.name = "chain_expr";
  const int nmf = nm - 1;
  const char* comp[6] = {"px", "py", "pz", "vx", "vy", "vz"};
  for (int i = 1; i <= nmf; ++i)
    for (int j = 0; j < 6; ++j) d.states.push_back(std::string(comp[j]) + std::to_string(i));
  d.controls = {"ux", "uy", "uz"};
  set_parameters(d, std::vector<ParameterInfo>(info.parameters.begin() + 1, info.parameters.end()));
  d.form = form == EquationForm::EXPLICIT ? "explicit" : "implicit";
  const char* c[3] = {"x", "y", "z"};
  // Link i (0-based) ends at point i+1: d = p_{i+1} - p_i (p_0 = origin), force s d.
  for (int i = 0; i < nmf; ++i) {
    const std::string I = std::to_string(i), P = std::to_string(i + 1), Q = std::to_string(i);
    for (int j = 0; j < 3; ++j)
      d.definitions.push_back(std::string("d") + c[j] + "_" + I + " = " +
                              (i == 0 ? std::string("p") + c[j] + P
                                      : std::string("p") + c[j] + P + " - p" + c[j] + Q));
    d.definitions.push_back("n_" + I + " = sqrt(dx_" + I + "*dx_" + I + " + dy_" + I + "*dy_" + I + " + dz_" + I + "*dz_" + I + ")");
    d.definitions.push_back("s_" + I + " = D*(1 - L/n_" + I + ")");
    for (int j = 0; j < 3; ++j)
      d.definitions.push_back(std::string("F") + c[j] + "_" + I + " = s_" + I + "*d" + c[j] + "_" + I);
  }
  const bool ex = form == EquationForm::EXPLICIT;
  std::vector<std::string> diff, rhs;
  for (int i = 0; i < nmf; ++i) {
    const std::string P = std::to_string(i + 1), I = std::to_string(i), N = std::to_string(i + 1);
    for (int j = 0; j < 3; ++j) {
      const std::string e = std::string("v") + c[j] + P;
      d.equations.push_back(ex ? e : "der(p" + std::string(c[j]) + P + ") - " + e);
    }
    for (int j = 0; j < 3; ++j) {
      std::string e;
      if (i + 1 < nmf) {
        const std::string fl = std::string("(F") + c[j] + "_" + N + " - F" + c[j] + "_" + I + ")/m";
        if (ex) e = j == 2 ? fl + " - g" : fl;
        else e = std::string("der(v") + c[j] + P + ") - " + fl + (j == 2 ? " + g" : "");
      } else {
        e = ex ? std::string("u") + c[j] : std::string("der(v") + c[j] + P + ") - u" + c[j];
      }
      d.equations.push_back(e);
    }
  }
  return d;
}

ModelDefinition pendulum_definition() {
  const ModelInfo info = Pendulum::make_info(nullptr);
  ModelDefinition d;
  d.name = "pendulum_expr";
  d.states = info.state_names;
  d.algebraic_states = info.algebraic_names;
  d.controls = info.control_names;
  set_parameters(d, info.parameters);
  d.form = "implicit";
  d.equations = {
      "der(px) - vx",
      "der(py) - vy",
      "m*der(vx) + 2*px*lambda - F",
      "m*der(vy) + 2*py*lambda + m*g",
      "px*der(vx) + py*der(vy) + vx*vx + vy*vy",
  };
  d.outputs = {"px = px", "py = py", "F = F"};
  return d;
}

}  // namespace liftmpc
