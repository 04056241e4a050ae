# liftmpc/msg/IntegratorSettings: mirrors struct liftmpc::msg::IntegratorSettings of idl/liftmpc.idl field by field
# (same order and types; names in ROS 2 style: ros2/README.md; checked by the ctest ros2_msgs).
int32 SCHEME_STANDARD=0
int32 SCHEME_EXACT_LIFTED=1
int32 SCHEME_INEXACT_REUSE=2
int32 SCHEME_SIMPLIFIED_NEWTON=3
int32 SCHEME_SINGLE_NEWTON=4

int32 scheme
int32 stages
int32 steps
int32 newton_iterations
