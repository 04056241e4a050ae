# liftmpc/msg/SolverOptions: mirrors struct liftmpc::msg::SolverOptions of idl/liftmpc.idl field by field
# (same order and types; names in ROS 2 style: ros2/README.md; checked by the ctest ros2_msgs).
int32 MODE_RTI=0
int32 MODE_SQP=1

int32 mode
int32 max_sqp_iterations
float64 sqp_tolerance
int32 max_qp_iterations
float64 hessian_regularization
