#include "scenario.hpp"

#include <cmath>

#include <nlohmann/json.hpp>

namespace liftmpc::cli {

bool load_scenario(const std::string& text, const OcpDefinition& def, Scenario* out, std::string* error) {
  nlohmann::json j;
  try {
    j = nlohmann::json::parse(text);
  } catch (const std::exception& e) {
    *error = std::string("not JSON: ") + e.what();
    return false;
  }
  auto fail = [&](const std::string& m) {
    *error = m;
    return false;
  };
  if (!j.is_object()) return fail("scenario: expected a JSON object with \"targets\"");
  for (const auto& [key, v] : j.items())
    if (key != "description" && key != "duration" && key != "targets")
      return fail("scenario." + key + ": unknown key (known: description, duration, targets)");
  Scenario s;
  if (j.contains("description")) {
    if (!j["description"].is_string()) return fail("scenario.description: expected a string");
    s.description = j["description"].get<std::string>();
  }
  if (j.contains("duration")) {
    if (!j["duration"].is_number() || !(j["duration"].get<double>() > 0) || !std::isfinite(j["duration"].get<double>()))
      return fail("scenario.duration: expected a number > 0 [s]");
    s.duration = j["duration"].get<double>();
  }
  if (!j.contains("targets") || !j["targets"].is_array() || j["targets"].empty())
    return fail("scenario.targets: expected a non-empty array of {\"t\": seconds, \"set\": {NAME: value}}");
  OcpDefinition current = def;
  double t_prev = -1;
  for (std::size_t k = 0; k < j["targets"].size(); ++k) {
    const auto& e = j["targets"][k];
    const std::string at = "scenario.targets[" + std::to_string(k) + "]";
    if (!e.is_object()) return fail(at + ": expected {\"t\": seconds, \"set\": {NAME: value}}");
    for (const auto& [key, v] : e.items())
      if (key != "t" && key != "set") return fail(at + "." + key + ": unknown key (known: t, set)");
    if (!e.contains("t") || !e["t"].is_number()) return fail(at + ".t: expected a number [s]");
    const double t = e["t"].get<double>();
    if (!std::isfinite(t) || t < 0) return fail(at + ".t: must be finite and >= 0, got " + std::to_string(t));
    if (t <= t_prev)
      return fail(at + ".t: " + std::to_string(t) + " is not after the previous entry's " + std::to_string(t_prev));
    t_prev = t;
    if (!e.contains("set") || !e["set"].is_object() || e["set"].empty())
      return fail(at + ".set: expected a non-empty object {NAME: value}");
    ScenarioEntry entry;
    entry.t = t;
    for (const auto& [name, v] : e["set"].items()) {
      if (!v.is_number() || !std::isfinite(v.get<double>()))
        return fail(at + ".set." + name + ": expected a finite number");
      entry.set.emplace_back(name, v.get<double>());
    }
    std::string err;
    if (!client::set_targets(current, entry.set, &err)) return fail(at + ".set: " + err);
    entry.references = current;
    s.entries.push_back(std::move(entry));
  }
  *out = std::move(s);
  return true;
}

}  // namespace liftmpc::cli
