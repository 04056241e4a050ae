// liftmpc_fit_ceres_abi_probe: the Eigen ABI and the layout of the boundary types
// as seen with the flags Debian compiled Ceres with (generic x86-64). Used only by
// tests/fit/check_one_build.cmake; see fit/CMakeLists.txt.
#include <cstdio>

#include "ceres_layout.hpp"
#include "liftmpc/build_abi.hpp"

int main() {
  std::printf("probe_abi: %s\n%s", liftmpc::to_string(LIFTMPC_THIS_BUILD_ABI()).c_str(),
              liftmpc::fit::ceres_boundary_layout().c_str());
  return 0;
}
