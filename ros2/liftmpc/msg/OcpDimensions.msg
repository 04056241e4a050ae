# liftmpc/msg/OcpDimensions: mirrors struct liftmpc::msg::OcpDimensions of idl/liftmpc.idl field by field
# (same order and types; names in ROS 2 style: ros2/README.md; checked by the ctest ros2_msgs).
int32 nx
int32 nz
int32 nu
int32 np
int32 ny
int32 ny_n
int32 n
