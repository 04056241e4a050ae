# ROS 2 package "liftmpc": the liftmpc wire types as ROS 2 messages (ros2/README.md).
# Built in a ROS 2 workspace with colcon, not by liftmpc's own build (ROS 2 is not in Debian 12).
cmake_minimum_required(VERSION 3.8)
project(liftmpc NONE)

find_package(ament_cmake REQUIRED)
find_package(rosidl_default_generators REQUIRED)

# Every struct of idl/liftmpc.idl, one file each (the ctest ros2_msgs checks this list, the
# files and idl/liftmpc.idl against each other). The six topic types are .idl files: they
# carry the @key of their DDS type (a .msg cannot declare a key).
rosidl_generate_interfaces(${PROJECT_NAME}
  "msg/Matrix.msg"
  "msg/IntegratorSettings.msg"
  "msg/CostDefinition.msg"
  "msg/Bounds.msg"
  "msg/ConstraintsDefinition.msg"
  "msg/SolverOptions.msg"
  "msg/ModelDefinition.msg"
  "msg/OcpDefinition.idl"
  "msg/OcpRemoval.idl"
  "msg/OcpDimensions.msg"
  "msg/OcpStatus.idl"
  "msg/StateEstimate.idl"
  "msg/SolveStatistics.msg"
  "msg/RtiSolution.idl"
  "msg/OcpDiagnostics.msg"
  "msg/ServiceDiagnostics.idl"
)

ament_export_dependencies(rosidl_default_runtime)
ament_package()
