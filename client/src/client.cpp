// liftmpc::client implementation: one liftmpc::dds::Participant; the writers
// (definitions, removals, estimates) and readers (statuses, solutions) are
// created on first use, so a participant whose DDS Security permissions allow
// only estimates and solutions can solve and subscribe.
//
// The first-sample window (docs/client.md): a writer's publication-matched
// callback does not prove that the remote reader has matched the writer, nor
// that the service's solution writer has matched this client's reader; an
// estimate sent in that window may wait for a heartbeat (~3 s) or its answer
// may never be sent to this client. Before the first estimate (and again after
// a new service endpoint matched) the client therefore sends probe estimates for
// its own reserved id "liftmpc/probe/<participant GUID prefix>" until one is
// answered (any status: normally UNKNOWN_OCP). An answered probe proves both
// paths; probes are resent with a growing interval (10 ms, doubling, at most
// 200 ms) and are never delivered to subscriptions.
//
// Synchronization (see the thread-safety note of client.hpp):
// - mu_ guards the pending solves, the status waiters, the sequence counters
//   and the matched counts; cv_ signals status arrivals and matches.
// - dispatch_mu_ (recursive) is held while subscription callbacks run, so that
//   Subscription::cancel() can wait for a running callback, also from inside one.
// - ep_mu creates the endpoints (once each, on first use).
// - take_mu_ serializes taking samples of one reader (listener threads of
//   different transports may call on_data_available concurrently).
#include "liftmpc/client.hpp"

#include <algorithm>
#include <array>
#include <atomic>
#include <condition_variable>
#include <functional>
#include <map>
#include <mutex>
#include <sstream>
#include <thread>
#include <utility>

#include <fastdds/dds/core/status/PublicationMatchedStatus.hpp>
#include <fastdds/dds/core/status/SubscriptionMatchedStatus.hpp>
#include <fastdds/rtps/common/Time_t.h>

#include "liftmpc/dds/convert.hpp"
#include "liftmpc/dds/participant.hpp"

namespace liftmpc::client {

namespace fdds = eprosima::fastdds::dds;
using clock = std::chrono::steady_clock;

Transport parse_transport(const std::string& name) {
  if (name == "both") return Transport::BOTH;
  if (name == "shm") return Transport::SHM;
  if (name == "udp") return Transport::UDP;
  if (name == "profile") return Transport::CONFIGURED;
  throw std::invalid_argument("transport: unknown value '" + name + "' (expected both, shm, udp or profile)");
}

namespace {

dds::Transport to_dds(Transport t) {
  switch (t) {
    case Transport::BOTH: return dds::Transport::BOTH;
    case Transport::SHM: return dds::Transport::SHM;
    case Transport::UDP: return dds::Transport::UDP;
    case Transport::CONFIGURED: return dds::Transport::CONFIGURED;
  }
  return dds::Transport::BOTH;
}

}  // namespace

/// The names are the participant helper's (one spelling for the CLI, the service and the client).
const char* to_string(Transport t) { return dds::to_string(to_dds(t)); }

namespace {

/// Wall-clock time as Fast DDS stamps samples (source_timestamp), in ns.
int64_t dds_now_ns() {
  eprosima::fastrtps::Time_t t;
  eprosima::fastrtps::Time_t::now(t);
  return t.to_ns();
}

constexpr const char* kProbePrefix = "liftmpc/probe/";
constexpr Milliseconds kProbeFirstInterval{10};
constexpr Milliseconds kProbeMaxInterval{200};

struct PendingSolve {
  std::promise<RtiSolution> promise;
  clock::time_point deadline;
  std::string what;     // for the timeout message
  uint64_t write_no = 0;  // its estimate was the write_no-th of its OCP by this client (0: not written yet)
  bool dropped = false;   // left the writer's history unacknowledged (DroppedError at the deadline)
};

struct StatusWaiter {
  std::string ocp_id;
  int64_t after_ns = 0;                 // only statuses written after this (source timestamp)
  std::vector<OcpStatusCode> codes;     // accepted answers
  bool done = false;
  OcpStatus status;
};

struct SubEntry {
  std::string ocp_id;  // empty: every OCP
  SolutionCallback cb;        // a solution subscription, or
  DiagnosticsCallback diag_cb;  // a diagnostics subscription
  std::atomic<bool> active{true};
};

struct LatestDiagnostics {
  fdds::InstanceHandle_t handle;
  ServiceDiagnostics sample;
  clock::time_point received;
};

/// A service whose last sample is older than this is not listed (crashed or
/// unreachable: a cleanly stopped one disposes its instance at once).
clock::duration stale_after(const ServiceDiagnostics& d) {
  using namespace std::chrono;
  return duration_cast<clock::duration>(duration<double>(std::max(3.0, 3.0 * d.period_s)));
}

}  // namespace

struct Subscription::State {
  std::weak_ptr<Client::Impl> impl;
  uint64_t id = 0;
};

struct Client::Impl final : fdds::DataReaderListener, fdds::DataWriterListener {
  int domain = 0;
  ClientOptions options;
  std::unique_ptr<dds::Participant> part;
  fdds::DataWriter* def_w = nullptr;
  fdds::DataWriter* rem_w = nullptr;
  fdds::DataWriter* est_w = nullptr;
  fdds::DataReader* status_r = nullptr;
  fdds::DataReader* sol_r = nullptr;
  fdds::DataReader* diag_r = nullptr;

