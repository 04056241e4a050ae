# liftmpc/msg/SolveStatistics: mirrors struct liftmpc::msg::SolveStatistics of idl/liftmpc.idl field by field
# (same order and types; names in ROS 2 style: ros2/README.md; checked by the ctest ros2_msgs).
float64 feedback_us
float64 preparation_us
float64 integration_us
float64 condensing_us
float64 qp_us
float64 total_us
int32 qp_iterations
int32 sqp_iterations
float64 kkt_residual
float64 cost
