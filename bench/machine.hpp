// Machine description and timing helpers shared by the benchmarks.
#pragma once

#include <algorithm>
#include <chrono>
#include <string>
#include <vector>

namespace liftmpc::bench {

/// "AMD EPYC ..., 2 cores" from /proc/cpuinfo.
std::string machine_description();

inline double now_us() {
  using namespace std::chrono;
  return duration<double, std::micro>(steady_clock::now().time_since_epoch()).count();
}

struct Summary {
  double median = 0, min = 0, max = 0, p99 = 0;
  std::size_t samples = 0;
};

inline Summary summarize(std::vector<double> v) {
  Summary s;
  if (v.empty()) return s;
  std::sort(v.begin(), v.end());
  s.samples = v.size();
  s.min = v.front();
  s.max = v.back();
  const std::size_t n = v.size();
  s.median = n % 2 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]);
  s.p99 = v[std::min(n - 1, static_cast<std::size_t>(0.99 * static_cast<double>(n - 1) + 0.5))];
  return s;
}

}  // namespace liftmpc::bench