  std::mutex mu;
  std::condition_variable cv;
  std::map<std::pair<std::string, uint64_t>, PendingSolve> pending;
  std::vector<StatusWaiter*> status_waiters;
  std::map<std::string, uint64_t> next_seq;  // next automatic sequence per OCP
  // Estimates written per OCP (mu, under est_write_mu): the writer's KEEP_LAST
  // history holds the last kEstimateBacklog of each, so the n-th write of an
  // OCP pushes out its (n - kEstimateBacklog)-th (see note_estimate_written).
  std::map<std::string, uint64_t> estimates_written;
  std::mutex est_write_mu;  // an estimate write and its count, in one order
  // The last sequences delivered per OCP (mu): an answer repeated by another
  // service (an EXCLUSIVE-ownership switch between a primary and its hot
  // standby while both answered the same estimate, docs/scale-out.md) is
  // dropped, so every estimate gets exactly one answer here. 256 answers (5 s
  // of a 50 Hz loop, 4.3 KB per OCP): a starved reader got repeats more than 16
  // answers late (9 and 19 delivered twice in two `liftmpc-bench group` runs
  // under load with the 16 of before).
  struct RecentAnswers {
    static constexpr std::size_t kWindow = 256;
    std::array<uint64_t, kWindow> seq{}, from{};  // sequence, hash of the answering service
    std::array<bool, kWindow> used{};
    std::size_t next = 0;
    // True when `s` was delivered from another service (a repeat by the same
    // service, e.g. a retried request, is delivered).
    bool repeated(uint64_t s, uint64_t service) const {
      for (std::size_t i = 0; i < seq.size(); ++i)
        if (used[i] && seq[i] == s && from[i] != service) return true;
      return false;
    }
    void add(uint64_t s, uint64_t service) {
      seq[next] = s;
      from[next] = service;
      used[next] = true;
      next = (next + 1) % seq.size();
    }
  };
  static constexpr std::size_t kMaxTrackedOcps = 1024;
  std::map<std::string, RecentAnswers> recent_answers;
  int matched_def = 0, matched_rem = 0, matched_est = 0, matched_status = 0, matched_sol = 0;
  bool stopping = false;
  // Probe handshake (mu): the solve path is confirmed once a probe is answered;
  // a newly matched service endpoint on the estimate / solution topic clears it.
  std::string probe_id;
  bool path_confirmed = false;
  uint64_t probe_seq = 0;
  clock::time_point next_probe_at{};
  Milliseconds probe_interval{kProbeFirstInterval};
  uint64_t probes_sent = 0;

  std::mutex ep_mu;  // endpoint creation

  std::recursive_mutex dispatch_mu;
  std::mutex subs_mu;
  std::map<uint64_t, std::shared_ptr<SubEntry>> subs;
  uint64_t next_sub_id = 1;

  std::mutex take_sol_mu, take_status_mu;
  // Serializes definition writes and unregistrations (both compute the key with
  // the type support's shared key buffer; Participant::write covers writes only).
  std::mutex def_mu;
  msg::RtiSolution sol_msg;  // reused (take_sol_mu)
  msg::OcpStatus status_msg; // reused (take_status_mu)
  std::mutex take_diag_mu;
  msg::ServiceDiagnostics diag_msg;           // reused (take_diag_mu)
  std::vector<LatestDiagnostics> latest_diag; // mu: the newest sample per live service
  uint64_t diag_received = 0;                 // mu

  std::thread reaper;

  ~Impl() override { shutdown(); }

  void shutdown() {
    {
      std::lock_guard<std::mutex> lk(mu);
      if (stopping) return;
      stopping = true;
    }
    cv.notify_all();
    if (reaper.joinable()) reaper.join();
    // Destroy the participant (and its endpoints) before the listeners (this object) go away.
    part.reset();
    std::lock_guard<std::mutex> lk(mu);
    for (auto& [key, p] : pending)
      p.promise.set_exception(std::make_exception_ptr(Error(p.what + ": the client was destroyed")));
    pending.clear();
  }

  std::string where() const { return part ? part->describe() : "domain " + std::to_string(domain); }

  /// Why a service may be invisible although it runs: appended to "no service
  /// matched" messages. Participants discover each other only over a transport
  /// both have: `both` reaches `shm` and `udp`, but `shm` and `udp` never meet.
  std::string unmatched_hint() const {
    switch (options.transport) {
      case Transport::SHM:
        return "; this client uses shared memory only: a service started with --transport udp cannot be "
               "discovered (use both on one side)";
      case Transport::UDP:
        return "; this client uses UDP only: a service started with --transport shm cannot be discovered "
               "(use both on one side)";
      case Transport::BOTH: return "";
      case Transport::CONFIGURED: return "; check that the XML profile's transports match the service's";
    }
    return "";
  }

  // --- matching -------------------------------------------------------------------
  // Endpoints are told apart by topic name: callbacks may arrive before
  // create_writer / create_reader have returned their pointers.
  // A participant uses one naming (ClientOptions::ros2_names): either name is this topic.
  static bool is_topic(const std::string& name, dds::TopicId t) {
    return name == dds::topic_name(t) || name == dds::topic_name(t, dds::Naming::ROS2);
  }

  void reset_probe() {  // mu held
    path_confirmed = false;
    probe_interval = kProbeFirstInterval;
    next_probe_at = clock::time_point{};
  }

  void on_publication_matched(fdds::DataWriter* w, const fdds::PublicationMatchedStatus& s) override {
    const std::string name = w->get_topic()->get_name();
    {
      std::lock_guard<std::mutex> lk(mu);
      if (is_topic(name, dds::TopicId::DEFINITION)) matched_def = s.current_count;
      else if (is_topic(name, dds::TopicId::REMOVAL)) matched_rem = s.current_count;
      else if (is_topic(name, dds::TopicId::ESTIMATE)) {
        matched_est = s.current_count;
        if (s.current_count_change > 0) reset_probe();  // a new reader: confirm again
      }
    }
    cv.notify_all();
  }
  void on_subscription_matched(fdds::DataReader* r, const fdds::SubscriptionMatchedStatus& s) override {
    const std::string name = r->get_topicdescription()->get_name();
    {
      std::lock_guard<std::mutex> lk(mu);
      if (is_topic(name, dds::TopicId::STATUS)) matched_status = s.current_count;
      else if (is_topic(name, dds::TopicId::SOLUTION)) {
        matched_sol = s.current_count;
        if (s.current_count_change > 0) reset_probe();
      }
    }
    cv.notify_all();
  }

