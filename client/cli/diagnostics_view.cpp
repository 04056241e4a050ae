#include "diagnostics_view.hpp"

#include <cstdio>

namespace liftmpc::cli {

namespace {

std::string fmt(const char* f, auto... args) {
  char buf[512];
  std::snprintf(buf, sizeof buf, f, args...);
  return buf;
}

unsigned long long ull(uint64_t v) { return static_cast<unsigned long long>(v); }

}  // namespace

std::string format_list(const std::vector<ServiceDiagnostics>& services) {
  std::string out = fmt("%-36s %-24s %-14s %10s %9s\n", "SERVICE", "OCP", "MODEL", "SAMPLES", "RATE_HZ");
  for (const ServiceDiagnostics& s : services) {
    if (s.ocps.empty()) out += fmt("%-36s %-24s %-14s %10s %9s\n", s.service_name.c_str(), "-", "-", "-", "-");
    for (const OcpDiagnostics& o : s.ocps)
      out += fmt("%-36s %-24s %-14s %10llu %9.1f\n", s.service_name.c_str(), o.ocp.c_str(), o.model.c_str(),
                 ull(o.samples), o.rate_hz);
  }
  return out;
}

std::string format_stats(const std::vector<ServiceDiagnostics>& services, const std::string& ocp) {
  std::string out;
  for (const ServiceDiagnostics& s : services) {
    if (!ocp.empty() && !has_ocp({s}, ocp)) continue;
    out += fmt("%s: cpu %.1f%%, rss %.1f MB, %d OCPs, %d workers, solver memory %.0f of %s MB, samples %llu, "
               "errors %llu\n",
               s.service_name.c_str(), s.cpu_percent, s.rss_mb, s.ocp_count, s.threads, s.memory_used_mb,
               s.memory_budget_mb > 0 ? fmt("%.0f", s.memory_budget_mb).c_str() : "unlimited", ull(s.samples),
               ull(s.errors));
    // The measured load (docs/dds.md, "Admission").
    out += fmt("  load: demand %.2f of %g workers%s, admission %s (%llu rejected)\n", s.demand_workers,
               s.capacity_workers, s.overloaded ? ", OVERLOADED" : "", s.admission.empty() ? "-" : s.admission.c_str(),
               ull(s.admission_rejections));
    out += fmt("  %-24s %9s %10s %9s %9s %9s %9s %9s %9s %8s %8s %5s %7s\n", "OCP", "RATE_HZ", "SAMPLES", "FB_P50",
               "FB_P99", "PREP_P50", "PREP_P99", "RT_P50", "RT_P99", "ERRORS", "OVERLOAD", "QUEUE", "DEMAND");
    for (const OcpDiagnostics& o : s.ocps) {
      if (!ocp.empty() && o.ocp != ocp) continue;
      out += fmt("  %-24s %9.1f %10llu %9.1f %9.1f %9.1f %9.1f %9.1f %9.1f %8llu %8llu %5d %7.3f%s\n", o.ocp.c_str(),
                 o.rate_hz, ull(o.samples), o.feedback_p50_us, o.feedback_p99_us, o.preparation_p50_us,
                 o.preparation_p99_us, o.roundtrip_p50_us, o.roundtrip_p99_us, ull(o.errors), ull(o.overloads),
                 o.queue_depth, o.demand_workers, o.overloaded ? " OVERLOADED" : "");
    }
  }
  if (!out.empty())
    out += "  (times in us; RT = estimate received -> solution written, in the service; DEMAND = workers the OCP "
           "needs at its rate)\n";
  return out;
}

bool has_ocp(const std::vector<ServiceDiagnostics>& services, const std::string& ocp) {
  for (const ServiceDiagnostics& s : services)
    for (const OcpDiagnostics& o : s.ocps)
      if (o.ocp == ocp) return true;
  return false;
}

}  // namespace liftmpc::cli
