// liftmpc::dds participant options without any Fast DDS type: what a library
// above idl/ (liftmpc-service's service.hpp, a launcher) needs to describe a
// participant without pulling Fast DDS headers into its users.
// participant.hpp includes this header; the meaning of every field is there.
#pragma once

#include <string>
#include <string_view>

namespace liftmpc::dds {

/// Transports of a participant.
enum class Transport : int {
  BOTH = 0,        ///< shared memory + UDPv4 on 127.0.0.1 (default)
  SHM = 1,         ///< shared memory only
  UDP = 2,         ///< UDPv4 on 127.0.0.1 only
  CONFIGURED = 3,  ///< as the XML profile / Fast DDS defaults say (may leave loopback!)
};
const char* to_string(Transport t);  ///< "both", "shm", "udp", "profile"
/// Parses "both", "shm", "udp", "profile" (CONFIGURED). False on anything else.
bool parse_transport(std::string_view s, Transport* out);

/// Topic and type names on the wire (docs/dds.md, "Naming"). Participants with
/// different naming never match: choose one per system.
enum class Naming : int {
  LIFTMPC = 0,  ///< "liftmpc/estimate", type "liftmpc::msg::StateEstimate" (default)
  ROS2 = 1,     ///< "rt/liftmpc/estimate", type "liftmpc::msg::dds_::StateEstimate_" (ROS 2 tools see them)
};
const char* to_string(Naming n);  ///< "liftmpc", "ros2"

struct ParticipantOptions {
  int domain_id = 0;                ///< 0..232
  Transport transport = Transport::BOTH;
  std::string profile_file;         ///< Fast DDS XML profile file; empty = none
  std::string participant_profile;  ///< participant profile name in that file; empty = its default
  std::string name = "liftmpc";     ///< participant name (seen by discovery tools)
  Naming naming = Naming::LIFTMPC;  ///< topic and type names (Naming)
  int history_depth = 8;            ///< KEEP_LAST depth per OCP of estimate and solution (>= 1)
  /// The service's limits for hostile input (safe_type_support.hpp): the
  /// types of the topics it reads (definition, removal, estimate) get the
  /// topic's maximum sample size (its PREALLOCATED readers drop larger
  /// samples before allocating), and the pages of large received payloads
  /// are given back to the kernel after deserialization. Only for a process
  /// that never writes a topic it also reads (liftmpc-service).
  bool service_limits = false;
};

}  // namespace liftmpc::dds
