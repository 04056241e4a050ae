// JSON forms of the plain liftmpc structs (format: docs/ocp.md, "JSON format").
//
// - Driven by the field descriptions of liftmpc/types.hpp (docs/architecture.md):
//   every struct field has a key of the same name; a missing key keeps the
//   struct's default; an unknown key, a duplicate key or a value of the wrong
//   type is an error that names the key path (e.g. "cost.W.data[3]: expected a
//   number, got string").
// - Matrices are read from {"rows": r, "cols": c, "data": [row-major values]},
//   from nested arrays [[row 0], [row 1], ...] or, for a square diagonal matrix,
//   from {"diag": [...]}. They are written as nested arrays, as {"diag": ...}
//   when square and diagonal, and as {"rows","cols","data"} when that is the
//   only exact form (0 x c shapes, data of the wrong size).
// - Doubles are written in the shortest form that reads back to the same bits;
//   +inf, -inf and nan (which JSON lacks) are the strings "inf", "-inf", "nan".
//   to_json -> from_json is an exact round trip.
// - Enums are strings: schemes "standard", "exact", "reuse", "simplified",
//   "single"; modes "rti", "sqp"; statuses as in to_string() ("SUCCESS", ...).
//
// The parsing library (nlohmann-json) is an implementation detail, not part of
// this interface. All functions are pure and thread-safe.
#pragma once

#include <string>

#include "liftmpc/types.hpp"

namespace liftmpc {

std::string to_json(const OcpDefinition& def, int indent = 2);
std::string to_json(const StateEstimate& est, int indent = 2);
std::string to_json(const RtiSolution& sol, int indent = 2);
std::string to_json(const OcpStatus& status, int indent = 2);
std::string to_json(const ServiceDiagnostics& diagnostics, int indent = 2);

/// Parses `text` into `out` (which is reset to the struct's defaults first).
/// On failure returns false and, when error != nullptr, sets *error to
/// "path: reason" (or "json: ..." for a syntax error, with line and column).
bool from_json(const std::string& text, OcpDefinition& out, std::string* error);
bool from_json(const std::string& text, StateEstimate& out, std::string* error);
bool from_json(const std::string& text, RtiSolution& out, std::string* error);
bool from_json(const std::string& text, OcpStatus& out, std::string* error);

/// Reads a whole file (e.g. an OCP definition) into *text; false and *error on failure.
bool read_text_file(const std::string& path, std::string* text, std::string* error);

}  // namespace liftmpc
