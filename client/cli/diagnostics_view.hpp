// Text views of ServiceDiagnostics for liftmpc-client list / stats / top
// (docs/observability.md). Pure formatting: no DDS, no I/O.
#pragma once

#include <string>
#include <vector>

#include "liftmpc/types.hpp"

namespace liftmpc::cli {

/// `list`: one line per OCP ("SERVICE OCP MODEL SAMPLES RATE"), a header first;
/// a service without OCPs gets one line with "-".
std::string format_list(const std::vector<ServiceDiagnostics>& services);

/// `stats` / `top`: per service a summary line (CPU, RSS, OCP count, memory
/// budget, totals), then one row per OCP with rate, feedback / preparation /
/// round-trip p50 and p99, errors, overloads and queue depth. `ocp` non-empty:
/// only that OCP's rows (and the services that have it).
std::string format_stats(const std::vector<ServiceDiagnostics>& services, const std::string& ocp = "");

/// True when some service reports the OCP `ocp`.
bool has_ocp(const std::vector<ServiceDiagnostics>& services, const std::string& ocp);

}  // namespace liftmpc::cli
