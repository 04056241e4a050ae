// Validation of OCP definitions and state estimates: every wrong field is
// reported by name with the reason ("cost.W: expected 18x18, got 3x3").
#pragma once

#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "liftmpc/limits.hpp"
#include "liftmpc/model.hpp"
#include "liftmpc/types.hpp"

namespace liftmpc {

struct ExpressionLimits;  // liftmpc/expression/expression.hpp

// The limits (OcpLimits, kNoBound, kMaxIdLength) are in liftmpc/limits.hpp.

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
  /// estimate_memory(...).total() of the definition with the default ExecutionOptions
  /// (1 thread, AUTO QP path); 0 when the sizes it needs are invalid.
  double memory_bytes = 0;
  bool ok() const { return errors.empty() && model != nullptr; }
};

/// Creates the model from the registry and validates every field against it.
OcpCheck check_ocp(const OcpDefinition& def);
/// The same with the limits of a carried model's compilation (ModelRegistry(limits)):
/// e.g. `native_code = false` runs its tapes in the interpreter.
OcpCheck check_ocp(const OcpDefinition& def, const ExpressionLimits& limits);

/// Validates an estimate against an accepted OCP's dimensions (ocp_id is not checked).
std::vector<ValidationError> validate_estimate(const StateEstimate& est, const OcpDimensions& dims);

/// ny of the stage / terminal cost of a definition whose model is `info`
/// (linear rows + selected outputs); -1 when the definition is inconsistent.
int cost_ny(const CostDefinition& cost, const ModelInfo& info);
int cost_ny_N(const CostDefinition& cost, const ModelInfo& info);

/// The sizes that decide what an OcpSolver allocates (check_ocp fills them from a definition).
struct MemorySizes {
  int64_t N = 1, S = 1, Ns = 1;            ///< intervals, collocation stages, integration steps
  int64_t nx = 0, nz = 0, nu = 0, np = 0;  ///< the model's dimensions
  int64_t ny = 0, ny_N = 0;                ///< least-squares rows (stage, terminal)
  int64_t nbx = 0, nbx_N = 0, nbu = 0;     ///< bounded components of x (stages 1..N-1), x_N, u
  int64_t nd = 0;                          ///< rows of D
  IntegratorScheme scheme = IntegratorScheme::EXACT_LIFTED;
  int64_t threads = 1;   ///< preparation threads (one integrator workspace each)
  bool riccati = false;  ///< the Riccati interior point QP path (else condensed + dense)
};

/// What an OcpSolver holds after setup, in bytes, by the part that allocates it. Each
/// term counts the allocations of its part's setup (the files named below) from the
/// same sizes, including the allocator's per-block overhead; tests/ocp/
/// test_memory_estimate.cpp compares the total with the heap a real solver holds.
struct MemoryEstimate {
  double shooting = 0;     ///< rti/shooting_memory.cpp: iterate, lifted memories K, K^w, [A B], Q, q
  double integrators = 0;  ///< integrators/integrator.cpp + the scheme's file: one workspace per thread
  double cost = 0;         ///< rti/stage_cost.cpp: weights, references; scratch per thread
  double layout = 0;       ///< rti/ocp_layout.cpp: bounds, D, the constraint rows
  double qp = 0;           ///< rti/condensed_path.cpp + qp/dense_qp.cpp, or rti/riccati_path.cpp + qp/riccati_ipm.cpp
  double total() const { return shooting + integrators + cost + layout + qp; }
};
MemoryEstimate estimate_memory(const MemorySizes& s);

/// The N from which ExecutionOptions::qp_solver = AUTO takes the Riccati path
/// (docs/qp.md); the memory estimate follows the same rule.
int riccati_crossover_N(int nx, int nu);

}  // namespace liftmpc
