// liftmpc_solver's Eigen ABI (see liftmpc/build_abi.hpp).
#include "liftmpc/build_abi.hpp"

namespace liftmpc {
BuildAbi solver_build_abi() { return LIFTMPC_THIS_BUILD_ABI(); }
}  // namespace liftmpc
