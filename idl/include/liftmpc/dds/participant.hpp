// liftmpc::dds: participant creation, topic / type names and the QoS of each
// topic, shared by liftmpc-service, liftmpc::client, the tests and the benchmark.
//
// Names (docs/dds.md has the table):
//   topic                    type                          key      QoS
//   liftmpc/ocp/definition   liftmpc::msg::OcpDefinition   id       RELIABLE, TRANSIENT_LOCAL, KEEP_LAST 1
//   liftmpc/ocp/status       liftmpc::msg::OcpStatus       ocp_id   RELIABLE, TRANSIENT_LOCAL, KEEP_LAST 1
//   liftmpc/ocp/removal      liftmpc::msg::OcpRemoval      ocp_id   RELIABLE, VOLATILE,        KEEP_LAST 1
//   liftmpc/estimate         liftmpc::msg::StateEstimate   ocp_id   RELIABLE, VOLATILE,        KEEP_LAST depth (8)
//   liftmpc/solution         liftmpc::msg::RtiSolution     ocp_id   RELIABLE, VOLATILE,        KEEP_LAST depth (8)
//   liftmpc/diagnostics      liftmpc::msg::ServiceDiagnostics service_name  RELIABLE, TRANSIENT_LOCAL, KEEP_LAST 1
// History depths are per instance (= per OCP id); instances are unlimited.
// Naming::ROS2 (ParticipantOptions::naming): topics "rt/liftmpc/...", types
// "liftmpc::msg::dds_::<Name>_" (ROS 2's mapping of liftmpc/msg/<Name>); QoS the same.
//
// Network: by default the participant uses ONLY loopback transports:
// use_builtin_transports = false, then shared memory and/or UDPv4 bound to
// 127.0.0.1 with the initial peer 127.0.0.1 (no multicast). Transport::CONFIGURED
// keeps whatever the XML profile (or Fast DDS's defaults: every interface and
// multicast) says; it is meant for real deployments only.
//
// XML profiles (ParticipantOptions::profile_file):
// - participant: the profile named `participant_profile`, else the file's default
//   participant profile (is_default_profile="true"), else Fast DDS's defaults;
//   then the transport option above is applied on top (unless CONFIGURED);
// - endpoints: a <data_writer> / <data_reader> profile whose profile_name is the
//   topic name (e.g. "liftmpc/estimate", the ROS 2 convention; the liftmpc name
//   also with Naming::ROS2, so one file serves both namings) REPLACES the
//   built-in QoS of that endpoint entirely (give every policy you care about:
//   unset fields take Fast DDS's defaults, not liftmpc's).
// Loading a file is process-wide (Fast DDS keeps profiles in a global manager).
//
// Thread safety: create() / the destructor from one thread. create_writer,
// create_reader, delete_* and write() may be called from any thread. Use
// write() (not DataWriter::write directly) when several threads write samples
// of one keyed type: the generated getKey() of Fast DDS 2.9 uses one key buffer
// per type support, so concurrent writes of one type race; write() serializes
// them per topic.
// Lifetime: destroy the Participant before the listeners passed to it.
#pragma once

#include <array>
#include <memory>
#include <mutex>
#include <string>
#include <string_view>

#include <fastdds/dds/core/status/StatusMask.hpp>
#include <fastdds/dds/domain/DomainParticipant.hpp>
#include <fastdds/dds/publisher/DataWriter.hpp>
#include <fastdds/dds/publisher/DataWriterListener.hpp>
#include <fastdds/dds/publisher/Publisher.hpp>
#include <fastdds/dds/publisher/qos/DataWriterQos.hpp>
#include <fastdds/dds/subscriber/DataReader.hpp>
#include <fastdds/dds/subscriber/DataReaderListener.hpp>
#include <fastdds/dds/subscriber/SampleInfo.hpp>
#include <fastdds/dds/subscriber/Subscriber.hpp>
#include <fastdds/dds/subscriber/qos/DataReaderQos.hpp>
#include <fastdds/dds/topic/Topic.hpp>

#include "liftmpc/dds/participant_options.hpp"
#include "liftmpc/dds/participant_ids.hpp"

namespace liftmpc::msg {
class OcpDefinition;
class OcpStatus;
class OcpRemoval;
class StateEstimate;
class RtiSolution;
class ServiceDiagnostics;
}  // namespace liftmpc::msg

