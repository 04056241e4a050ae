// requires: liftmpc_solver
// liftmpc-bench abi: the Eigen ABI / ISA of the solver and models build this
// binary runs (the same libraries as liftmpc-service and liftmpc-fit; checked by
// tests/fit/check_one_build.cmake). Not a benchmark: it says what was measured.
#include <cstdio>

#include "cli.hpp"
#include "liftmpc/build_abi.hpp"

int liftmpc_bench_abi(int argc, char** argv) {
  auto cli = liftmpc::bench::make_subcommand("abi", "The Eigen ABI / ISA of the solver and models build this binary runs");
  if (const int rc = liftmpc::bench::parse_subcommand(cli, argc, argv); rc >= 0) return rc;
  std::printf("solver_abi: %s\nmodels_abi: %s\n", liftmpc::to_string(liftmpc::solver_build_abi()).c_str(),
              liftmpc::to_string(liftmpc::models_build_abi()).c_str());
  return 0;
}
