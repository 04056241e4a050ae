# liftmpc/msg/Bounds: mirrors struct liftmpc::msg::Bounds of idl/liftmpc.idl field by field
# (same order and types; names in ROS 2 style: ros2/README.md; checked by the ctest ros2_msgs).
int32[] idx
float64[] lower
float64[] upper
