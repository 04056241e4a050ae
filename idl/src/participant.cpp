#include "liftmpc/dds/participant.hpp"

#include <fastdds/dds/domain/DomainParticipantFactory.hpp>
#include <fastdds/dds/domain/qos/DomainParticipantQos.hpp>
#include <fastdds/rtps/transport/TransportInterface.h>
#include <fastdds/rtps/transport/UDPv4TransportDescriptor.h>
#include <fastdds/rtps/transport/shared_mem/SharedMemTransportDescriptor.h>
#include <fastrtps/utils/IPLocator.h>
#include <fastrtps/xmlparser/XMLProfileManager.h>

#include <filesystem>
#include <tinyxml2.h>
#include <cstdlib>
#include <cstring>
#include <functional>
#include <set>

#include "liftmpc/dds/safe_type_support.hpp"
#include "liftmpc/dds/shm_linger.hpp"

namespace liftmpc::dds {

namespace fdds = eprosima::fastdds::dds;
using eprosima::fastdds::rtps::SharedMemTransportDescriptor;
using eprosima::fastdds::rtps::UDPv4TransportDescriptor;
using eprosima::fastrtps::types::ReturnCode_t;

namespace {

constexpr int kMaxDomainId = 232;  // Fast DDS: higher ids overflow the port formula
constexpr uint32_t kInitialPeersRange = 16;  // participants per host reachable via the initial peer
constexpr uint32_t kShmHealthCheckMs = 10000;  // see the shared-memory descriptor below
const eprosima::fastrtps::Duration_t kAnnouncementPeriod(0, 250000000);  // 250 ms
// Readers of liftmpc/estimate and liftmpc/solution (default_reader_qos, KEEP_ALL):
// at most this many samples per id held (or the depth, when larger).
constexpr int kReaderSamplesPerId = 256;

// Latest-value topics: a late joiner gets the current sample of each instance.
bool is_state_topic(TopicId t) {
  return t == TopicId::DEFINITION || t == TopicId::STATUS || t == TopicId::DIAGNOSTICS;
}

template <class Qos>
void fill_common(Qos& q, TopicId t, int depth) {
  q.reliability().kind = fdds::RELIABLE_RELIABILITY_QOS;
  q.durability().kind = is_state_topic(t) ? fdds::TRANSIENT_LOCAL_DURABILITY_QOS : fdds::VOLATILE_DURABILITY_QOS;
  q.history().kind = fdds::KEEP_LAST_HISTORY_QOS;
  const int d = (t == TopicId::ESTIMATE || t == TopicId::SOLUTION) ? std::max(depth, 1) : 1;
  q.history().depth = d;
  // Keyed by OCP id: depth per instance, any number of OCPs (0 = unlimited in 2.9).
  q.resource_limits().max_instances = 0;
  q.resource_limits().max_samples = 0;
  q.resource_limits().max_samples_per_instance = d;
  // Definitions are large (generated maximum ~100 elements per sequence): do
  // not preallocate the default 100 samples.
  q.resource_limits().allocated_samples = is_state_topic(t) || t == TopicId::REMOVAL ? 1 : 2 * d;
  q.data_sharing().off();  // unbounded types: no zero-copy anyway; say so explicitly
}

// The factory's default participant QoS before any liftmpc profile file was
// loaded: taken once, at the first Participant::create (before its file is
// loaded), then only read.
const fdds::DomainParticipantQos& initial_default_participant_qos() {
  static const fdds::DomainParticipantQos q = fdds::DomainParticipantFactory::get_instance()->get_default_participant_qos();
  return q;
}

// Fast DDS keeps XML profiles in one process-wide manager and refuses to load
// a file twice (duplicate transport ids), so each file is loaded once per
// process. This registry mirrors that global state; it is the only one here.
bool load_profile_file_once(const std::string& file, std::string* why) {
  static std::mutex m;
  static std::set<std::string> loaded;
  std::error_code ec;
  const std::string key = std::filesystem::weakly_canonical(file, ec).string();
  std::lock_guard<std::mutex> l(m);
  if (loaded.count(key)) return true;
  if (!std::filesystem::is_regular_file(file, ec)) {
    *why = "cannot read '" + file + "' (no such file)";
    return false;
  }
  if (!ok(fdds::DomainParticipantFactory::get_instance()->load_XML_profiles_file(file))) {
    *why = "cannot load Fast DDS XML profiles from '" + file + "' (see the XMLPARSER errors above)";
    return false;
  }
  loaded.insert(key);
  return true;
}

// The profile_name of the participant marked is_default_profile="true" in an
// XML profile file ("" when there is none). Fast DDS 2.9 does not apply the
// default participant profile of a file loaded with load_XML_profiles_file to
// get_default_participant_qos(), so the name is looked up and used explicitly.
std::string default_participant_profile(const std::string& file) {
  tinyxml2::XMLDocument doc;
  if (doc.LoadFile(file.c_str()) != tinyxml2::XML_SUCCESS) return {};
  std::function<std::string(const tinyxml2::XMLElement*)> walk = [&](const tinyxml2::XMLElement* e) -> std::string {
    for (; e != nullptr; e = e->NextSiblingElement()) {
      if (std::strcmp(e->Name(), "participant") == 0 && e->Attribute("is_default_profile", "true") &&
          e->Attribute("profile_name")) {
        return e->Attribute("profile_name");
      }
      const std::string inner = walk(e->FirstChildElement());
      if (!inner.empty()) return inner;
    }
    return {};
  };
  return walk(doc.FirstChildElement());
}

// Replaces each ${NAME} in `value` by the environment variable NAME. False (and
// *why) for an unset variable or an unterminated "${".
bool expand_env(std::string& value, std::string* why) {
  std::string out;
  std::size_t i = 0;
  while (i < value.size()) {
    const std::size_t open = value.find("${", i);
    if (open == std::string::npos) {
      out.append(value, i, std::string::npos);
      break;
    }
    const std::size_t close = value.find('}', open + 2);
    if (close == std::string::npos) {
      *why = "unterminated '${' in '" + value + "'";
      return false;
    }
    out.append(value, i, open - i);
    const std::string name = value.substr(open + 2, close - open - 2);
    const char* v = name.empty() ? nullptr : std::getenv(name.c_str());
    if (v == nullptr) {
      *why = "environment variable " + (name.empty() ? std::string("(empty name)") : name) + " is not set";
      return false;
    }
    out += v;
    i = close + 1;
  }
  value = std::move(out);
  return true;
}

}  // namespace

const char* topic_name(TopicId t, Naming naming) {
  const bool ros2 = naming == Naming::ROS2;
  switch (t) {
    case TopicId::DEFINITION: return ros2 ? "rt/liftmpc/ocp/definition" : "liftmpc/ocp/definition";
    case TopicId::STATUS: return ros2 ? "rt/liftmpc/ocp/status" : "liftmpc/ocp/status";
    case TopicId::REMOVAL: return ros2 ? "rt/liftmpc/ocp/removal" : "liftmpc/ocp/removal";
    case TopicId::ESTIMATE: return ros2 ? "rt/liftmpc/estimate" : "liftmpc/estimate";
    case TopicId::SOLUTION: return ros2 ? "rt/liftmpc/solution" : "liftmpc/solution";
    case TopicId::DIAGNOSTICS: return ros2 ? "rt/liftmpc/diagnostics" : "liftmpc/diagnostics";
  }
  return "";
}

const char* type_name(TopicId t, Naming naming) {
  const bool ros2 = naming == Naming::ROS2;
  switch (t) {
    case TopicId::DEFINITION: return ros2 ? "liftmpc::msg::dds_::OcpDefinition_" : "liftmpc::msg::OcpDefinition";
    case TopicId::STATUS: return ros2 ? "liftmpc::msg::dds_::OcpStatus_" : "liftmpc::msg::OcpStatus";
    case TopicId::REMOVAL: return ros2 ? "liftmpc::msg::dds_::OcpRemoval_" : "liftmpc::msg::OcpRemoval";
    case TopicId::ESTIMATE: return ros2 ? "liftmpc::msg::dds_::StateEstimate_" : "liftmpc::msg::StateEstimate";
    case TopicId::SOLUTION: return ros2 ? "liftmpc::msg::dds_::RtiSolution_" : "liftmpc::msg::RtiSolution";
    case TopicId::DIAGNOSTICS:
      return ros2 ? "liftmpc::msg::dds_::ServiceDiagnostics_" : "liftmpc::msg::ServiceDiagnostics";
  }
  return "";
}

const char* to_string(Naming n) { return n == Naming::ROS2 ? "ros2" : "liftmpc"; }

const char* to_string(Transport t) {
  switch (t) {
    case Transport::BOTH: return "both";
    case Transport::SHM: return "shm";
    case Transport::UDP: return "udp";
    case Transport::CONFIGURED: return "profile";
  }
  return "unknown";
}

bool parse_transport(std::string_view s, Transport* out) {
  for (Transport t : {Transport::BOTH, Transport::SHM, Transport::UDP, Transport::CONFIGURED}) {
    if (s == to_string(t)) {
      *out = t;
      return true;
    }
  }
  return false;
}

fdds::DataWriterQos default_writer_qos(TopicId t, int history_depth) {
  fdds::DataWriterQos q = fdds::DATAWRITER_QOS_DEFAULT;
  fill_common(q, t, history_depth);
  q.publish_mode().kind = fdds::SYNCHRONOUS_PUBLISH_MODE;  // send from write(): lowest latency
  // A client unregisters a definition it no longer wants replayed (after its
  // removal, or after an ownership rejection): that must not dispose (= remove) it.
  if (t == TopicId::DEFINITION) q.writer_data_lifecycle().autodispose_unregistered_instances = false;
  return q;
}

fdds::DataReaderQos default_reader_qos(TopicId t, int history_depth) {
  fdds::DataReaderQos q = fdds::DATAREADER_QOS_DEFAULT;
  fill_common(q, t, history_depth);
  if (t == TopicId::ESTIMATE || t == TopicId::SOLUTION) {
    // KEEP_ALL within bounds, not KEEP_LAST. A reliable reader holds back every
    // later sample of a writer behind one lost in transport (a starved
    // receiver's full shared-memory port or socket) until the writer's next
    // heartbeat repairs it; a KEEP_LAST reader meanwhile replaced the oldest held
    // samples of each id beyond its depth, and then discarded the repaired one as
    // older than all it held: estimates that no service ever saw, and no status
    // told (contiguous runs of 100+ per OCP, Hardening.HeavyOverload... under
    // load). A KEEP_ALL reader at its limit rejects the sample instead
    // (on_sample_rejected) and does not acknowledge it: the writer sends it again.
    // The limit bounds what a writer that never fills its gaps can make it hold
    // per id (in all: that times max_instances, e.g. the service's --max-ids;
    // Fast DDS 2.9 accepts no smaller total).
    const int per_id = std::max(std::max(history_depth, 1), kReaderSamplesPerId);
    q.history().kind = fdds::KEEP_ALL_HISTORY_QOS;
    q.resource_limits().max_samples_per_instance = per_id;
    q.resource_limits().max_samples = 0;
  }
  return q;
}

void set_intraprocess_delivery(bool enabled) {
  using eprosima::fastrtps::xmlparser::XMLProfileManager;
  eprosima::fastrtps::LibrarySettingsAttributes s = XMLProfileManager::library_settings();
  s.intraprocess_delivery = enabled ? eprosima::fastrtps::INTRAPROCESS_FULL : eprosima::fastrtps::INTRAPROCESS_OFF;
  XMLProfileManager::library_settings(s);
}

std::unique_ptr<Participant> Participant::create(const ParticipantOptions& options, std::string* error) {
  auto fail = [&](const std::string& msg) -> std::unique_ptr<Participant> {
    if (error) *error = msg;
    return nullptr;
  };
  if (options.domain_id < 0 || options.domain_id > kMaxDomainId) {
    return fail("domain_id: " + std::to_string(options.domain_id) + " is outside 0.." + std::to_string(kMaxDomainId));
  }
  // Segments of participants deleted earlier on this host whose linger time is over.
  (void)shm_linger::sweep_expired();
  if (options.history_depth < 1) {
    return fail("history_depth: " + std::to_string(options.history_depth) + " must be >= 1");
  }
  fdds::DomainParticipantFactory* factory = fdds::DomainParticipantFactory::get_instance();
  std::unique_ptr<Participant> p(new Participant());
  p->options_ = options;

  (void)initial_default_participant_qos();  // snapshot before this participant's file is loaded
  if (!options.profile_file.empty()) {
    std::string why;
    if (!load_profile_file_once(options.profile_file, &why)) return fail("profile_file: " + why);
    p->xml_loaded_ = true;
  } else if (!options.participant_profile.empty()) {
    return fail("participant_profile: '" + options.participant_profile + "' given without a profile_file");
  }

  // Base QoS: the named profile, else the file's default one, else the process's
  // default participant QoS as it was before liftmpc loaded any profile file (it
  // includes a FASTRTPS_DEFAULT_PROFILES_FILE default profile). Loading a file
  // whose participant profile is marked default changes the factory's default
  // for every later participant of the process: taken as is, a participant
  // without a profile file, created after a DDS Security profile was loaded,
  // would silently authenticate with that file's identity.
  fdds::DomainParticipantQos qos = initial_default_participant_qos();
  std::string profile = options.participant_profile;
  if (profile.empty() && !options.profile_file.empty()) profile = default_participant_profile(options.profile_file);
  if (!profile.empty() && !ok(factory->get_participant_qos_from_profile(profile, qos))) {
    return fail("participant_profile: no participant profile named '" + profile + "' in '" + options.profile_file +
                "'");
  }
  p->participant_profile_ = profile;
  // ${NAME} in property values (e.g. the DDS Security file URIs of
  // profiles/secure.xml) come from the environment.
  for (auto& prop : qos.properties().properties()) {
    std::string why;
    if (!expand_env(prop.value(), &why)) {
      return fail("participant_profile: property " + prop.name() + " of profile '" + profile + "': " + why);
    }
  }
  for (const auto& prop : qos.properties().properties())
    if (prop.name() == "dds.sec.auth.plugin" && !prop.value().empty()) p->secure_ = true;
  qos.name(options.name);

  if (options.transport != Transport::CONFIGURED) {
    // Announce every 250 ms (Fast DDS: 3 s): when the answer to a new participant's
    // first announcement is lost, discovery waits for the next periodic one.
    qos.wire_protocol().builtin.discovery_config.leaseDuration_announcementperiod = kAnnouncementPeriod;
    auto& tr = qos.transport();
    tr.use_builtin_transports = false;
    tr.user_transports.clear();
    const bool shm = options.transport == Transport::BOTH || options.transport == Transport::SHM;
    const bool udp = options.transport == Transport::BOTH || options.transport == Transport::UDP;
    if (shm) {
      // Opening an existing shared-memory port, Fast DDS 2.9 waits for every
      // listener of the port to answer a health check; one that does not answer
      // within healthy_check_timeout_ms (default 1000) makes it remove the
      // segment and create a new one, under the live listeners, who then never
      // hear from the new participant. Under CPU starvation (a loaded robot
      // computer, the fresh-client test's busy loops) a live listener's watchdog
      // thread can miss 1 s: a fresh client on shared memory then never
      // discovered the service (1-2 of 50 in 3 of 18 runs). kShmHealthCheckMs
      // gives live listeners that long to answer.
      auto d = std::make_shared<SharedMemTransportDescriptor>();
      d->healthy_check_timeout_ms(kShmHealthCheckMs);
      tr.user_transports.push_back(d);
    }
    auto& builtin = qos.wire_protocol().builtin;
    builtin.initialPeersList.clear();
    builtin.metatrafficMulticastLocatorList.clear();
    builtin.metatrafficUnicastLocatorList.clear();
    qos.wire_protocol().default_unicast_locator_list.clear();
    qos.wire_protocol().default_multicast_locator_list.clear();
    if (shm && udp) {
      // Mixed transports: announce (and listen for announcements) on shared memory
      // too, so that a BOTH participant discovers SHM-only ones (and they it) as well
      // as UDP-only ones. The SHM locators are the SHM transport's own defaults (they
      // carry the host id); the SHM "multicast" locator is a shared-memory port, not
      // a network multicast group. An SHM-only and a UDP-only participant share no
      // transport and cannot discover each other (docs/dds.md).
      const std::unique_ptr<eprosima::fastdds::rtps::TransportInterface> t(
          SharedMemTransportDescriptor().create_transport());
      eprosima::fastrtps::rtps::LocatorList_t mc, uc;
      const uint32_t mc_port = qos.wire_protocol().port.getMulticastPort(static_cast<uint32_t>(options.domain_id));
      if (t && t->getDefaultMetatrafficMulticastLocators(mc, mc_port) && t->getDefaultMetatrafficUnicastLocators(uc, 0)) {
        for (const auto& l : mc) {
          builtin.metatrafficMulticastLocatorList.push_back(l);
          builtin.initialPeersList.push_back(l);
        }
        for (const auto& l : uc) builtin.metatrafficUnicastLocatorList.push_back(l);
      }
    }
    if (udp) {
      auto d = std::make_shared<UDPv4TransportDescriptor>();
      d->interfaceWhiteList = {"127.0.0.1"};
      d->maxInitialPeersRange = kInitialPeersRange;
      tr.user_transports.push_back(d);
      // Unicast discovery to 127.0.0.1 only: no multicast on any interface.
      eprosima::fastrtps::rtps::Locator_t peer;
      peer.kind = LOCATOR_KIND_UDPv4;
      eprosima::fastrtps::rtps::IPLocator::setIPv4(peer, 127, 0, 0, 1);
      builtin.initialPeersList.push_back(peer);
      // An explicit unicast metatraffic locator keeps Fast DDS from adding its
      // default multicast one (239.255.0.1): no multicast socket at all.
      eprosima::fastrtps::rtps::Locator_t meta = peer;
      meta.port = 0;  // chosen from the domain/participant id
      builtin.metatrafficUnicastLocatorList.push_back(meta);
    }
  }

  // With shared memory: a participant id claimed atomically among liftmpc
  // processes, whose port files do not exist (participant_ids.hpp); services
  // in 0..15, clients in 16..119. When none is free, or Fast DDS refuses the
  // id (a UDP-only peer holds its UDP ports), the next one, then Fast DDS's
  // automatic choice.
  const bool uses_shm = options.transport == Transport::BOTH || options.transport == Transport::SHM;
  if (uses_shm && qos.wire_protocol().participant_id < 0) {
    const bool service = options.service_limits;
    int first = service ? kServiceParticipantIdFirst : kClientParticipantIdFirst;
    const int last = service ? kServiceParticipantIdLast : kClientParticipantIdLast;
    for (int attempt = 0; attempt < 3 && p->participant_ == nullptr && first <= last; ++attempt) {
      ParticipantIdClaim claim = ParticipantIdClaim::claim(options.domain_id, first, last);
      if (!claim) break;
      first = claim.id() + 1;
      qos.wire_protocol().participant_id = claim.id();
      p->participant_ = factory->create_participant(options.domain_id, qos);
      if (p->participant_ != nullptr) p->id_claim_ = std::move(claim);
    }
    qos.wire_protocol().participant_id = -1;
  }
  if (p->participant_ == nullptr) p->participant_ = factory->create_participant(options.domain_id, qos);
  if (p->participant_ == nullptr) {
    return fail("participant: Fast DDS could not create a participant on domain " +
                std::to_string(options.domain_id) + " with transport " + to_string(options.transport) +
                (p->secure_ ? std::string(" and DDS Security (profile '") + profile +
                                  "'): check its certificate, key, governance and permissions files (Fast DDS "
                                  "printed the reason above; docs/security.md)"
                            : std::string()));
  }
  for (TopicId t : kAllTopics) {
    fdds::TypeSupport type = make_safe_type(t, options.service_limits);
    // Registered under the naming's type name (the wire's type name); the type
    // support itself is the same for both namings.
    if (!ok(type.register_type(p->participant_, p->type_name(t)))) {
      return fail(std::string("type: cannot register ") + p->type_name(t));
    }
    p->topics_[static_cast<int>(t)] =
        p->participant_->create_topic(p->topic_name(t), p->type_name(t), fdds::TOPIC_QOS_DEFAULT);
    if (p->topics_[static_cast<int>(t)] == nullptr) {
      return fail(std::string("topic: cannot create ") + p->topic_name(t));
    }
  }
  p->publisher_ = p->participant_->create_publisher(fdds::PUBLISHER_QOS_DEFAULT);
  p->subscriber_ = p->participant_->create_subscriber(fdds::SUBSCRIBER_QOS_DEFAULT);
  if (p->publisher_ == nullptr || p->subscriber_ == nullptr) return fail("participant: cannot create publisher/subscriber");
  return p;
}

Participant::~Participant() {
  if (participant_ == nullptr) return;
  // Detach listeners first so no callback runs into a destroyed object (the writers' below).
  if (subscriber_) {
    std::vector<fdds::DataReader*> readers;
    subscriber_->get_datareaders(readers);
    for (auto* r : readers) r->set_listener(nullptr);
  }
  // Empty every writer's history first. Fast DDS 2.9.1's RTPSWriter::deinit releases
  // the history's samples without the writer's lock while a periodic heartbeat may still
  // walk them (add_gaps_for_holes_in_history_), and that walk can then loop forever on a
  // released sample: the deletion hung (1 run in ~12 of the 2000-id test, and again at
  // load 12 after the test's own mitigation; docs/dds.md "Removed ids"; fixed upstream in
  // 2.13, eProsima/Fast-DDS #4076). clear_history() removes the samples under the
  // writer's lock, so deinit has none left to release. Deleting a writer never waited for
  // its samples to be acknowledged, so nothing that would have been delivered is lost.
  if (publisher_) {
    std::vector<fdds::DataWriter*> writers;
    publisher_->get_datawriters(writers);
    for (auto* w : writers) {
      w->set_listener(nullptr);
      size_t removed = 0;
      (void)w->clear_history(&removed);
    }
  }
  participant_->delete_contained_entities();
  // Fast DDS 2.9 unlinks this participant's shared-memory segment as it deletes
  // it, and a peer that had not yet read our last messages would then stall
  // (shm_linger.hpp): keep the segment readable for linger_time().
  const auto linger = shm_linger::linger_time();
  shm_linger::Hold hold;
  if (linger.count() > 0) hold = shm_linger::hold_own_segments();
  fdds::DomainParticipantFactory::get_instance()->delete_participant(participant_);
  participant_ = nullptr;
  if (linger.count() > 0) {
    (void)shm_linger::release(hold, linger);
    (void)shm_linger::sweep_expired();
  }
}

fdds::DataWriterQos Participant::writer_qos(TopicId t) const {
  fdds::DataWriterQos q;
  if (xml_loaded_ && ok(publisher_->get_datawriter_qos_from_profile(dds::topic_name(t), q))) {
    return q;
  }
  return default_writer_qos(t, options_.history_depth);
}

fdds::DataReaderQos Participant::reader_qos(TopicId t) const {
  fdds::DataReaderQos q;
  if (xml_loaded_ && ok(subscriber_->get_datareader_qos_from_profile(dds::topic_name(t), q))) {
    return q;
  }
  return default_reader_qos(t, options_.history_depth);
}

fdds::DataWriter* Participant::create_writer(TopicId t, fdds::DataWriterListener* listener,
                                             const fdds::StatusMask& mask, std::string* error) {
  fdds::DataWriter* w = publisher_->create_datawriter(topic(t), writer_qos(t), listener, mask);
  if (w == nullptr && error) *error = std::string("writer: cannot create a writer on ") + topic_name(t) + " (QoS inconsistent?)";
  return w;
}

fdds::DataReader* Participant::create_reader(TopicId t, fdds::DataReaderListener* listener,
                                             const fdds::StatusMask& mask, std::string* error) {
  fdds::DataReader* r = subscriber_->create_datareader(topic(t), reader_qos(t), listener, mask);
  if (r == nullptr && error) *error = std::string("reader: cannot create a reader on ") + topic_name(t) + " (QoS inconsistent?)";
  return r;
}

void Participant::delete_writer(fdds::DataWriter* w) {
  if (w == nullptr) return;
  w->set_listener(nullptr);
  publisher_->delete_datawriter(w);
}

void Participant::delete_reader(fdds::DataReader* r) {
  if (r == nullptr) return;
  r->set_listener(nullptr);
  subscriber_->delete_datareader(r);
}

bool Participant::write_on(TopicId t, fdds::DataWriter* writer, const void* sample) {
  const int i = static_cast<int>(t);
  if (writer == nullptr || writer->get_topic() != topics_[i]) return false;
  std::lock_guard<std::mutex> lock(write_mutex_[i]);
  // DataWriter::write(void*) returns bool in Fast DDS 2.9 (not ReturnCode_t:
  // wrapping it in ok() turned true into RETCODE_ERROR). It does not modify the
  // sample (the parameter is non-const in 2.9 only).
  return writer->write(const_cast<void*>(sample));
}

bool Participant::write(fdds::DataWriter* w, const msg::OcpDefinition& s) { return write_on(TopicId::DEFINITION, w, &s); }
bool Participant::write(fdds::DataWriter* w, const msg::OcpStatus& s) { return write_on(TopicId::STATUS, w, &s); }
bool Participant::write(fdds::DataWriter* w, const msg::OcpRemoval& s) { return write_on(TopicId::REMOVAL, w, &s); }
bool Participant::write(fdds::DataWriter* w, const msg::StateEstimate& s) { return write_on(TopicId::ESTIMATE, w, &s); }
bool Participant::write(fdds::DataWriter* w, const msg::RtiSolution& s) { return write_on(TopicId::SOLUTION, w, &s); }
bool Participant::write(fdds::DataWriter* w, const msg::ServiceDiagnostics& s) {
  return write_on(TopicId::DIAGNOSTICS, w, &s);
}

std::string Participant::describe() const {
  std::string s = "domain " + std::to_string(options_.domain_id) + ", transport " + to_string(options_.transport);
  s += options_.transport == Transport::CONFIGURED ? " (as configured)" : " (loopback only)";
  s += ", profile " + (options_.profile_file.empty() ? std::string("none") : options_.profile_file);
  if (!participant_profile_.empty()) s += " (participant profile " + participant_profile_ + ")";
  if (secure_) s += ", DDS Security on";
  if (options_.naming == Naming::ROS2) s += ", ROS 2 names";
  return s;
}

}  // namespace liftmpc::dds