  /// Waits (mu held through lk) until pred() or the deadline. True if pred().
  template <class Pred>
  bool wait_until(std::unique_lock<std::mutex>& lk, clock::time_point deadline, Pred pred) {
    return cv.wait_until(lk, deadline, [&] { return stopping || pred(); }) && !stopping;
  }

  // --- data -----------------------------------------------------------------------
  void on_data_available(fdds::DataReader* r) override {
    const std::string name = r->get_topicdescription()->get_name();
    if (is_topic(name, dds::TopicId::SOLUTION)) take_solutions(r);
    else if (is_topic(name, dds::TopicId::STATUS)) take_statuses(r);
    else if (is_topic(name, dds::TopicId::DIAGNOSTICS)) take_diagnostics(r);
  }

  void take_diagnostics(fdds::DataReader* r) {
    std::lock_guard<std::mutex> tk(take_diag_mu);
    fdds::SampleInfo info;
    while (dds::ok(r->take_next_sample(&diag_msg, &info))) {
      if (!info.valid_data) {
        // The service stopped (its writer is gone) or disposed its instance.
        if (info.instance_state != fdds::ALIVE_INSTANCE_STATE) {
          std::lock_guard<std::mutex> lk(mu);
          latest_diag.erase(std::remove_if(latest_diag.begin(), latest_diag.end(),
                                           [&](const LatestDiagnostics& l) { return l.handle == info.instance_handle; }),
                            latest_diag.end());
        }
        continue;
      }
      ServiceDiagnostics d;
      dds::from_msg(diag_msg, d);
      {
        std::lock_guard<std::mutex> lk(mu);
        auto it = std::find_if(latest_diag.begin(), latest_diag.end(),
                               [&](const LatestDiagnostics& l) { return l.handle == info.instance_handle; });
        if (it == latest_diag.end()) latest_diag.push_back({info.instance_handle, d, clock::now()});
        else {
          it->sample = d;
          it->received = clock::now();
        }
        ++diag_received;
      }
      cv.notify_all();
      dispatch_diagnostics(d);
    }
  }

  void dispatch_diagnostics(const ServiceDiagnostics& d) {
    std::vector<std::shared_ptr<SubEntry>> targets;
    {
      std::lock_guard<std::mutex> lk(subs_mu);
      for (auto& [id, e] : subs)
        if (e->diag_cb) targets.push_back(e);
    }
    if (targets.empty()) return;
    std::lock_guard<std::recursive_mutex> dl(dispatch_mu);
    for (auto& e : targets) {
      if (!e->active.load()) continue;
      try {
        e->diag_cb(d);
      } catch (...) {
      }
    }
  }

  void take_solutions(fdds::DataReader* r) {
    std::lock_guard<std::mutex> tk(take_sol_mu);
    fdds::SampleInfo info;
    while (dds::ok(r->take_next_sample(&sol_msg, &info))) {
      if (!info.valid_data) continue;
      RtiSolution sol;
      std::string err;
      if (!dds::from_msg(sol_msg, sol, &err)) {
        // An out-of-range status from a foreign writer: deliver it with the reason.
        if (sol.message.empty()) sol.message = err;
      }
      if (is_probe_id(sol.ocp_id)) {
        // Probe answers (this client's or another's) are never dispatched.
        if (sol.ocp_id == probe_id) {
          {
            std::lock_guard<std::mutex> lk(mu);
            path_confirmed = true;
          }
          cv.notify_all();
        }
        continue;
      }
      {
        std::lock_guard<std::mutex> lk(mu);
        // Bounded whatever the wire carries: answers for many distinct ids (any
        // participant may write on liftmpc/solution) evict the tracking of
        // another id rather than grow the map (at most kMaxTrackedOcps x 4.3 KB).
        if (recent_answers.size() >= kMaxTrackedOcps && recent_answers.find(sol.ocp_id) == recent_answers.end())
          recent_answers.erase(recent_answers.begin());
        RecentAnswers& ra = recent_answers[sol.ocp_id];
        const uint64_t from = std::hash<std::string>{}(sol.service);
        if (ra.repeated(sol.sequence, from)) continue;  // answered already, by the other stream
        ra.add(sol.sequence, from);
        uint64_t& nx = next_seq[sol.ocp_id];
        nx = std::max(nx, sol.sequence + 1);
        auto it = pending.find({sol.ocp_id, sol.sequence});
        if (it != pending.end()) {
          it->second.promise.set_value(sol);
          pending.erase(it);
        }
      }
      dispatch(sol);
    }
  }

  void dispatch(const RtiSolution& sol) {
    std::vector<std::shared_ptr<SubEntry>> targets;
    {
      std::lock_guard<std::mutex> lk(subs_mu);
      for (auto& [id, e] : subs)
        if (e->cb && (e->ocp_id.empty() || e->ocp_id == sol.ocp_id)) targets.push_back(e);
    }
    if (targets.empty()) return;
    std::lock_guard<std::recursive_mutex> dl(dispatch_mu);
    for (auto& e : targets) {
      if (!e->active.load()) continue;
      try {
        e->cb(sol);
      } catch (...) {
        // A throwing callback must not take down the DDS listener thread.
      }
    }
  }

