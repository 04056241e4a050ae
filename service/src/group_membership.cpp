#include "group_membership.hpp"

#include <array>
#include <cstring>
#include <exception>
#include <map>
#include <mutex>

#include "liftmpc/dds/convert.hpp"
#include "liftmpc/dds/participant.hpp"
#include "liftmpc/msg/liftmpc.h"

namespace liftmpc::service {

namespace fdds = eprosima::fastdds::dds;
using dds::TopicId;

namespace {

constexpr const char* kMemberTopic = "liftmpc/group/member";

using WriterKey = std::array<unsigned char, 16>;
WriterKey key_of(const eprosima::fastrtps::rtps::InstanceHandle_t& h) {
  WriterKey k{};
  const auto& g = static_cast<const eprosima::fastrtps::rtps::GUID_t&>(h);
  std::memcpy(k.data(), g.guidPrefix.value, 12);
  std::memcpy(k.data() + 12, g.entityId.value, 4);
  return k;
}

// MANUAL_BY_TOPIC, not AUTOMATIC: in Fast DDS 2.9 a reader-side assertion of
// ONE automatic writer asserts EVERY automatic writer the participant tracks
// (LivelinessManager::assert_liveliness(guid, ...) loops over all writers of
// the kind; WLPListener asserts all of them on any participant's liveliness
// message), so a killed member's writer stayed "alive" as long as any other
// member lived: it was dropped only when its participant's lease (20 s)
// ended. Fixed upstream in 2.14.1 (eProsima/Fast-DDS #4501). A MANUAL_BY_TOPIC
// writer is asserted alone: by each announcement (re-written every lease / 4
// by the group thread, GroupMembership::announce).
template <class Q>
void set_liveliness(Q& q, double lease_ms) {
  q.liveliness().kind = fdds::MANUAL_BY_TOPIC_LIVELINESS_QOS;
  q.liveliness().lease_duration = eprosima::fastrtps::Duration_t(lease_ms * 1e-3);
  q.liveliness().announcement_period = eprosima::fastrtps::Duration_t(lease_ms * 0.25e-3);
}

}  // namespace

struct GroupMembership::Impl : fdds::DataReaderListener {
  dds::Participant* part = nullptr;
  MembershipOptions opts;
  std::function<void()> on_change;
  std::function<void(const std::string&)> log;
  std::function<void(const std::string&, int32_t, double)> on_foreign_status;
  fdds::Topic* topic = nullptr;
  fdds::DataReader* status_reader = nullptr;
  fdds::DataWriter* writer = nullptr;
  fdds::DataReader* reader = nullptr;
  WriterKey own{};

  struct Member {
    std::string name;
    bool alive = true;
    int capacity = 0;
    double workers = 0;
  };
  // ", solves W at once" in an announcement's message; 0 when absent or bad.
  static double parse_workers(const std::string& message) {
    const std::string tag = ", solves ";
    const auto p = message.find(tag);
    if (p == std::string::npos) return 0;
    double v = 0;
    std::size_t i = p + tag.size(), digits = 0;
    while (i < message.size() && message[i] >= '0' && message[i] <= '9' && digits < 6) {
      v = v * 10 + (message[i] - '0');
      ++i;
      ++digits;
    }
    if (i < message.size() && message[i] == '.') {
      double f = 0.1;
      for (++i; i < message.size() && message[i] >= '0' && message[i] <= '9' && f > 1e-6; ++i, f *= 0.1)
        v += f * (message[i] - '0');
    }
    return digits == 0 ? 0 : v;
  }
  // ", capacity N OCPs" in an announcement's message; 0 when absent or bad.
  static int parse_capacity(const std::string& message) {
    const std::string tag = ", capacity ";
    const auto p = message.find(tag);
    if (p == std::string::npos) return 0;
    long v = 0;
    std::size_t i = p + tag.size(), digits = 0;
    while (i < message.size() && message[i] >= '0' && message[i] <= '9' && digits < 9) {
      v = v * 10 + (message[i] - '0');
      ++i;
      ++digits;
    }
    return digits == 0 ? 0 : static_cast<int>(v);
  }
  mutable std::mutex m;
  std::map<WriterKey, Member> writers;  // every remote announcement writer seen
  bool stopped = false;

  void changed() {
    try {
      if (on_change) on_change();
    } catch (...) {
    }
  }
  void say(const std::string& line) {
    try {
      if (log) log(line);
    } catch (...) {
    }
  }

