// liftmpc_models' Eigen ABI (see liftmpc/build_abi.hpp).
#include "liftmpc/build_abi.hpp"

namespace liftmpc {
BuildAbi models_build_abi() { return LIFTMPC_THIS_BUILD_ABI(); }
}  // namespace liftmpc
