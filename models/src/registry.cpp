// The model registry: an immutable table of (name, info, factory). Thread-safe.
#include "liftmpc/registry.hpp"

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
};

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
    {"delta_robot", &DeltaRobot::make_info, &make<DeltaRobot, 8>},
    {"mass_spring", &MassSpring::make_info, &make<MassSpring, 5>},
    {"pendulum", &Pendulum::make_info, &make<Pendulum, 10>},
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
    if (!std::isfinite(params[i])) return fail(field + ": must be finite, got " + num(params[i]));
    if (pi.kind == ParameterKind::STRUCTURAL && params[i] != std::round(params[i]))
      return fail(field + ": must be an integer, got " + num(params[i]));
    if (params[i] < pi.lower || params[i] > pi.upper)
      return fail(field + ": must be in [" + num(pi.lower) + ", " + num(pi.upper) + "], got " + num(params[i]));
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