  void take_statuses(fdds::DataReader* r) {
    std::lock_guard<std::mutex> tk(take_status_mu);
    fdds::SampleInfo info;
    while (dds::ok(r->take_next_sample(&status_msg, &info))) {
      if (!info.valid_data) continue;
      OcpStatus st;
      std::string err;
      if (!dds::from_msg(status_msg, st, &err) && st.message.empty()) st.message = err;
      const int64_t ts = info.source_timestamp.to_ns();
      bool any = false;
      {
        std::lock_guard<std::mutex> lk(mu);
        for (StatusWaiter* w : status_waiters) {
          if (w->done || w->ocp_id != st.ocp_id || ts < w->after_ns) continue;
          if (std::find(w->codes.begin(), w->codes.end(), st.code) == w->codes.end()) continue;
          w->done = true;
          w->status = st;
          any = true;
        }
      }
      if (any) cv.notify_all();
    }
  }

  // --- endpoints (created on first use) ---------------------------------------------
  static bool is_probe_id(const std::string& id) { return id.rfind(kProbePrefix, 0) == 0; }

  /// The writer / reader of topic t, created on first use. Throws Error naming the
  /// topic when Fast DDS refuses (e.g. DDS Security permissions do not allow it).
  fdds::DataWriter* writer(dds::TopicId t) {
    std::lock_guard<std::mutex> g(ep_mu);
    fdds::DataWriter** slot = t == dds::TopicId::DEFINITION ? &def_w : t == dds::TopicId::REMOVAL ? &rem_w : &est_w;
    if (*slot == nullptr) {
      std::string err;
      if (t == dds::TopicId::ESTIMATE) {
        *slot = part->publisher()->create_datawriter(part->topic(t), estimate_writer_qos(), this,
                                                     fdds::StatusMask::publication_matched());
        if (*slot == nullptr) err = "writer: cannot create a writer on " + std::string(part->topic_name(t));
      } else {
        *slot = part->create_writer(t, this, fdds::StatusMask::publication_matched(), &err);
      }
      if (*slot == nullptr) throw Error(std::string("cannot create the DDS writer on ") + part->topic_name(t) + ": " +
                                        err + "; with DDS Security, the permissions must allow publishing it (" +
                                        where() + ")");
    }
    return *slot;
  }
  /// liftmpc/estimate: KEEP_LAST with at least kEstimateBacklog estimates
  /// per OCP (docs/client.md, "Overload"). A writer replaces the oldest
  /// estimate the service has not acknowledged yet when its history is full;
  /// that estimate then never gets an answer (its solve times out). With 64
  /// that takes 64 unacknowledged estimates of one OCP (1.3 s at 50 Hz of a
  /// service that does not acknowledge); the topic's default 8 took 0.16 s.
  /// Memory: at most kEstimateBacklog estimates per OCP in the history. A
  /// profile's deeper or KEEP_ALL history is kept.
  static constexpr int kEstimateBacklog = 64;
  static constexpr double kEstimateHeartbeatMs = 50;
  fdds::DataWriterQos estimate_writer_qos() const {
    fdds::DataWriterQos q = part->writer_qos(dds::TopicId::ESTIMATE);
    if (q.history().kind == fdds::KEEP_LAST_HISTORY_QOS && q.history().depth < kEstimateBacklog) {
      q.history().depth = kEstimateBacklog;
      q.resource_limits().max_samples_per_instance = kEstimateBacklog;
    }
    // A lost estimate (e.g. a starved service's full shared-memory port) is
    // repaired at the writer's next heartbeat, and the reader holds back every
    // later estimate of this writer (all OCPs) until then: 50 ms instead of
    // Fast DDS's 3 s default (unless a profile set another period).
    auto& hb = q.reliable_writer_qos().times.heartbeatPeriod;
    if (hb == fdds::DataWriterQos().reliable_writer_qos().times.heartbeatPeriod)
      hb = eprosima::fastrtps::Duration_t(kEstimateHeartbeatMs * 1e-3);
    return q;
  }
  /// liftmpc/solution: EXCLUSIVE ownership with a finite MANUAL_BY_TOPIC
  /// liveliness lease (docs/scale-out.md, "Hot standby"): this reader takes
  /// each OCP's answers from one service, the primary, and from its hot
  /// standby kSolutionLeaseMs after the primary's last assertion. A loaded
  /// XML profile whose liftmpc/solution reader already asks for EXCLUSIVE
  /// ownership with a finite lease keeps its values.
  static constexpr double kSolutionLeaseMs = 25;
  fdds::DataReaderQos solution_reader_qos() const {
    fdds::DataReaderQos q = part->reader_qos(dds::TopicId::SOLUTION);
    const bool from_profile = q.ownership().kind == fdds::EXCLUSIVE_OWNERSHIP_QOS &&
                              q.liveliness().kind == fdds::MANUAL_BY_TOPIC_LIVELINESS_QOS &&
                              q.liveliness().lease_duration != eprosima::fastrtps::c_TimeInfinite;
    if (!from_profile) {
      q.ownership().kind = fdds::EXCLUSIVE_OWNERSHIP_QOS;
      q.liveliness().kind = fdds::MANUAL_BY_TOPIC_LIVELINESS_QOS;
      q.liveliness().lease_duration = eprosima::fastrtps::Duration_t(kSolutionLeaseMs * 1e-3);
    }
    return q;
  }
  fdds::DataReader* reader(dds::TopicId t) {
    std::lock_guard<std::mutex> g(ep_mu);
    fdds::DataReader** slot = t == dds::TopicId::STATUS        ? &status_r
                              : t == dds::TopicId::DIAGNOSTICS ? &diag_r
                                                               : &sol_r;
    if (*slot == nullptr) {
      std::string err;
      const auto mask = fdds::StatusMask::data_available() << fdds::StatusMask::subscription_matched();
      if (t == dds::TopicId::SOLUTION) {
        *slot = part->subscriber()->create_datareader(part->topic(t), solution_reader_qos(), this, mask);
        if (*slot == nullptr) err = "QoS inconsistent?";
      } else {
        *slot = part->create_reader(t, this, mask, &err);
      }
      if (*slot == nullptr) throw Error(std::string("cannot create the DDS reader on ") + part->topic_name(t) + ": " +
                                        err + "; with DDS Security, the permissions must allow subscribing to it (" +
                                        where() + ")");
    }
    return *slot;
  }
  fdds::DataWriter* existing_def_writer() {
    std::lock_guard<std::mutex> g(ep_mu);
    return def_w;
  }
  /// After REMOVED (the service took the removal): unregister this client's
  /// estimate and removal instances of the id, so that the service's readers
  /// forget it (Fast DDS keeps a reader instance while a writer has it
  /// registered; docs/dds.md "Removed ids"). A later estimate registers it again.
  void forget_instances(const std::string& ocp_id) {
    fdds::DataWriter *ew = nullptr, *rw = nullptr;
    {
      std::lock_guard<std::mutex> g(ep_mu);
      ew = est_w;
      rw = rem_w;
    }
    if (ew != nullptr) {
      msg::StateEstimate key;
      key.ocp_id(ocp_id);
      (void)ew->unregister_instance(&key, eprosima::fastrtps::rtps::c_InstanceHandle_Unknown);
    }
    if (rw != nullptr) {
      msg::OcpRemoval key;
      key.ocp_id(ocp_id);
      (void)rw->unregister_instance(&key, eprosima::fastrtps::rtps::c_InstanceHandle_Unknown);
    }
  }

