// The limits of the liftmpc contract: each fact is written here ONCE and used by
// the validation (solver/src/ocp/ocp_validate.cpp), the integrators, the QP, the
// JSON reader, the client and the IDL documentation (checked by
// tests/ocp/test_contract.cpp). User documentation: docs/ocp.md, "Limits".
#pragma once

#include <cstddef>
#include <string>

namespace liftmpc {

/// A bound whose magnitude is at least this (or infinite) is no bound: lower
/// bounds <= -kNoBound and upper bounds >= kNoBound are absent (one-sided rows).
inline constexpr double kNoBound = 1e20;

/// An OCP id (OcpDefinition.id, and the ocp_id of estimates, solutions,
/// statuses and removals, the DDS instance key): 1 to kMaxIdLength characters,
/// each printable ASCII (0x20 ' ' to 0x7e '~'). Also the IDL constant
/// MAX_ID_LENGTH. Not an IDL string bound: fastddsgen 2.x maps string<N> to a
/// fixed_string that truncates longer strings silently on deserialization,
/// which would turn a too-long id into a different, valid one.
inline constexpr std::size_t kMaxIdLength = 128;

/// Empty when `id` is a valid OCP id; otherwise the reason ("must not be
/// empty", "longer than 128 characters (300)", "character 5 is not printable
/// ASCII (code 10)").
inline std::string id_problem(const std::string& id) {
  if (id.empty()) return "must not be empty";
  if (id.size() > kMaxIdLength)
    return "longer than " + std::to_string(kMaxIdLength) + " characters (" + std::to_string(id.size()) + ")";
  for (std::size_t i = 0; i < id.size(); ++i) {
    const auto c = static_cast<unsigned char>(id[i]);
    if (c < 0x20 || c > 0x7e)
      return "character " + std::to_string(i) + " is not printable ASCII (code " + std::to_string(c) + ")";
  }
  return "";
}

/// Sanity limits of an OCP definition (documented in docs/ocp.md).
struct OcpLimits {
  static constexpr int kMaxN = 2000;                ///< shooting intervals N: 1..kMaxN
  static constexpr int kMaxSteps = 100;             ///< integrator.steps N_s: 1..kMaxSteps
  static constexpr int kMaxNewtonIterations = 100;  ///< integrator.newton_iterations L: 1..this
  static constexpr int kMaxStages = 4;              ///< integrator.stages S: 1..this (Gauss-Legendre tableaus)
  /// Ts in [kMinTs, kMaxTs] seconds: 1 ns to about 2.8 h. Far outside what any sampled
  /// plant uses (a Ts of 1e-300 s would only feed the integrators denormal step sizes).
  static constexpr double kMinTs = 1e-9;
  static constexpr double kMaxTs = 1e4;
  static constexpr int kMaxSqpIterations = 1000;    ///< options.max_sqp_iterations: 1..this
  static constexpr int kMaxQpIterations = 100000;   ///< options.max_qp_iterations: 1..this
  /// Upper limit on the solver's memory for one OCP (bytes), from the sizes.
  static constexpr double kMaxMemoryBytes = 2.0e9;
  /// Upper limit on the rows of a least-squares residual (ny, ny_N).
  static constexpr int kMaxCostRows = 1000;
};

}  // namespace liftmpc
