// Closed-loop scenario files (docs/client.md, "Scenario files"): time-stamped targets by
// cost-row name for `liftmpc-client closed-loop --ocp FILE.json --scenario SCENARIO.json`.
//
//   {
//     "description": "unicycle: two waypoints",      (optional, printed)
//     "duration": 8.0,                                (optional [s]; --duration otherwise)
//     "targets": [
//       {"t": 0.0, "set": {"x_pos": 1.0, "y_pos": 0.5}},
//       {"t": 4.0, "set": {"x_pos": 2.0, "y_pos": -0.5}}
//     ]
//   }
//
// Entry k applies from its time t_k [s] (>= 0, strictly increasing) until the next one;
// its "set" (NAME: value, names of the definition's cost rows, liftmpc/references.hpp)
// is applied on top of the references in force before it (the definition's, after
// --set, then every earlier entry), so an entry names only what changes. Delta robot:
// px / py / pz move p_ref and derive every dependent reference.
#pragma once

#include <string>
#include <vector>

#include "liftmpc/references.hpp"
#include "liftmpc/types.hpp"

namespace liftmpc::cli {

struct ScenarioEntry {
  double t = 0;                ///< [s]
  client::Targets set;         ///< NAME=value, in file order
  OcpDefinition references;    ///< the definition with every target up to this entry applied
};

struct Scenario {
  std::string description;
  double duration = 0;         ///< [s]; 0 = not given
  std::vector<ScenarioEntry> entries;
};

/// Parses the scenario text and applies its entries to copies of `def` (which already
/// carries the --set targets). False + *error "scenario.targets[2].set.x_poz: ..." or a
/// JSON error with its position.
bool load_scenario(const std::string& text, const OcpDefinition& def, Scenario* out, std::string* error);

}  // namespace liftmpc::cli