  // --- requests -------------------------------------------------------------------
  template <class Msg>
  OcpStatus request_status(const char* verb, const std::string& ocp_id, dds::TopicId topic, const Msg& sample,
                           std::vector<OcpStatusCode> codes, bool need_match, Milliseconds timeout) {
    const auto deadline = clock::now() + timeout;
    fdds::DataWriter* w = writer(topic);
    reader(dds::TopicId::STATUS);  // before the write: the answer must find a reader
    StatusWaiter waiter;
    waiter.ocp_id = ocp_id;
    waiter.codes = std::move(codes);
    std::unique_lock<std::mutex> lk(mu);
    if (need_match && !wait_until(lk, deadline, [&] { return matched_rem > 0; }))
      throw TimeoutError(std::string(verb) + " '" + ocp_id + "': no liftmpc-service matched within " +
                         std::to_string(timeout.count()) + " ms (" + where() + unmatched_hint() + ")");
    if (need_match) {
      // The removal is VOLATILE: a service this writer has not matched yet
      // never gets it. In a group (docs/scale-out.md) every member must take
      // the removal (a member that missed it would keep a hot standby of the
      // removed OCP), so wait until the writer matched as many services as the
      // status reader sees (each service has one status writer and one removal
      // reader), for at most half the time left: a service that may not read
      // removals (DDS Security permissions) must not cost the caller its answer.
      // (The other side, a service's reader matching this writer, is what
      // define() creating the removal writer early is for.)
      const auto now = clock::now();
      (void)wait_until(lk, now + (deadline - now) / 2, [&] { return matched_rem >= matched_status; });
    }
    waiter.after_ns = dds_now_ns();
    status_waiters.push_back(&waiter);
    lk.unlock();
    bool written;
    if (topic == dds::TopicId::DEFINITION) {
      std::lock_guard<std::mutex> g(def_mu);
      written = part->write(w, sample);
    } else {
      written = part->write(w, sample);
    }
    lk.lock();
    bool ok = written && wait_until(lk, deadline, [&] { return waiter.done; });
    status_waiters.erase(std::find(status_waiters.begin(), status_waiters.end(), &waiter));
    if (!written) throw Error(std::string(verb) + " '" + ocp_id + "': the DDS write failed (" + where() + ")");
    if (!ok) {
      if (stopping) throw Error(std::string(verb) + " '" + ocp_id + "': the client is shutting down");
      const bool service = (topic == dds::TopicId::DEFINITION ? matched_def : matched_rem) > 0 && matched_status > 0;
      throw TimeoutError(std::string(verb) + " '" + ocp_id + "': no status within " +
                         std::to_string(timeout.count()) + " ms (" +
                         (service ? "a liftmpc-service is matched but did not answer"
                                  : "no liftmpc-service matched") +
                         "; " + where() + (service ? std::string() : unmatched_hint()) + ")");
    }
    return waiter.status;
  }

  /// Waits (lk held) until the solve path is matched and confirmed by an answered
  /// probe, sending probes as needed. False on timeout / shutdown. Several callers
  /// may wait at once: they share the probe schedule (next_probe_at).
  bool confirm_solve_path(std::unique_lock<std::mutex>& lk, clock::time_point deadline) {
    if (!wait_until(lk, deadline, [&] { return matched_est > 0 && matched_sol > 0; })) return false;
    while (!path_confirmed) {
      if (stopping) return false;
      const auto now = clock::now();
      if (now >= deadline) return false;
      if (now >= next_probe_at) {
        msg::StateEstimate probe;
        probe.ocp_id(probe_id);
        probe.sequence(++probe_seq);
        probe.stamp_ns(dds_now_ns());
        next_probe_at = now + probe_interval;
        probe_interval = std::min(probe_interval * 2, kProbeMaxInterval);
        ++probes_sent;
        lk.unlock();
        (void)part->write(est_w, probe);  // a failed write is retried at the next interval
        lk.lock();
        continue;
      }
      cv.wait_until(lk, std::min(deadline, next_probe_at));
    }
    return true;
  }

