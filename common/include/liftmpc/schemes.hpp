// The integrator schemes: ONE table line each (docs/architecture.md, "Adding a
// scheme"). Everything that knows about schemes reads this table: the enum and
// its JSON / CLI names, the validation (supported S), Integrator::create (the
// factory), the DDS enum check, the IDL constants' test, the CLI and benchmarks.
#pragma once

#include <cstdint>
#include <initializer_list>
#include <string>

namespace liftmpc {

/// Set of supported Gauss-Legendre stage counts S: bit S set for each.
constexpr uint32_t stage_set(std::initializer_list<int> stages) {
  uint32_t m = 0;
  for (int S : stages) m |= 1u << S;
  return m;
}

// X(enumerator, wire value, JSON/CLI name, factory, supported S, lifted, uses L, title)
// - enumerator: IntegratorScheme::<enumerator>, and the IDL constant SCHEME_<enumerator>;
// - factory: detail::make_<factory>(model, settings, Ts, tableau, error), defined in
//   the scheme's own file solver/src/integrators/<factory>.cpp;
// - lifted: keeps K and K^w between calls (Algorithm 2), so Integrator::lift applies;
// - uses L: reads IntegratorSettings::newton_iterations.
#define LIFTMPC_INTEGRATOR_SCHEMES(X)                                                                      \
  X(STANDARD, 0, "standard", standard, stage_set({1, 2, 3, 4}), false, true, "standard")                \
  X(EXACT_LIFTED, 1, "exact", exact_lifted, stage_set({1, 2, 3, 4}), true, false, "exact lifted")       \
  X(INEXACT_REUSE, 2, "reuse", inexact_reuse, stage_set({1, 2, 3, 4}), true, false, "inexact reuse")     \
  X(SIMPLIFIED_NEWTON, 3, "simplified", simplified_newton, stage_set({1, 2, 3, 4}), true, false,          \
    "simplified Newton")                                                                                  \
  X(SINGLE_NEWTON, 4, "single", single_newton, stage_set({1, 3, 4}), true, false, "single Newton")

/// The integrator schemes of the seed paper (Quirynen, Gros, Diehl 2015):
/// STANDARD = Algorithm 1 (L Newton iterations + fresh Jacobian, eq. 8);
/// EXACT_LIFTED = Algorithm 2 with eq. (9); INEXACT_REUSE = eq. (12) with the
/// Jacobian of eq. (13) reused over the N_s steps; SIMPLIFIED_NEWTON = eq.
/// (15)-(18); SINGLE_NEWTON = eq. (19)-(20).
enum class IntegratorScheme : int32_t {
#define LIFTMPC_SCHEME_ENUMERATOR(e, value, ...) e = value,
  LIFTMPC_INTEGRATOR_SCHEMES(LIFTMPC_SCHEME_ENUMERATOR)
#undef LIFTMPC_SCHEME_ENUMERATOR
};

/// One line of the scheme table.
struct SchemeInfo {
  IntegratorScheme value;
  const char* name;        ///< JSON and CLI spelling ("exact")
  const char* enumerator;  ///< C++ enumerator and IDL constant suffix ("EXACT_LIFTED")
  uint32_t stages;         ///< supported S (stage_set)
  bool lifted;             ///< Integrator::lift applies
  bool uses_newton_iterations;
  const char* title;  ///< for messages ("exact lifted")

  constexpr bool supports(int S) const { return S >= 0 && S < 32 && ((stages >> S) & 1u) != 0; }
};

inline constexpr SchemeInfo kIntegratorSchemes[] = {
#define LIFTMPC_SCHEME_INFO(e, value, name, factory, stages, lifted, uses_L, title) \
  {IntegratorScheme::e, name, #e, stages, lifted, uses_L, title},
    LIFTMPC_INTEGRATOR_SCHEMES(LIFTMPC_SCHEME_INFO)
#undef LIFTMPC_SCHEME_INFO
};

/// The enum table of IntegratorScheme (JSON names): the scheme table itself.
constexpr const auto& enum_names(IntegratorScheme) { return kIntegratorSchemes; }

/// The table line of `s`, or nullptr for a value that is not a scheme.
constexpr const SchemeInfo* scheme_info(IntegratorScheme s) {
  for (const auto& i : kIntegratorSchemes)
    if (i.value == s) return &i;
  return nullptr;
}

/// The supported S of a scheme as text: "1, 3, 4" (last_separator ", ") or
/// "1, 3 or 4" (last_separator " or ").
inline std::string stages_text(const SchemeInfo& info, const char* last_separator = ", ") {
  std::string out;
  int count = 0, total = 0;
  for (int S = 0; S < 32; ++S) total += info.supports(S) ? 1 : 0;
  for (int S = 0; S < 32; ++S) {
    if (!info.supports(S)) continue;
    ++count;
    if (count > 1) out += count == total ? last_separator : ", ";
    out += std::to_string(S);
  }
  return out;
}

}  // namespace liftmpc