  void on_data_available(fdds::DataReader* r) override {
    if (r == status_reader) {
      take_statuses(r);
      return;
    }
    try {
      msg::OcpStatus s;
      fdds::SampleInfo info;
      bool any = false;
      while (dds::ok(r->take_next_sample(&s, &info))) {
        const WriterKey w = key_of(info.publication_handle);
        if (w == own) continue;
        std::lock_guard<std::mutex> l(m);
        if (stopped) return;
        if (info.valid_data) {
          if (s.ocp_id().empty() || s.ocp_id().size() > 255) continue;
          Member& mb = writers[w];
          const int capacity = parse_capacity(s.message());
          const double workers = parse_workers(s.message());
          const bool fresh = mb.name != s.ocp_id() || !mb.alive || mb.capacity != capacity || mb.workers != workers;
          mb.capacity = capacity;
          mb.workers = workers;
          if (mb.name.empty()) say("group: service '" + s.ocp_id() + "' joined (" + s.message() + ")");
          if (s.ocp_id() == opts.name)
            say("error: group: another service is also named '" + opts.name +
                "': names must be unique in a domain (option --name)");
          mb.name = s.ocp_id();
          mb.alive = true;
          any = any || fresh;
        } else if (info.instance_state != fdds::ALIVE_INSTANCE_STATE) {
          auto it = writers.find(w);
          if (it != writers.end()) {
            say("group: service '" + it->second.name + "' left");
            writers.erase(it);
            any = true;
          }
        }
      }
      if (any) changed();
    } catch (const std::exception& ex) {
      say(std::string("error: group member listener: ") + ex.what());
    } catch (...) {
      say("error: group member listener: unknown exception");
    }
  }

  void take_statuses(fdds::DataReader* r) {
    try {
      msg::OcpStatus s;
      fdds::SampleInfo info;
      while (dds::ok(r->take_next_sample(&s, &info))) {
        if (!info.valid_data || s.service() == opts.name) continue;
        if (s.code() < 0 || s.code() > 2) continue;  // ACCEPTED / REJECTED claims, REMOVED
        {
          std::lock_guard<std::mutex> l(m);
          if (stopped) return;
        }
        if (on_foreign_status) on_foreign_status(s.ocp_id(), s.code(), s.step_cpu_us());
      }
    } catch (const std::exception& ex) {
      say(std::string("error: group status listener: ") + ex.what());
    } catch (...) {
      say("error: group status listener: unknown exception");
    }
  }

  void on_liveliness_changed(fdds::DataReader*, const fdds::LivelinessChangedStatus& st) override {
    const WriterKey w = key_of(st.last_publication_handle);
    if (w == own) return;
    bool any = false;
    {
      std::lock_guard<std::mutex> l(m);
      if (stopped) return;
      auto it = writers.find(w);
      if (it == writers.end()) return;  // its first sample will add it
      const bool alive = st.alive_count_change > 0 || (st.alive_count_change == 0 && st.not_alive_count_change < 0);
      const bool lost = st.alive_count_change < 0 || st.not_alive_count_change > 0;
      if (alive && !it->second.alive) {
        it->second.alive = true;
        say("group: service '" + it->second.name + "' is alive again");
        any = true;
      } else if (lost && it->second.alive) {
        it->second.alive = false;
        say("group: service '" + it->second.name + "' lost its liveliness (lease " +
            std::to_string(static_cast<int>(opts.lease_ms)) + " ms)");
        any = true;
      }
    }
    if (any) changed();
  }

