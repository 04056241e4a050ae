# liftmpc/msg/CostDefinition: mirrors struct liftmpc::msg::CostDefinition of idl/liftmpc.idl field by field
# (same order and types; names in ROS 2 style: ros2/README.md; checked by the ctest ros2_msgs).
Matrix vx
Matrix vu
string[] outputs
Matrix w
float64[] yref
Matrix vx_n
string[] outputs_n
Matrix w_n
float64[] yref_n
