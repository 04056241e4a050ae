// The model registry: an immutable table of (name, info, factory). Thread-safe.
#include "liftmpc/registry.hpp"

#include <array>
#include <cmath>
#include <charconv>

#include "liftmpc/expression/expression_model.hpp"
#include "liftmpc/model_adapter.hpp"
#include "liftmpc/models/chain.hpp"
#include "liftmpc/models/delta_robot.hpp"
#include "liftmpc/models/mass_spring.hpp"
#include "liftmpc/models/pendulum.hpp"

namespace liftmpc {

namespace {

struct Entry {
  const char* name;
  ModelInfo (*info)(const double* p);
  std::unique_ptr<Model> (*create)(const std::vector<double>& p);
  /// configuration_problem's rule (p: np values), or nullptr.
  std::string (*configuration)(const std::vector<double>& p, const double* x) = nullptr;
};

std::string num(double v);

std::string delta_robot_configuration(const std::vector<double>& p, const double* x) {
  const double l = p[DeltaRobot::L], l_arm = p[DeltaRobot::L_ARM];
  const std::string geometry = "l = " + num(l) + ", l_arm = " + num(l_arm);
  const std::array<double, 3> ref = {p[DeltaRobot::PREF_X], p[DeltaRobot::PREF_Y], p[DeltaRobot::PREF_Z]};
  std::array<double, 3> theta{};
  std::string err;
  if (!delta_robot_ik(ref, p, theta, &err))
    return "model_parameters: the reference p_ref = (" + num(ref[0]) + ", " + num(ref[1]) + ", " + num(ref[2]) +
           ") admits no consistent configuration with " + geometry + " (" + err +
           "); at theta = 0 the nacelle hangs at p_z = -sqrt(l^2 - l_arm^2)";
  if (x == nullptr) return "";
  for (int k = 0; k < 3; ++k) {
    // Elbow e_k and c_k = |p - e_k|^2 - l^2 (spec delta-robot.md, "Geometry").
    const double ct = std::cos(x[k]), st = std::sin(x[k]);
    const double e[3] = {l_arm * delta_robot_detail::kCosAlpha[k] * ct, l_arm * delta_robot_detail::kSinAlpha[k] * ct,
                         l_arm * st};
    double d2 = 0;
    for (int i = 0; i < 3; ++i) d2 += (x[3 + i] - e[i]) * (x[3 + i] - e[i]);
    const double c = d2 - l * l;
    if (!(std::abs(c) <= 1e-3 * l * l))
      return "x_init: not a consistent configuration of the delta robot with " + geometry + ": |p - e_" +
             std::to_string(k + 1) + "| = " + num(std::sqrt(d2)) + ", not l (the kinematic chain of arm " +
             std::to_string(k + 1) + " does not close; x_init must be a pose of this geometry)";
  }
  return "";
}

std::string pendulum_configuration(const std::vector<double>& p, const double* x) {
  if (x == nullptr) return "";
  const double L = p[Pendulum::LENGTH];
  const double r2 = x[0] * x[0] + x[1] * x[1];
  if (!(std::abs(r2 - L * L) <= 1e-3 * L * L))
    return "x_init: not a consistent configuration of the pendulum with L = " + num(L) + ": |(px, py)| = " +
           num(std::sqrt(r2)) + ", not L (the rod's length)";
  return "";
}

// Jet strides, chosen by measurement (residual_jacobian, Release -O3 -march=native, AMD EPYC
// 2 vCPU, median of 15 x 2000 calls): delta robot (42 columns) S=8 0.82 us, S=4 3.4 us,
// S=14 13.5-14.3 us, S=16 3.5-4.8 us, S=21 15.6 us (Jet sizes that are not a multiple of the
// SIMD width are much slower here); chain nm=4 (39 columns) S=16 0.46 us, S=8 0.48 us,
// S=13 0.68 us; pendulum (10 columns) S=10 0.050 us, S=8 0.055 us.
template <class F, int Stride>
std::unique_ptr<Model> make(const std::vector<double>& p) {
  return std::make_unique<ModelAdapter<F, Stride>>(p);
}

// Sorted by name.
const Entry kModels[] = {
    {"chain", &Chain::make_info, &make<Chain, 16>},
    {"delta_robot", &DeltaRobot::make_info, &make<DeltaRobot, 8>, &delta_robot_configuration},
    {"mass_spring", &MassSpring::make_info, &make<MassSpring, 5>},
    {"pendulum", &Pendulum::make_info, &make<Pendulum, 10>, &pendulum_configuration},
};

const Entry* find(const std::string& name) {
  for (const auto& e : kModels)
    if (name == e.name) return &e;
  return nullptr;
}

// Shortest representation that reads back exactly (e.g. -0.6, not -0.59999999999999998).
std::string num(double v) {
  char buf[64];
  const auto r = std::to_chars(buf, buf + sizeof buf, v);
  return std::string(buf, r.ptr);
}

}  // namespace

std::string configuration_problem(const std::string& name, const std::vector<double>& params, const double* x) {
  const Entry* e = find(name);
  if (e == nullptr || e->configuration == nullptr) return "";
  const ModelInfo defaults = e->info(nullptr);
  const std::vector<double> p = params.empty() ? defaults.default_parameters() : params;
  if (static_cast<int>(p.size()) != defaults.np()) return "";  // create_model reports the count
  return e->configuration(p, x);
}

ParameterProblem check_parameter(const ParameterInfo& p, double v) {
  if (!std::isfinite(v)) return ParameterProblem::NOT_FINITE;
  if (p.kind == ParameterKind::STRUCTURAL && v != std::round(v)) return ParameterProblem::NOT_INTEGER;
  if (v < p.lower || v > p.upper) return ParameterProblem::OUT_OF_RANGE;
  return ParameterProblem::NONE;
}

std::vector<std::string> model_names() {
  std::vector<std::string> n;
  for (const auto& e : kModels) n.emplace_back(e.name);
  return n;
}

std::unique_ptr<ModelInfo> model_info(const std::string& name) {
  const Entry* e = find(name);
  if (!e) return nullptr;
  return std::make_unique<ModelInfo>(e->info(nullptr));
}

std::unique_ptr<Model> create_model(const std::string& name, const std::vector<double>& params,
                                    std::string* error) {
  auto fail = [&](const std::string& msg) -> std::unique_ptr<Model> {
    if (error) *error = msg;
    return nullptr;
  };
  const Entry* e = find(name);
  if (!e) {
    std::string known;
    for (const auto& k : kModels) known += (known.empty() ? "" : ", ") + std::string(k.name);
    return fail("model: unknown model '" + name + "' (known: " + known + ")");
  }
  const ModelInfo defaults = e->info(nullptr);
  std::vector<double> p = params.empty() ? defaults.default_parameters() : params;
  if (static_cast<int>(p.size()) != defaults.np())
    return fail("model_parameters: expected " + std::to_string(defaults.np()) + " values for " +
                name + ", got " + std::to_string(p.size()));
  std::string err;
  if (!check_parameters(defaults, p, &err)) return fail(err);
  return e->create(p);
}

bool check_parameters(const ModelInfo& info, const std::vector<double>& params, std::string* error) {
  if (params.empty()) return true;
  auto fail = [&](const std::string& msg) {
    if (error) *error = msg;
    return false;
  };
  if (static_cast<int>(params.size()) != info.np())
    return fail("model_parameters: expected 0 (defaults) or " + std::to_string(info.np()) + " values for " +
                info.name + ", got " + std::to_string(params.size()));
  for (int i = 0; i < info.np(); ++i) {
    const ParameterInfo& pi = info.parameters[i];
    const std::string field = "model_parameters[" + std::to_string(i) + "] (" + pi.name + ")";
    switch (check_parameter(pi, params[i])) {  // the one rule (check_ocp applies it too)
      case ParameterProblem::NONE: break;
      case ParameterProblem::NOT_FINITE: return fail(field + ": must be finite, got " + num(params[i]));
      case ParameterProblem::NOT_INTEGER: return fail(field + ": must be an integer, got " + num(params[i]));
      case ParameterProblem::OUT_OF_RANGE:
        return fail(field + ": must be in [" + num(pi.lower) + ", " + num(pi.upper) + "], got " + num(params[i]));
    }
  }
  return true;
}

std::unique_ptr<ModelRegistry::Resolved> ModelRegistry::resolve(const std::string& name,
                                                                const ModelDefinition& carried,
                                                                std::string* error) const {
  auto fail = [&](const std::string& msg) -> std::unique_ptr<Resolved> {
    if (error) *error = msg;
    return nullptr;
  };
  auto r = std::make_unique<Resolved>();
  if (!name.empty()) {
    if (carried.carried())
      return fail("model_definition: not used with a compiled model: leave 'model' empty to carry a model, "
                  "or leave 'model_definition' empty to use '" + name + "'");
    const Entry* e = find(name);
    if (!e) {
      std::string known;
      for (const auto& k : kModels) known += (known.empty() ? "" : ", ") + std::string(k.name);
      return fail("model: unknown model '" + name + "' (known: " + known +
                  "; or leave it empty and carry the model in model_definition)");
    }
    r->info = e->info(nullptr);
    r->compiled = name;
    return r;
  }
  if (!carried.carried())
    return fail("model: empty: name a compiled model or carry one in model_definition");
  r->program = compile_model(carried, error, limits_, "model_definition");
  if (!r->program) return nullptr;
  r->info = r->program->info;
  return r;
}

std::unique_ptr<Model> ModelRegistry::create(const Resolved& r, const std::vector<double>& params,
                                             std::string* error) const {
  if (r.program) {
    std::string err;
    if (!check_parameters(r.info, params, &err)) {
      if (error) *error = err;
      return nullptr;
    }
    return std::make_unique<ExpressionModel>(r.program, params);
  }
  return create_model(r.compiled, params, error);
}

}  // namespace liftmpc