  void on_subscription_matched(fdds::DataReader*, const fdds::SubscriptionMatchedStatus& st) override {
    if (st.current_count_change >= 0) return;
    const WriterKey w = key_of(st.last_publication_handle);
    bool any = false;
    {
      std::lock_guard<std::mutex> l(m);
      if (stopped) return;
      auto it = writers.find(w);
      if (it != writers.end()) {
        say("group: service '" + it->second.name + "' is gone (unmatched)");
        writers.erase(it);
        any = true;
      }
    }
    if (any) changed();
  }
};

GroupMembership::GroupMembership(std::unique_ptr<Impl> impl) : impl_(std::move(impl)) {}

GroupMembership::~GroupMembership() { stop(); }

std::unique_ptr<GroupMembership> GroupMembership::create(dds::Participant& participant,
                                                         const MembershipOptions& options,
                                                         std::function<void()> on_change,
                                                         std::function<void(const std::string&)> log,
                                                         std::function<void(const std::string&, int32_t, double)> on_foreign_status,
                                                         std::string* error) {
  auto fail = [&](const std::string& m) -> std::unique_ptr<GroupMembership> {
    if (error) *error = "group: " + m;
    return nullptr;
  };
  if (options.name.empty()) return fail("the service name must not be empty");
  if (!(options.lease_ms >= 10 && options.lease_ms <= 3.6e6))
    return fail("lease " + std::to_string(options.lease_ms) + " ms is outside 10..3600000");
  auto impl = std::make_unique<Impl>();
  impl->part = &participant;
  impl->opts = options;
  impl->on_change = std::move(on_change);
  impl->log = std::move(log);
  impl->on_foreign_status = std::move(on_foreign_status);
  fdds::DomainParticipant* p = participant.participant();
  // The participant's naming (Naming::ROS2: "rt/liftmpc/group/member", type
  // liftmpc::msg::dds_::OcpStatus_), like every other liftmpc topic.
  const std::string topic_name =
      participant.options().naming == dds::Naming::ROS2 ? std::string("rt/") + kMemberTopic : kMemberTopic;
  impl->topic = p->create_topic(topic_name, participant.type_name(TopicId::STATUS), fdds::TOPIC_QOS_DEFAULT);
  if (!impl->topic) return fail("cannot create the topic " + topic_name);

  fdds::DataWriterQos wq = dds::default_writer_qos(TopicId::STATUS, 1);
  set_liveliness(wq, options.lease_ms);
  impl->writer = participant.publisher()->create_datawriter(impl->topic, wq, nullptr, fdds::StatusMask::none());
  if (!impl->writer) return fail(std::string("cannot create the writer of ") + kMemberTopic);
  impl->own = key_of(impl->writer->get_instance_handle());

  fdds::DataReaderQos rq = dds::default_reader_qos(TopicId::STATUS, 1);
  set_liveliness(rq, options.lease_ms);
  impl->reader = participant.subscriber()->create_datareader(
      impl->topic, rq, impl.get(),
      fdds::StatusMask::data_available() << fdds::StatusMask::liveliness_changed()
                                         << fdds::StatusMask::subscription_matched());
  if (!impl->reader) return fail(std::string("cannot create the reader of ") + kMemberTopic);

  impl->status_reader = participant.subscriber()->create_datareader(
      participant.topic(TopicId::STATUS), participant.reader_qos(TopicId::STATUS), impl.get(),
      fdds::StatusMask::data_available());
  if (!impl->status_reader) return fail("cannot create the reader of liftmpc/ocp/status");

  msg::OcpStatus s;
  s.ocp_id(options.name);
  s.code(static_cast<int32_t>(0));
  s.message(options.info);
  s.service(options.name);
  if (!impl->writer->write(&s)) return fail("cannot publish the announcement");
  return std::unique_ptr<GroupMembership>(new GroupMembership(std::move(impl)));
}

std::vector<std::string> GroupMembership::live() const {
  std::vector<std::string> out{impl_->opts.name};
  std::lock_guard<std::mutex> l(impl_->m);
  for (const auto& [w, mb] : impl_->writers)
    if (mb.alive && !mb.name.empty()) out.push_back(mb.name);
  return out;
}

std::map<std::string, int> GroupMembership::capacities() const {
  std::map<std::string, int> out{{impl_->opts.name, Impl::parse_capacity(impl_->opts.info)}};
  std::lock_guard<std::mutex> l(impl_->m);
  for (const auto& [w, mb] : impl_->writers)
    if (mb.alive && !mb.name.empty()) out[mb.name] = mb.capacity;
  return out;
}

std::map<std::string, double> GroupMembership::worker_capacities() const {
  std::map<std::string, double> out{{impl_->opts.name, Impl::parse_workers(impl_->opts.info)}};
  std::lock_guard<std::mutex> l(impl_->m);
  for (const auto& [w, mb] : impl_->writers)
    if (mb.alive && !mb.name.empty()) out[mb.name] = mb.workers;
  return out;
}

void GroupMembership::announce() {
  Impl& i = *impl_;
  {
    std::lock_guard<std::mutex> l(i.m);
    if (i.stopped) return;
  }
  msg::OcpStatus s;
  s.ocp_id(i.opts.name);
  s.message(i.opts.info);
  s.service(i.opts.name);
  i.writer->write(&s);  // the group thread only (create() before it starts)
}

void GroupMembership::stop() {
  Impl& i = *impl_;
  {
    std::lock_guard<std::mutex> l(i.m);
    if (i.stopped) return;
    i.stopped = true;
  }
  if (i.reader) i.reader->set_listener(nullptr);
  if (i.status_reader) i.status_reader->set_listener(nullptr);
  if (i.writer) {
    msg::OcpStatus s;
    s.ocp_id(i.opts.name);
    i.writer->dispose(&s, eprosima::fastrtps::rtps::InstanceHandle_t());
    // Give the disposal a moment to reach the others (reliable; best effort
    // here: a service that stops is not held up for long).
    i.writer->wait_for_acknowledgments(eprosima::fastrtps::Duration_t(0, 200000000));
  }
}

}  // namespace liftmpc::service