  /// Registers the pending solve and writes the estimate. The returned future
  /// holds the solution or an exception (timeout via the reaper / caller).
  std::future<RtiSolution> submit(const StateEstimate& est, clock::time_point deadline, Milliseconds timeout) {
    std::promise<RtiSolution> local;
    std::future<RtiSolution> fut = local.get_future();
    const std::string what = "solve '" + est.ocp_id + "' #" + std::to_string(est.sequence);
    if (std::string why = id_problem(est.ocp_id); !why.empty()) {  // before serializing (liftmpc/limits.hpp)
      local.set_exception(std::make_exception_ptr(Error("solve: ocp_id: " + why)));
      return fut;
    }
    if (is_probe_id(est.ocp_id)) {
      local.set_exception(std::make_exception_ptr(
          Error(what + ": ocp_id: ids starting with '" + std::string(kProbePrefix) + "' are reserved")));
      return fut;
    }
    try {
      writer(dds::TopicId::ESTIMATE);
      reader(dds::TopicId::SOLUTION);
    } catch (...) {
      local.set_exception(std::current_exception());
      return fut;
    }
    msg::StateEstimate m;
    dds::to_msg(est, m);
    std::unique_lock<std::mutex> lk(mu);
    if (!confirm_solve_path(lk, deadline)) {
      const bool matched = matched_est > 0 && matched_sol > 0;
      local.set_exception(std::make_exception_ptr(TimeoutError(
          what + (matched ? ": a liftmpc-service is matched but answered none of " + std::to_string(probes_sent) +
                                " probe estimates within "
                          : ": no liftmpc-service matched within ") +
          std::to_string(timeout.count()) + " ms (" + where() + (matched ? std::string() : unmatched_hint()) + ")")));
      return fut;
    }
    const auto key = std::make_pair(est.ocp_id, est.sequence);
    if (pending.count(key)) {
      local.set_exception(std::make_exception_ptr(
          Error(what + ": a request with this (ocp_id, sequence) is already pending")));
      return fut;
    }
    PendingSolve& p = pending[key];
    p.promise = std::move(local);
    p.deadline = deadline;
    p.what = what + ": no solution within " + std::to_string(timeout.count()) + " ms";
    uint64_t& nx = next_seq[est.ocp_id];
    nx = std::max(nx, est.sequence + 1);
    lk.unlock();
    cv.notify_all();  // the reaper may need an earlier wake-up
    std::unique_lock<std::mutex> wl(est_write_mu);
    if (!part->write(est_w, m)) {
      wl.unlock();
      std::lock_guard<std::mutex> g(mu);
      auto it = pending.find(key);
      if (it != pending.end()) {
        it->second.promise.set_exception(std::make_exception_ptr(
            Error(what + ": the DDS write failed (" + where() + ")")));
        pending.erase(it);
      }
      return fut;
    }
    uint64_t write_no;
    {
      std::lock_guard<std::mutex> g(mu);
      write_no = ++estimates_written[est.ocp_id];
      auto it = pending.find(key);
      if (it != pending.end()) it->second.write_no = write_no;
    }
    note_estimate_written(est.ocp_id, m, write_no);
    return fut;
  }

  /// The exception of a pending solve whose deadline passed (mu held):
  /// DroppedError when its estimate left the writer's history unacknowledged.
  std::exception_ptr expired(const PendingSolve& p) const {
    if (p.dropped)
      return std::make_exception_ptr(DroppedError(
          p.what + ": its estimate was dropped from this client's DDS writer history before every matched "
                   "service had acknowledged it (" +
          std::to_string(kEstimateBacklog) +
          " later estimates of the OCP were written while it was unanswered), so no service may have received "
          "it: the service is not keeping up, starved of CPU or unreachable (docs/client.md, \"Overload\"; " +
          where() + ")"));
    return std::make_exception_ptr(TimeoutError(p.what + " (" + where() + ")"));
  }

  /// After the write_no-th estimate of `ocp_id` was written (mu not held): the
  /// writer's history (KEEP_LAST kEstimateBacklog per OCP) no longer has the
  /// (write_no - kEstimateBacklog)-th, nor any earlier one. A pending solve of
  /// such an estimate is marked dropped when the writer cannot confirm that every
  /// matched service acknowledged the OCP's estimates (then it may have been
  /// lost in transport and can no longer be repaired); it gets DroppedError at
  /// its deadline unless its answer comes first.
  void note_estimate_written(const std::string& ocp_id, msg::StateEstimate& key, uint64_t write_no) {
    if (write_no <= static_cast<uint64_t>(kEstimateBacklog)) return;
    const uint64_t out_below = write_no - static_cast<uint64_t>(kEstimateBacklog) + 1;  // write numbers < this left
    bool any = false;
    {
      std::lock_guard<std::mutex> lk(mu);
      for (auto it = pending.lower_bound({ocp_id, 0}); it != pending.end() && it->first.first == ocp_id; ++it)
        if (it->second.write_no != 0 && it->second.write_no < out_below && !it->second.dropped) any = true;
    }
    if (!any) return;
    // Not under mu: Fast DDS may call this client's listeners (which take mu) with the writer's lock held.
    const bool acked =
        dds::ok(est_w->wait_for_acknowledgments(&key, fdds::HANDLE_NIL, eprosima::fastrtps::Duration_t(0, 0)));
    if (acked) return;
    std::lock_guard<std::mutex> lk(mu);
    for (auto it = pending.lower_bound({ocp_id, 0}); it != pending.end() && it->first.first == ocp_id; ++it)
      if (it->second.write_no != 0 && it->second.write_no < out_below) it->second.dropped = true;
  }

