# liftmpc/msg/Matrix: mirrors struct liftmpc::msg::Matrix of idl/liftmpc.idl field by field
# (same order and types; names in ROS 2 style: ros2/README.md; checked by the ctest ros2_msgs).
int32 rows
int32 cols
float64[] data
