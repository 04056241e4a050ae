// The solver / models build the service runs: this program links exactly what
// liftmpc-service links (liftmpc_service_core, or liftmpc_solver without DDS) and
// nothing of liftmpc-fit. tests/fit/check_one_build.cmake compares its output
// with `liftmpc-fit build-info` and `liftmpc-bench abi`.
#include <cstdio>

#include "liftmpc/build_abi.hpp"

int main() {
  std::printf("solver_abi: %s\nmodels_abi: %s\n", liftmpc::to_string(liftmpc::solver_build_abi()).c_str(),
              liftmpc::to_string(liftmpc::models_build_abi()).c_str());
  return 0;
}
