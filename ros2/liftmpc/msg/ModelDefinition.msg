# liftmpc/msg/ModelDefinition: mirrors struct liftmpc::msg::ModelDefinition of idl/liftmpc.idl field by field
# (same order and types; names in ROS 2 style: ros2/README.md; checked by the ctest ros2_msgs).
string name
string form
string[] states
string[] algebraic_states
string[] controls
string[] parameters
float64[] parameter_defaults
float64[] parameter_lower
float64[] parameter_upper
string[] parameter_kinds
string[] parameter_docs
string[] definitions
string[] equations
string[] outputs
