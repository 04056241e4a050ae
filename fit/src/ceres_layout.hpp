// The size and alignment of every Ceres type liftmpc-fit passes across the
// boundary to libceres (options, summaries, CRS matrices, the cost/loss function
// interfaces). Included by liftmpc-fit (native build) and by the probe compiled
// the way Debian compiled Ceres; tests/fit/check_one_build.cmake compares the two.
// Header-only with internal linkage: each program gets its own copy.
#pragma once

#include <ceres/ceres.h>

#include <string>

namespace liftmpc::fit {
namespace {

/// One line per type: "ceres_layout: <type> sizeof=<n> alignof=<n>".
std::string ceres_boundary_layout() {
  std::string s;
  auto add = [&s](const char* name, std::size_t size, std::size_t align) {
    s += "ceres_layout: ";
    s += name;
    s += " sizeof=" + std::to_string(size) + " alignof=" + std::to_string(align) + "\n";
  };
#define LIFTMPC_CERES_LAYOUT(T) add(#T, sizeof(T), alignof(T))
  LIFTMPC_CERES_LAYOUT(ceres::Problem);
  LIFTMPC_CERES_LAYOUT(ceres::Problem::Options);
  LIFTMPC_CERES_LAYOUT(ceres::Problem::EvaluateOptions);
  LIFTMPC_CERES_LAYOUT(ceres::Solver::Options);
  LIFTMPC_CERES_LAYOUT(ceres::Solver::Summary);
  LIFTMPC_CERES_LAYOUT(ceres::Covariance);
  LIFTMPC_CERES_LAYOUT(ceres::Covariance::Options);
  LIFTMPC_CERES_LAYOUT(ceres::CRSMatrix);
  LIFTMPC_CERES_LAYOUT(ceres::CostFunction);
  LIFTMPC_CERES_LAYOUT(ceres::DynamicCostFunction);
  LIFTMPC_CERES_LAYOUT(ceres::LossFunction);
#undef LIFTMPC_CERES_LAYOUT
  return s;
}

}  // namespace
}  // namespace liftmpc::fit
