// What liftmpc-fit runs: the solver / models build it links (the service's) and
// the Ceres library it talks to (liftmpc-fit build-info; docs/fit.md).
#pragma once

#include <string>

#include "liftmpc/build_abi.hpp"

namespace liftmpc::fit {

/// The Eigen ABI of liftmpc_fit_core's translation units (those that call Ceres).
BuildAbi fit_build_abi();

/// The file of the loaded libceres shared object, or "" when Ceres is not a
/// loaded shared library (i.e. it was linked statically: refused by the build).
std::string ceres_library_path();

/// Lines "solver_abi: ...", "models_abi: ...", "fit_abi: ...", "ceres_library: ...",
/// "ceres_layout: ..." (one per boundary type). Parsed by tests/fit/check_one_build.cmake.
std::string build_info_text();

}  // namespace liftmpc::fit
