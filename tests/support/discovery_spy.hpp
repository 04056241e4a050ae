// What a raw Fast DDS participant sees of the others (tests/client, tests/security):
// the name of each discovered participant, the endpoints each one has (by GUID
// prefix), and the solutions its own readers take. Set it as the participant's
// listener (set_listener(&spy, StatusMask::none())) and, to count solutions, as the
// listener of a liftmpc/solution reader; remove it (set_listener(nullptr)) or
// destroy the participant before the spy. Thread safe (Fast DDS calls it from its
// threads). Header-only; the test links liftmpc_dds.
#pragma once

#include <atomic>
#include <map>
#include <mutex>
#include <set>
#include <sstream>
#include <string>

#include <fastdds/dds/domain/DomainParticipantListener.hpp>

#include "liftmpc/dds/participant.hpp"
#include "liftmpc/msg/liftmpc.h"

namespace liftmpc::test {

struct DiscoverySpy : eprosima::fastdds::dds::DomainParticipantListener {
  using DomainParticipant = eprosima::fastdds::dds::DomainParticipant;

  std::mutex mu;
  std::map<std::string, std::string> name_of;                 // GUID prefix -> participant name
  std::map<std::string, std::set<std::string>> endpoints_of;  // GUID prefix -> {"W liftmpc/estimate", ...} (discovered)
  std::set<std::string> endpoint_owners;                      // GUID prefixes of every endpoint event (any status)
  std::atomic<int> solutions{0};                              // valid samples taken by readers listened to

  static std::string prefix(const eprosima::fastrtps::rtps::GuidPrefix_t& p) {
    std::ostringstream s;
    s << p;
    return s.str();
  }
  void on_participant_discovery(DomainParticipant*, eprosima::fastrtps::rtps::ParticipantDiscoveryInfo&& info) override {
    std::lock_guard<std::mutex> lk(mu);
    name_of[prefix(info.info.m_guid.guidPrefix)] = info.info.m_participantName.to_string();
  }
  void on_publisher_discovery(DomainParticipant*, eprosima::fastrtps::rtps::WriterDiscoveryInfo&& info) override {
    const std::string p = prefix(info.info.guid().guidPrefix);
    std::lock_guard<std::mutex> lk(mu);
    endpoint_owners.insert(p);
    if (info.status == eprosima::fastrtps::rtps::WriterDiscoveryInfo::DISCOVERED_WRITER)
      endpoints_of[p].insert("W " + info.info.topicName().to_string());
  }
  void on_subscriber_discovery(DomainParticipant*, eprosima::fastrtps::rtps::ReaderDiscoveryInfo&& info) override {
    const std::string p = prefix(info.info.guid().guidPrefix);
    std::lock_guard<std::mutex> lk(mu);
    endpoint_owners.insert(p);
    if (info.status == eprosima::fastrtps::rtps::ReaderDiscoveryInfo::DISCOVERED_READER)
      endpoints_of[p].insert("R " + info.info.topicName().to_string());
  }
  void on_data_available(eprosima::fastdds::dds::DataReader* r) override {
    msg::RtiSolution m;
    eprosima::fastdds::dds::SampleInfo info;
    while (dds::ok(r->take_next_sample(&m, &info)))
      if (info.valid_data) ++solutions;
  }

  /// The discovered endpoints of the participant named `name` (empty: none, or not seen).
  std::set<std::string> of(const std::string& name) {
    std::lock_guard<std::mutex> lk(mu);
    for (const auto& [p, n] : name_of)
      if (n == name) return endpoints_of[p];
    return {};
  }
  /// Names of the other participants whose endpoints were discovered ("?" = unknown).
  std::set<std::string> endpoint_owner_names(const std::string& own) {
    std::lock_guard<std::mutex> lk(mu);
    std::set<std::string> out;
    for (const auto& p : endpoint_owners)
      if (p != own) out.insert(name_of.count(p) ? name_of[p] : "?");
    return out;
  }
  std::string dump() {
    std::lock_guard<std::mutex> lk(mu);
    std::ostringstream o;
    for (const auto& [p, n] : name_of) o << "participant " << p << " '" << n << "'; ";
    for (const auto& p : endpoint_owners) o << "endpoints of " << p << "; ";
    return o.str();
  }
};

}  // namespace liftmpc::test
