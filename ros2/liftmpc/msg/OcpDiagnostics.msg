# liftmpc/msg/OcpDiagnostics: mirrors struct liftmpc::msg::OcpDiagnostics of idl/liftmpc.idl field by field
# (same order and types; names in ROS 2 style: ros2/README.md; checked by the ctest ros2_msgs).
string ocp
string model
uint64 samples
uint64 errors
uint64 overloads
float64 rate_hz
float64 feedback_p50_us
float64 feedback_p99_us
float64 preparation_p50_us
float64 preparation_p99_us
float64 roundtrip_p50_us
float64 roundtrip_p99_us
int32 queue_depth
float64 demand_workers
int32 overloaded
float64 step_cpu_us
float64 sample_period
