# liftmpc/msg/ConstraintsDefinition: mirrors struct liftmpc::msg::ConstraintsDefinition of idl/liftmpc.idl field by field
# (same order and types; names in ROS 2 style: ros2/README.md; checked by the ctest ros2_msgs).
Bounds x
Bounds u
Matrix d
float64[] lower_d
float64[] upper_d
Bounds x_n