namespace liftmpc::dds {

/// True when a Fast DDS return code is RETCODE_OK (avoids C++20's ambiguous
/// ReturnCode_t comparisons).
inline bool ok(const eprosima::fastrtps::types::ReturnCode_t& rc) {
  return rc() == static_cast<uint32_t>(eprosima::fastrtps::types::ReturnCode_t::RETCODE_OK);
}

/// The six topics of the wire contract.
enum class TopicId : int { DEFINITION = 0, STATUS = 1, REMOVAL = 2, ESTIMATE = 3, SOLUTION = 4, DIAGNOSTICS = 5 };
inline constexpr int kTopicCount = 6;
inline constexpr std::array<TopicId, kTopicCount> kAllTopics = {TopicId::DEFINITION, TopicId::STATUS,
                                                                TopicId::REMOVAL,    TopicId::ESTIMATE,
                                                                TopicId::SOLUTION,   TopicId::DIAGNOSTICS};

/// "liftmpc/ocp/definition", "liftmpc/ocp/status", "liftmpc/ocp/removal",
/// "liftmpc/estimate", "liftmpc/solution", "liftmpc/diagnostics"; with
/// Naming::ROS2 the same with the ROS 2 prefix "rt/" ("rt/liftmpc/estimate").
const char* topic_name(TopicId t, Naming naming = Naming::LIFTMPC);
/// "liftmpc::msg::OcpDefinition", ... (the IDL's module-qualified names); with
/// Naming::ROS2 ROS 2's DDS type names "liftmpc::msg::dds_::OcpDefinition_", ...
const char* type_name(TopicId t, Naming naming = Naming::LIFTMPC);

/// The built-in QoS of each topic (what docs/dds.md lists). Durability and
/// reliability are always set explicitly (a 2.9 writer defaults to TRANSIENT_LOCAL).
eprosima::fastdds::dds::DataWriterQos default_writer_qos(TopicId t, int history_depth = 8);
eprosima::fastdds::dds::DataReaderQos default_reader_qos(TopicId t, int history_depth = 8);

/// Process-wide switch of Fast DDS's intraprocess delivery (on by default).
/// Turn it off BEFORE creating participants when two participants of one
/// process must talk through the transport (benchmarks).
void set_intraprocess_delivery(bool enabled);

class Participant {
 public:
  /// Creates the participant, registers the six types and creates the six
  /// topics, one publisher and one subscriber. nullptr + *error on failure
  /// (bad domain id, unreadable XML, unknown profile, Fast DDS refusal).
  static std::unique_ptr<Participant> create(const ParticipantOptions& options, std::string* error);
  ~Participant();
  Participant(const Participant&) = delete;
  Participant& operator=(const Participant&) = delete;

  eprosima::fastdds::dds::DomainParticipant* participant() const { return participant_; }
  eprosima::fastdds::dds::Publisher* publisher() const { return publisher_; }
  eprosima::fastdds::dds::Subscriber* subscriber() const { return subscriber_; }
  eprosima::fastdds::dds::Topic* topic(TopicId t) const { return topics_[static_cast<int>(t)]; }
  const ParticipantOptions& options() const { return options_; }
  /// The topic / type names this participant uses (options().naming).
  const char* topic_name(TopicId t) const { return dds::topic_name(t, options_.naming); }
  const char* type_name(TopicId t) const { return dds::type_name(t, options_.naming); }

  /// QoS used by create_writer / create_reader: the XML endpoint profile named
  /// after the topic when the loaded profile file has one, else the defaults.
  eprosima::fastdds::dds::DataWriterQos writer_qos(TopicId t) const;
  eprosima::fastdds::dds::DataReaderQos reader_qos(TopicId t) const;

  /// nullptr + *error on failure. The listener (may be null) must outlive the
  /// endpoint (or the Participant).
  eprosima::fastdds::dds::DataWriter* create_writer(
      TopicId t, eprosima::fastdds::dds::DataWriterListener* listener = nullptr,
      const eprosima::fastdds::dds::StatusMask& mask = eprosima::fastdds::dds::StatusMask::none(),
      std::string* error = nullptr);
  eprosima::fastdds::dds::DataReader* create_reader(
      TopicId t, eprosima::fastdds::dds::DataReaderListener* listener = nullptr,
      const eprosima::fastdds::dds::StatusMask& mask = eprosima::fastdds::dds::StatusMask::data_available(),
      std::string* error = nullptr);
  /// Detaches the listener and deletes the endpoint (null is ignored).
  void delete_writer(eprosima::fastdds::dds::DataWriter* w);
  void delete_reader(eprosima::fastdds::dds::DataReader* r);

  /// writer->write(sample) serialized per topic (see the thread-safety note).
  /// Typed: the writer must belong to this participant and be on the sample's
  /// topic; false (nothing written) when it is not, when writer is null, or
  /// when Fast DDS refuses the write.
  bool write(eprosima::fastdds::dds::DataWriter* writer, const msg::OcpDefinition& sample);
  bool write(eprosima::fastdds::dds::DataWriter* writer, const msg::OcpStatus& sample);
  bool write(eprosima::fastdds::dds::DataWriter* writer, const msg::OcpRemoval& sample);
  bool write(eprosima::fastdds::dds::DataWriter* writer, const msg::StateEstimate& sample);
  bool write(eprosima::fastdds::dds::DataWriter* writer, const msg::RtiSolution& sample);
  bool write(eprosima::fastdds::dds::DataWriter* writer, const msg::ServiceDiagnostics& sample);
  /// The same through a pointer (null = false), so `write(w, &m)` reads as before.
  template <class Msg>
  bool write(eprosima::fastdds::dds::DataWriter* writer, const Msg* sample) {
    return sample != nullptr && write(writer, *sample);
  }

  /// True when the participant QoS enables DDS Security (an authentication plugin).
  bool secure() const { return secure_; }

  /// "domain 7, transport both (loopback), profile none" (+ ", DDS Security on").
  std::string describe() const;

 private:
  Participant() = default;
  ParticipantOptions options_;
  std::string participant_profile_;  // the XML participant profile used ("" = none)
  bool xml_loaded_ = false;
  bool secure_ = false;  // the participant QoS names an authentication plugin (DDS Security)
  eprosima::fastdds::dds::DomainParticipant* participant_ = nullptr;
  eprosima::fastdds::dds::Publisher* publisher_ = nullptr;
  eprosima::fastdds::dds::Subscriber* subscriber_ = nullptr;
  std::array<eprosima::fastdds::dds::Topic*, kTopicCount> topics_{};
  std::array<std::mutex, kTopicCount> write_mutex_;
  ParticipantIdClaim id_claim_;  // the shared-memory participant id held (participant_ids.hpp); released after the participant
  bool write_on(TopicId t, eprosima::fastdds::dds::DataWriter* writer, const void* sample);
};

}  // namespace liftmpc::dds
