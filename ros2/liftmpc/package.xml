<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <!-- The name must be "liftmpc": ROS 2 maps the message type liftmpc/msg/RtiSolution to the
       DDS type liftmpc::msg::dds_::RtiSolution_, the name liftmpc-service --ros2-names uses. -->
  <name>liftmpc</name>
  <version>0.1.0</version>
  <description>ROS 2 message definitions of the liftmpc wire types (idl/liftmpc.idl), so that ROS 2
    tools can echo and publish on the topics of liftmpc-service --ros2-names (rt/liftmpc/...).</description>
  <maintainer email="liftmpc@example.invalid">liftmpc</maintainer>
  <license>BSD-3-Clause</license>

  <buildtool_depend>ament_cmake</buildtool_depend>
  <buildtool_depend>rosidl_default_generators</buildtool_depend>
  <exec_depend>rosidl_default_runtime</exec_depend>
  <member_of_group>rosidl_interface_packages</member_of_group>

  <export>
    <build_type>ament_cmake</build_type>
  </export>
</package>