  /// Expires pending solves whose deadline passed (the asynchronous form's timeouts).
  void reap() {
    std::unique_lock<std::mutex> lk(mu);
    while (!stopping) {
      auto next = clock::time_point::max();
      const auto now = clock::now();
      for (auto it = pending.begin(); it != pending.end();) {
        if (it->second.deadline <= now) {
          it->second.promise.set_exception(expired(it->second));
          it = pending.erase(it);
        } else {
          next = std::min(next, it->second.deadline);
          ++it;
        }
      }
      if (next == clock::time_point::max()) cv.wait(lk);
      else cv.wait_until(lk, next);
    }
  }

  void cancel_subscription(uint64_t id) {
    std::shared_ptr<SubEntry> e;
    {
      std::lock_guard<std::mutex> lk(subs_mu);
      auto it = subs.find(id);
      if (it == subs.end()) return;
      e = it->second;
      subs.erase(it);
    }
    e->active.store(false);
    // Wait for a callback in progress (recursive: a no-op from inside a callback).
    std::lock_guard<std::recursive_mutex> dl(dispatch_mu);
  }
};

// --- Subscription ----------------------------------------------------------------
Subscription::~Subscription() { cancel(); }
Subscription::Subscription(Subscription&& o) noexcept : state_(std::move(o.state_)) {}
Subscription& Subscription::operator=(Subscription&& o) noexcept {
  if (this != &o) {
    cancel();
    state_ = std::move(o.state_);
  }
  return *this;
}
void Subscription::cancel() {
  if (!state_) return;
  if (auto impl = state_->impl.lock()) impl->cancel_subscription(state_->id);
  state_.reset();
}

// --- Client ----------------------------------------------------------------------
Client::Client(int domain_id, ClientOptions options) : impl_(std::make_shared<Impl>()) {
  if (domain_id < 0 || domain_id > 232)
    throw Error("domain_id: must be in 0..232, got " + std::to_string(domain_id));
  Impl& d = *impl_;
  d.domain = domain_id;
  d.options = options;
  dds::ParticipantOptions po;
  po.domain_id = domain_id;
  po.transport = to_dds(options.transport);
  po.profile_file = options.profile_file;
  po.name = options.participant_name;
  po.participant_profile = options.participant_profile;
  po.naming = options.ros2_names ? dds::Naming::ROS2 : dds::Naming::LIFTMPC;
  std::string err;
  d.part = dds::Participant::create(po, &err);
  if (!d.part)
    throw Error("cannot create the DDS participant (domain " + std::to_string(domain_id) + ", transport " +
                to_string(options.transport) + ", profile " +
                (options.profile_file.empty() ? std::string("none") : options.profile_file) + "): " + err);
  const auto& prefix = d.part->participant()->guid().guidPrefix;
  std::ostringstream pid;
  pid << kProbePrefix << std::hex;
  for (auto byte : prefix.value) pid << (static_cast<unsigned>(byte) >> 4) << (static_cast<unsigned>(byte) & 15u);
  d.probe_id = pid.str();
  // Endpoints are created on first use (Impl::writer / Impl::reader).
  d.reaper = std::thread([&d] { d.reap(); });
}

Client::~Client() {
  if (impl_) impl_->shutdown();
}

int Client::domain_id() const { return impl_->domain; }

bool Client::wait_for_service(Milliseconds timeout) {
  Impl& d = *impl_;
  std::unique_lock<std::mutex> lk(d.mu);
  const auto deadline = clock::now() + timeout;
  lk.unlock();
  d.writer(dds::TopicId::ESTIMATE);
  d.reader(dds::TopicId::SOLUTION);
  bool has_def, has_rem, has_status;
  {
    std::lock_guard<std::mutex> g(d.ep_mu);
    has_def = d.def_w != nullptr;
    has_rem = d.rem_w != nullptr;
    has_status = d.status_r != nullptr;
  }
  lk.lock();
  if (!d.confirm_solve_path(lk, deadline)) return false;
  // The control endpoints this client has created (define / remove) matched too.
  return d.wait_until(lk, deadline, [&] {
    return (!has_def || d.matched_def > 0) && (!has_rem || d.matched_rem > 0) && (!has_status || d.matched_status > 0);
  });
}

bool Client::service_matched() const {
  Impl& d = *impl_;
  bool has[5];
  {
    std::lock_guard<std::mutex> g(d.ep_mu);
    has[0] = d.def_w != nullptr;
    has[1] = d.rem_w != nullptr;
    has[2] = d.est_w != nullptr;
    has[3] = d.status_r != nullptr;
    has[4] = d.sol_r != nullptr;
  }
  std::lock_guard<std::mutex> lk(d.mu);
  const int matched[5] = {d.matched_def, d.matched_rem, d.matched_est, d.matched_status, d.matched_sol};
  bool any = false;
  for (int i = 0; i < 5; ++i) {
    if (!has[i]) continue;
    any = true;
    if (matched[i] == 0) return false;
  }
  return any;
}

OcpStatus Client::define(const OcpDefinition& def, Milliseconds timeout) {
  if (std::string why = id_problem(def.id); !why.empty()) throw Error("define: id: " + why);
  // A client that defines will remove: its removal writer is created now, so
  // that every service's removal reader has matched it (discovery) before the
  // first removal. A VOLATILE sample of a writer a service's reader has not
  // matched yet reaches that service only once it matched, which on a loaded
  // machine took longer than a group lease: a member then took over an OCP
  // already removed (docs/scale-out.md, "Definitions and removals during a
  // handover"). Permissions that forbid it (DDS Security): remove() says so.
  try {
    (void)impl_->writer(dds::TopicId::REMOVAL);
  } catch (const Error&) {
  }
  msg::OcpDefinition m;
  dds::to_msg(def, m);
  OcpStatus st = impl_->request_status("define", def.id, dds::TopicId::DEFINITION, m,
                                       {OcpStatusCode::ACCEPTED, OcpStatusCode::REJECTED, OcpStatusCode::FAILED},
                                       /*need_match=*/false, timeout);
  if (st.code == OcpStatusCode::REJECTED && st.message.find("' belongs to participant ") != std::string::npos) {
    // The id is another participant's OCP (docs/security.md, "Ownership"): drop
    // this definition from the transient-local writer history, so that a
    // restarted service does not receive it (and, arriving first, give this
    // client the owner's id). Unregistering does not dispose (the definition
    // writer's QoS), so the owner's OCP is not touched.
    fdds::DataWriter* def_w = impl_->existing_def_writer();
    if (def_w != nullptr) {
      std::lock_guard<std::mutex> g(impl_->def_mu);
      (void)def_w->unregister_instance(&m, eprosima::fastrtps::rtps::c_InstanceHandle_Unknown);
    }
  }
  return st;
}

OcpStatus Client::remove(const std::string& ocp_id, Milliseconds timeout) {
  if (std::string why = id_problem(ocp_id); !why.empty()) throw Error("remove: ocp_id: " + why);
  msg::OcpRemoval m;
  dds::to_removal_msg(ocp_id, m);
  OcpStatus st = impl_->request_status("remove", ocp_id, dds::TopicId::REMOVAL, m,
                                       {OcpStatusCode::REMOVED, OcpStatusCode::REJECTED, OcpStatusCode::FAILED},
                                       /*need_match=*/true, timeout);
  fdds::DataWriter* def_w = impl_->existing_def_writer();
  if (st.code == OcpStatusCode::REMOVED && def_w != nullptr) {
    // Drop this client's definition of the id from the (transient-local) writer
    // history, so that a service started later does not define it again.
    // Unregistering (not disposing) does not make a running service remove anything.
    msg::OcpDefinition key;
    key.id(ocp_id);
    std::lock_guard<std::mutex> g(impl_->def_mu);
    (void)def_w->unregister_instance(&key, eprosima::fastrtps::rtps::c_InstanceHandle_Unknown);
  }
  if (st.code == OcpStatusCode::REMOVED) impl_->forget_instances(ocp_id);
  return st;
}

uint64_t Client::next_sequence(const std::string& ocp_id) {
  std::lock_guard<std::mutex> lk(impl_->mu);
  uint64_t& n = impl_->next_seq[ocp_id];
  if (n == 0) n = 1;
  return n++;
}

RtiSolution Client::solve(const StateEstimate& est, Milliseconds timeout) {
  const auto deadline = clock::now() + timeout;
  std::future<RtiSolution> fut = impl_->submit(est, deadline, timeout);
  if (fut.wait_until(deadline) != std::future_status::ready) {
    // Expire it here rather than waiting for the reaper.
    std::unique_lock<std::mutex> lk(impl_->mu);
    auto it = impl_->pending.find({est.ocp_id, est.sequence});
    if (it != impl_->pending.end()) {
      const std::exception_ptr e = impl_->expired(it->second);
      impl_->pending.erase(it);
      std::rethrow_exception(e);
    }
  }
  return fut.get();
}

RtiSolution Client::solve(const std::string& ocp_id, const std::vector<double>& x0, Milliseconds timeout) {
  StateEstimate est;
  est.ocp_id = ocp_id;
  est.sequence = next_sequence(ocp_id);
  est.stamp_ns = std::chrono::duration_cast<std::chrono::nanoseconds>(
                     std::chrono::system_clock::now().time_since_epoch()).count();
  est.x0 = x0;
  return solve(est, timeout);
}

std::future<RtiSolution> Client::solve_async(const StateEstimate& est, Milliseconds timeout) {
  return impl_->submit(est, clock::now() + timeout, timeout);
}

Subscription Client::subscribe(const std::string& ocp_id, SolutionCallback cb) {
  if (!cb) throw Error("subscribe: the callback is empty");
  impl_->reader(dds::TopicId::SOLUTION);
  auto e = std::make_shared<SubEntry>();
  e->ocp_id = ocp_id;
  e->cb = std::move(cb);
  auto st = std::make_shared<Subscription::State>();
  st->impl = impl_;
  {
    std::lock_guard<std::mutex> lk(impl_->subs_mu);
    st->id = impl_->next_sub_id++;
    impl_->subs[st->id] = std::move(e);
  }
  return Subscription(std::move(st));
}

Subscription Client::subscribe_diagnostics(DiagnosticsCallback cb) {
  if (!cb) throw Error("subscribe_diagnostics: the callback is empty");
  auto e = std::make_shared<SubEntry>();
  e->diag_cb = std::move(cb);
  auto st = std::make_shared<Subscription::State>();
  st->impl = impl_;
  {
    std::lock_guard<std::mutex> lk(impl_->subs_mu);
    st->id = impl_->next_sub_id++;
    impl_->subs[st->id] = std::move(e);
  }
  impl_->reader(dds::TopicId::DIAGNOSTICS);  // after registering: the first samples reach the callback
  return Subscription(std::move(st));
}

std::vector<ServiceDiagnostics> Client::diagnostics(Milliseconds timeout, Milliseconds settle) {
  Impl& d = *impl_;
  d.reader(dds::TopicId::DIAGNOSTICS);
  std::unique_lock<std::mutex> lk(d.mu);
  if (d.wait_until(lk, clock::now() + timeout, [&] { return !d.latest_diag.empty(); })) {
    // Other services' transient-local samples arrive as they match.
    d.wait_until(lk, clock::now() + settle, [] { return false; });
  }
  std::vector<ServiceDiagnostics> out;
  const auto now = clock::now();
  for (const auto& l : d.latest_diag)
    if (now - l.received <= stale_after(l.sample)) out.push_back(l.sample);
  std::sort(out.begin(), out.end(),
            [](const ServiceDiagnostics& a, const ServiceDiagnostics& b) { return a.service_name < b.service_name; });
  return out;
}

}  // namespace liftmpc::client
