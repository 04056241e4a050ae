// Validation of OCP definitions and state estimates: every wrong field is
// reported by name with the reason ("cost.W: expected 18x18, got 3x3").
#pragma once

#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "liftmpc/model.hpp"
#include "liftmpc/types.hpp"

namespace liftmpc {

/// Sanity limits (documented in the README).
struct OcpLimits {
  static constexpr int kMaxN = 2000;
  static constexpr int kMaxSteps = 100;
  static constexpr int kMaxNewtonIterations = 100;
  static constexpr int kMaxStages = 4;
  static constexpr double kMaxTs = 1e4;
  static constexpr double kInfinity = 1e20;  ///< |bound| >= this means "no bound"
  /// Upper limit on the solver's memory for one OCP (bytes), from the sizes.
  static constexpr double kMaxMemoryBytes = 2.0e9;
  /// Upper limit on the rows of a least-squares residual (ny, ny_N).
  static constexpr int kMaxCostRows = 1000;
};

struct ValidationError {
  std::string field;   ///< e.g. "cost.W", "constraints.x.lower[2]", "N"
  std::string reason;  ///< e.g. "expected 18x18, got 3x3"
};

/// "field: reason" lines joined by "; ".
std::string format_errors(const std::vector<ValidationError>& errors);

/// The result of checking a definition: the model (when it could be created),
/// the dimensions and every error found.
struct OcpCheck {
  std::vector<ValidationError> errors;
  std::unique_ptr<Model> model;  ///< null when the model could not be created
  OcpDimensions dims;
  bool ok() const { return errors.empty() && model != nullptr; }
};

/// Creates the model from the registry and validates every field against it.
OcpCheck check_ocp(const OcpDefinition& def);

/// Validates an estimate against an accepted OCP's dimensions (ocp_id is not checked).
std::vector<ValidationError> validate_estimate(const StateEstimate& est, const OcpDimensions& dims);

/// ny of the stage / terminal cost of a definition whose model is `info`
/// (linear rows + selected outputs); -1 when the definition is inconsistent.
int cost_ny(const CostDefinition& cost, const ModelInfo& info);
int cost_ny_N(const CostDefinition& cost, const ModelInfo& info);

/// The estimate of the solver's memory (bytes) that check_ocp compares with
/// OcpLimits::kMaxMemoryBytes (nbx: bounded state components, nd: rows of D).
double estimate_memory_bytes(int64_t N, int64_t S, int64_t Ns, int64_t nx, int64_t nz, int64_t nu,
                             int64_t ny, int64_t nbx, int64_t nd);

}  // namespace liftmpc
