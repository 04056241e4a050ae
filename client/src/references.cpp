// References by name (references.hpp has the rules).
#include "liftmpc/references.hpp"

#include <array>
#include <cmath>
#include <memory>
#include <sstream>

#include <nlohmann/json.hpp>

#include "liftmpc/models/delta_robot.hpp"
#include "liftmpc/registry.hpp"

namespace liftmpc::client {

namespace {

/// The definition's model (compiled by name or carried) with the definition's parameters.
std::unique_ptr<Model> model_of(const OcpDefinition& def, const std::vector<double>& params, std::string* error) {
  const ModelRegistry registry;
  std::string err;
  const auto resolved = registry.resolve(def.model, def.model_definition, &err);
  if (!resolved) {
    *error = err.empty() ? "model: '" + def.model + "' could not be resolved" : err;
    return nullptr;
  }
  auto m = registry.create(*resolved, params, &err);
  if (!m) *error = err.empty() ? "model_parameters: the model could not be created" : err;
  return m;
}

std::string join(const std::vector<std::string>& v) {
  std::string s;
  for (const auto& x : v) s += (s.empty() ? "" : " ") + x;
  return s;
}

std::string num(double v) {
  std::ostringstream s;
  s.precision(12);
  s << v;
  return s.str();
}

/// Names of the linear rows of [Vx Vu] (Vu may be null: the terminal cost).
bool linear_names(const Matrix& Vx, const Matrix* Vu, const ModelInfo& info, const char* prefix, const char* vx_field,
                  std::vector<std::string>* out, std::string* error) {
  auto shape_ok = [](const Matrix& M) { return M.data.size() == static_cast<std::size_t>(M.rows) * M.cols; };
  if (!Vx.empty() && (Vx.cols != info.nx || !shape_ok(Vx))) {
    *error = std::string("cost.") + vx_field + ": expected " + std::to_string(info.nx) + " columns (nx of model '" +
             info.name + "'), got " + std::to_string(Vx.cols);
    return false;
  }
  if (Vu && !Vu->empty() && (Vu->cols != info.nu || !shape_ok(*Vu) || (!Vx.empty() && Vu->rows != Vx.rows))) {
    *error = "cost.Vu: expected " + std::to_string(Vx.empty() ? Vu->rows : Vx.rows) + "x" + std::to_string(info.nu) +
             " (rows of Vx, nu), got " + std::to_string(Vu->rows) + "x" + std::to_string(Vu->cols);
    return false;
  }
  const int rows = !Vx.empty() ? Vx.rows : (Vu ? Vu->rows : 0);
  for (int r = 0; r < rows; ++r) {
    int hits = 0;
    std::string name;
    bool unit = true;
    auto scan = [&](const Matrix& M, const std::vector<std::string>& names) {
      if (M.empty()) return;
      for (int c = 0; c < M.cols; ++c) {
        const double v = M(r, c);
        if (v == 0) continue;
        ++hits;
        if (v != 1.0 || c >= static_cast<int>(names.size())) unit = false;
        else name = names[static_cast<std::size_t>(c)];
      }
    };
    scan(Vx, info.state_names);
    if (Vu) scan(*Vu, info.control_names);
    out->push_back(hits == 1 && unit && !name.empty() ? name : std::string(prefix) + std::to_string(r));
  }
  return true;
}

bool is_delta_robot(const OcpDefinition& def) { return def.model == "delta_robot"; }

std::array<double, 3> delta_robot_target(const OcpDefinition& def) {
  if (def.model_parameters.size() >= static_cast<std::size_t>(DeltaRobot::NP))
    return {def.model_parameters[DeltaRobot::PREF_X], def.model_parameters[DeltaRobot::PREF_Y],
            def.model_parameters[DeltaRobot::PREF_Z]};
  const auto info = DeltaRobot::make_info();
  return {info.parameters[DeltaRobot::PREF_X].default_value, info.parameters[DeltaRobot::PREF_Y].default_value,
          info.parameters[DeltaRobot::PREF_Z].default_value};
}

std::string fmt3(const std::array<double, 3>& p) {
  return "(" + num(p[0]) + ", " + num(p[1]) + ", " + num(p[2]) + ")";
}

/// The delta robot's references for target position p: p_ref = p, x* and every cost row.
bool delta_robot_references(OcpDefinition& def, const std::array<double, 3>& p, std::string* error) {
  const auto defaults = DeltaRobot::make_info().default_parameters();
  if (def.model_parameters.size() != defaults.size()) def.model_parameters = defaults;
  for (int i = 0; i < 3; ++i) def.model_parameters[static_cast<std::size_t>(DeltaRobot::PREF_X + i)] = p[i];
  std::vector<double> x;
  std::string err;
  if (!delta_robot_consistent_state(p, def.model_parameters, x, nullptr, /*holding_torque=*/true, &err)) {
    *error = "target (px, py, pz) = " + fmt3(p) + ": " + err;
    return false;
  }
  auto model = model_of(def, def.model_parameters, error);  // checks p_ref against its range too
  if (!model) return false;
  const ModelInfo& info = model->info();
  const std::vector<double> u(static_cast<std::size_t>(info.nu), 0.0);
  std::vector<double> y_out(static_cast<std::size_t>(info.ny()), 0.0);
  model->outputs(x.data(), u.data(), def.model_parameters.data(), y_out.data());
  auto rows = [&](const Matrix& Vx, const std::vector<std::string>& outputs) {
    std::vector<double> y(static_cast<std::size_t>(Vx.rows), 0.0);
    for (int r = 0; r < Vx.rows; ++r)
      for (int k = 0; k < info.nx && k < Vx.cols; ++k) y[static_cast<std::size_t>(r)] += Vx(r, k) * x[static_cast<std::size_t>(k)];
    // u* = 0: the Vu part adds nothing.
    for (const auto& o : outputs) {
      const int i = info.output_index(o);
      y.push_back(i >= 0 ? y_out[static_cast<std::size_t>(i)] : 0.0);
    }
    return y;
  };
  CostDefinition& c = def.cost;
  const std::vector<double> stage = rows(c.Vx.empty() ? Matrix(c.Vu.rows, info.nx) : c.Vx, c.outputs);
  const std::vector<double> term = rows(c.Vx_N, c.outputs_N);
  const std::size_t ny = stage.size();
  if (ny > 0 && c.yref.size() > ny && c.yref.size() % ny == 0) {
    for (std::size_t k = 0; k < c.yref.size() / ny; ++k)
      std::copy(stage.begin(), stage.end(), c.yref.begin() + static_cast<std::ptrdiff_t>(k * ny));
  } else {
    c.yref = stage;
  }
  c.yref_N = term;
  return true;
}

}  // namespace

bool cost_row_names(const OcpDefinition& def, CostRowNames* out, std::string* error) {
  auto m = model_of(def, def.model_parameters, error);
  if (!m) return false;
  const ModelInfo& info = m->info();
  CostRowNames r;
  if (!linear_names(def.cost.Vx, &def.cost.Vu, info, "y", "Vx", &r.y, error) ||
      !linear_names(def.cost.Vx_N, nullptr, info, "yN", "Vx_N", &r.y_N, error))
    return false;
  r.y.insert(r.y.end(), def.cost.outputs.begin(), def.cost.outputs.end());
  r.y_N.insert(r.y_N.end(), def.cost.outputs_N.begin(), def.cost.outputs_N.end());
  *out = std::move(r);
  return true;
}

bool parse_targets(const std::string& text, Targets* out, std::string* error) {
  Targets t;
  std::stringstream ss(text);
  std::string item;
  const auto trim = [](const std::string& s) {
    const auto b = s.find_first_not_of(" \t"), e = s.find_last_not_of(" \t");
    return b == std::string::npos ? std::string() : s.substr(b, e - b + 1);
  };
  while (std::getline(ss, item, ',')) {
    const auto eq = item.find('=');
    const std::string name = trim(eq == std::string::npos ? item : item.substr(0, eq));
    const std::string value = eq == std::string::npos ? "" : trim(item.substr(eq + 1));
    if (eq == std::string::npos || name.empty()) {
      *error = "--set: '" + item + "': expected NAME=VALUE";
      return false;
    }
    std::size_t used = 0;
    double v = 0;
    try {
      v = std::stod(value, &used);
    } catch (const std::exception&) {
      used = 0;
    }
    if (value.empty() || used != value.size() || !std::isfinite(v)) {
      *error = "--set " + name + ": '" + value + "' is not a finite number";
      return false;
    }
    t.emplace_back(name, v);
  }
  if (t.empty()) {
    *error = "--set: no NAME=VALUE given";
    return false;
  }
  *out = std::move(t);
  return true;
}

bool set_targets(OcpDefinition& def, const Targets& targets, std::string* error) {
  CostRowNames names;
  if (!cost_row_names(def, &names, error)) return false;
  OcpDefinition d = def;  // applied to a copy: nothing changes on an error
  const std::size_t ny = names.y.size(), nyN = names.y_N.size();
  const auto is_position = [&](const std::string& n) {
    return is_delta_robot(d) && (n == "px" || n == "py" || n == "pz");
  };
  // Delta robot: the position target first, everything it implies.
  if (is_delta_robot(d)) {
    std::array<double, 3> p = delta_robot_target(d);
    bool moved = false;
    for (const auto& [n, v] : targets) {
      if (!is_position(n)) continue;
      p[static_cast<std::size_t>(n[1] - 'x')] = v;
      moved = true;
    }
    if (moved && !delta_robot_references(d, p, error)) return false;
  }
  if (d.cost.yref.empty()) d.cost.yref.assign(ny, 0.0);
  if (d.cost.yref_N.empty()) d.cost.yref_N.assign(nyN, 0.0);
  if (ny == 0 || d.cost.yref.size() % ny != 0) {
    *error = "cost.yref: " + std::to_string(d.cost.yref.size()) + " values, expected ny = " + std::to_string(ny) +
             " or a multiple (per stage)";
    return false;
  }
  if (d.cost.yref_N.size() != nyN) {
    *error = "cost.yref_N: " + std::to_string(d.cost.yref_N.size()) + " values, expected ny_N = " + std::to_string(nyN);
    return false;
  }
  for (const auto& [n, v] : targets) {
    if (is_position(n)) continue;  // done above
    bool found = false;
    for (std::size_t r = 0; r < ny; ++r)
      if (names.y[r] == n) {
        for (std::size_t k = r; k < d.cost.yref.size(); k += ny) d.cost.yref[k] = v;
        found = true;
      }
    for (std::size_t r = 0; r < nyN; ++r)
      if (names.y_N[r] == n) {
        d.cost.yref_N[r] = v;
        found = true;
      }
    if (!found) {
      *error = "--set " + n + ": no cost row of ocp '" + d.id + "' is named '" + n + "' (rows: " + join(names.y) +
               "; terminal rows: " + join(names.y_N) + ")";
      return false;
    }
  }
  def = std::move(d);
  return true;
}

bool set_model_parameters(OcpDefinition& def, const std::vector<double>& params, std::string* error) {
  auto m = model_of(def, {}, error);
  if (!m) return false;
  const ModelInfo info = m->info();
  if (static_cast<int>(params.size()) != info.np()) {
    *error = "model_parameters: " + std::to_string(params.size()) + " values, model '" + info.name + "' has " +
             std::to_string(info.np()) + " (" + [&] {
               std::vector<std::string> n;
               for (const auto& p : info.parameters) n.push_back(p.name);
               return join(n);
             }() + ")";
    return false;
  }
  OcpDefinition d = def;
  if (d.model_parameters.size() != params.size()) d.model_parameters = info.default_parameters();
  for (int i = 0; i < info.np(); ++i)
    if (info.parameters[static_cast<std::size_t>(i)].kind == ParameterKind::PHYSICAL)
      d.model_parameters[static_cast<std::size_t>(i)] = params[static_cast<std::size_t>(i)];
  if (!model_of(d, d.model_parameters, error)) return false;  // the parameter table's ranges
  if (is_delta_robot(d)) {
    if (!delta_robot_references(d, delta_robot_target(d), error)) return false;
    if (d.x_init.size() == static_cast<std::size_t>(DeltaRobot::kNx)) {
      const std::array<double, 3> p0 = {d.x_init[3], d.x_init[4], d.x_init[5]};
      std::vector<double> x;
      std::string err;
      if (!delta_robot_consistent_state(p0, d.model_parameters, x, nullptr, /*holding_torque=*/true, &err)) {
        *error = "x_init: at rest at " + fmt3(p0) + " with the new parameters: " + err;
        return false;
      }
      d.x_init = x;
    }
  }
  def = std::move(d);
  return true;
}

bool read_fit_parameters(const std::string& text, const OcpDefinition& def, std::vector<double>* params,
                         std::string* error) {
  nlohmann::json j;
  try {
    j = nlohmann::json::parse(text);
  } catch (const std::exception& e) {
    *error = std::string("not JSON: ") + e.what();
    return false;
  }
  if (!j.is_object()) {
    *error = "expected a JSON object (a liftmpc-fit FIT.json)";
    return false;
  }
  auto m = model_of(def, def.model_parameters, error);
  if (!m) return false;
  const ModelInfo& info = m->info();
  if (j.contains("model") && j["model"].is_string() && !def.model.empty() && j["model"].get<std::string>() != def.model) {
    *error = "model: the fit is of model '" + j["model"].get<std::string>() + "', the definition's is '" + def.model + "'";
    return false;
  }
  std::vector<double> p = def.model_parameters.size() == static_cast<std::size_t>(info.np())
                              ? def.model_parameters
                              : info.default_parameters();
  if (j.contains("model_parameters")) {
    const auto& a = j["model_parameters"];
    if (!a.is_array() || a.size() != static_cast<std::size_t>(info.np())) {
      *error = "model_parameters: expected an array of " + std::to_string(info.np()) + " numbers (model '" +
               info.name + "')";
      return false;
    }
    for (std::size_t i = 0; i < a.size(); ++i) {
      if (!a[i].is_number()) {
        *error = "model_parameters[" + std::to_string(i) + "]: expected a number";
        return false;
      }
      p[i] = a[i].get<double>();
    }
  } else if (j.contains("parameters") && j["parameters"].is_object()) {
    for (const auto& [name, v] : j["parameters"].items()) {
      const int i = info.parameter_index(name);
      if (i < 0) {
        std::vector<std::string> n;
        for (const auto& pi : info.parameters) n.push_back(pi.name);
        *error = "parameters." + name + ": model '" + info.name + "' has no such parameter (known: " + join(n) + ")";
        return false;
      }
      if (!v.is_number()) {
        *error = "parameters." + name + ": expected a number";
        return false;
      }
      p[static_cast<std::size_t>(i)] = v.get<double>();
    }
  } else {
    *error = "expected \"model_parameters\": [values] or \"parameters\": {name: value}";
    return false;
  }
  *params = std::move(p);
  return true;
}

bool reference_state(const OcpDefinition& def, std::vector<double>* x, std::string* error) {
  if (!is_delta_robot(def)) {
    *error = "reference_state: model '" + def.model + "' defines no reference state (only delta_robot)";
    return false;
  }
  const std::array<double, 3> p = delta_robot_target(def);
  std::vector<double> params = def.model_parameters;
  if (params.size() != static_cast<std::size_t>(DeltaRobot::NP)) params = DeltaRobot::make_info().default_parameters();
  std::string err;
  if (!delta_robot_consistent_state(p, params, *x, nullptr, /*holding_torque=*/true, &err)) {
    *error = "p_ref " + fmt3(p) + ": " + err;
    return false;
  }
  return true;
}

void copy_references(const OcpDefinition& def, StateEstimate* est) {
  est->yref = def.cost.yref;
  est->yref_N = def.cost.yref_N;
  est->parameters = def.model_parameters;
}

}  // namespace liftmpc::client
