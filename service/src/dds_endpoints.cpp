#include "dds_endpoints.hpp"

#include <algorithm>
#include <array>
#include <atomic>
#include <pthread.h>
#include <sched.h>
#include <chrono>
#include <condition_variable>
#include <deque>
#include <exception>
#include <iostream>
#include <iterator>
#include <map>
#include <thread>
#include <unordered_map>
#include <utility>
#include <vector>

#include <malloc.h>
#include <sys/resource.h>
#include <cstdio>
#include <cstdlib>

#include <fastdds/dds/domain/DomainParticipantListener.hpp>

#include "hot_path_trace.hpp"
#include "liftmpc/dds/convert.hpp"
#include "liftmpc/dds/participant.hpp"
#include "liftmpc/dds/safe_type_support.hpp"
#include "liftmpc/msg/liftmpc.h"

namespace liftmpc::service {

namespace fdds = eprosima::fastdds::dds;
using dds::TopicId;

namespace {

double now_us() {
  using namespace std::chrono;
  return duration<double, std::micro>(steady_clock::now().time_since_epoch()).count();
}

template <class T>
std::size_t bytes_of(const std::vector<T>& v) {
  return v.capacity() * sizeof(T);
}
std::size_t held_bytes(const msg::StateEstimate& m) {
  return m.ocp_id().capacity() + bytes_of(m.x0()) + bytes_of(m.yref()) + bytes_of(m.yref_N()) +
         bytes_of(m.parameters());
}
std::size_t held_bytes(const StateEstimate& e) {
  return e.ocp_id.capacity() + bytes_of(e.x0) + bytes_of(e.yref) + bytes_of(e.yref_N) + bytes_of(e.parameters);
}

// True while this thread runs the estimate listener: error answers are then
// handed to the answer thread (header comment).
thread_local bool t_in_estimate_listener = false;

// A sample written longer ago than this (its source timestamp) means the
// receive thread is behind: no inline feedback for it.
constexpr double kBehindLagUs = 2000;

double realtime_us() {
  using namespace std::chrono;
  return duration<double, std::micro>(system_clock::now().time_since_epoch()).count();
}

// The participant that wrote a sample: the GUID prefix of its writer.
ParticipantId writer_participant(const fdds::SampleInfo& info) {
  ParticipantId p{};
  const eprosima::fastrtps::rtps::GUID_t& g = info.sample_identity.writer_guid();
  if (g != eprosima::fastrtps::rtps::GUID_t::unknown()) {
    for (std::size_t i = 0; i < p.size(); ++i) p[i] = g.guidPrefix.value[i];
  } else {
    for (std::size_t i = 0; i < p.size(); ++i) p[i] = info.publication_handle.value[i];
  }
  return p;
}

}  // namespace

struct DdsEndpoints::Impl {
  EndpointOptions opts;
  Inbox* inbox = nullptr;
  std::unique_ptr<dds::Participant> participant;
  fdds::DataWriter* status_writer = nullptr;
  fdds::DataWriter* solution_writer = nullptr;   // SHARED (header comment)
  // EXCLUSIVE writers: [0] primary stream, [1] hot standby stream.
  std::array<fdds::DataWriter*, 2> owned_writer{nullptr, nullptr};
  std::atomic<int> shared_matched{0};
  std::array<std::atomic<int>, 2> owned_matched{};
  std::array<std::atomic<double>, 2> owned_last_write{};  // steady us
  fdds::DataWriter* diagnostics_writer = nullptr;
  fdds::DataReader* definition_reader = nullptr;
  fdds::DataReader* removal_reader = nullptr;
  fdds::DataReader* estimate_reader = nullptr;

  // Conversion buffers, one per stream, each under its mutex.
  std::mutex estimate_m;
  msg::StateEstimate estimate_in;
  StateEstimate estimate_plain;
  std::mutex solution_m;  // solution_out (solutions and error answers)
  msg::RtiSolution solution_out;
  std::mutex status_m;
  msg::OcpStatus status_out;
  std::mutex diagnostics_m;
  msg::ServiceDiagnostics diagnostics_out;
  std::mutex log_m;

  // Retirement of the writer instances of ids without an OCP (header comment).
  // retiring: id -> when it last had no OCP and whether its last status was
  // REMOVED; retire_order: ids in the order of their first entry (each id at
  // most once; an entry refreshed meanwhile is put back with its newer time).
  struct Retiring {
    double since_us = 0;
    bool status_too = false;  // the last status was REMOVED, or REJECTED with no OCP of the id
  };
  mutable std::mutex retire_m;
  std::condition_variable retire_cv;
  bool retire_stop = false;
  std::unordered_map<std::string, Retiring> retiring;
  std::deque<std::pair<double, std::string>> retire_order;
  std::thread retire_thread;

  // After a status of `id` was published (under status_m) / after an
  // UNKNOWN_OCP answer (under solution_m). `no_ocp`: no OCP of the id runs
  // (a REJECTED status that is the id's final answer).
  void note_status(const std::string& id, OcpStatusCode code, bool no_ocp) {
    std::lock_guard<std::mutex> l(retire_m);
    if (code != OcpStatusCode::REMOVED && !(code == OcpStatusCode::REJECTED && no_ocp)) {
      retiring.erase(id);  // the id has (or is getting) an OCP again: keep its instances
      return;
    }
    schedule_retirement(id, true);
  }
  void note_unknown(const std::string& id) {
    std::lock_guard<std::mutex> l(retire_m);
    schedule_retirement(id, false);
  }
  void schedule_retirement(const std::string& id, bool removed) {  // retire_m held
    const double now = now_us();
    auto [it, fresh] = retiring.try_emplace(id);
    it->second.since_us = now;
    if (removed) it->second.status_too = true;
    if (fresh) {
      retire_order.emplace_back(now, id);
      if (retire_order.size() == 1) retire_cv.notify_one();
    }
  }

  void retire_loop() {
    std::unique_lock<std::mutex> l(retire_m);
    while (!retire_stop) {
      if (retire_order.empty()) {
        retire_cv.wait(l);
        continue;
      }
      const double due = retire_order.front().first + opts.retire_after_us;
      const double now = now_us();
      if (due > now) {
        retire_cv.wait_for(l, std::chrono::microseconds(static_cast<long long>(due - now) + 1000));
        continue;
      }
      std::string id = std::move(retire_order.front().second);
      retire_order.pop_front();
      auto it = retiring.find(id);
      if (it == retiring.end()) continue;  // cancelled (defined again)
      if (it->second.since_us + opts.retire_after_us > now) {
        retire_order.emplace_back(it->second.since_us, std::move(id));  // refreshed meanwhile
        continue;
      }
      const double since = it->second.since_us;
      l.unlock();
      {
        // The writers' locks first (publish_* take them before retire_m), then
        // the decision again: a status or answer written meanwhile wins.
        std::lock_guard<std::mutex> gs(solution_m);
        std::lock_guard<std::mutex> gt(status_m);
        bool go = false, status_too = false;
        {
          std::lock_guard<std::mutex> g(retire_m);
          auto again = retiring.find(id);
          if (again != retiring.end() && again->second.since_us == since) {
            go = true;
            status_too = again->second.status_too;
            retiring.erase(again);
          } else if (again != retiring.end()) {
            retire_order.emplace_back(again->second.since_us, id);
          }
        }
        if (go) unregister_instances(id, status_too);
        if (go && status_too) forget_instance(id, since);
      }
      l.lock();
      if (retire_order.empty()) {  // a burst of removals retired: give the pages back
        l.unlock();
        malloc_trim(0);
        l.lock();
      }
    }
  }

  // Under solution_m and status_m. The instance may not be registered (no
  // solution was ever written): Fast DDS answers PRECONDITION_NOT_MET, fine.
  void unregister_instances(const std::string& id, bool status_too) {
    try {
      {
        msg::RtiSolution key;
        key.ocp_id(id);
        (void)solution_writer->unregister_instance(&key, fdds::HANDLE_NIL);
        for (fdds::DataWriter* w : owned_writer) {  // registered only while an EXCLUSIVE reader was matched
          const auto h = w->lookup_instance(&key);
          if (h.isDefined()) (void)w->unregister_instance(&key, h);
        }
      }
      if (status_too) {
        msg::OcpStatus key;
        key.ocp_id(id);
        (void)status_writer->unregister_instance(&key, fdds::HANDLE_NIL);
      }
    } catch (const std::exception& ex) {
      log(std::string("error: unregistering the instances of '") + id + "': " + ex.what());
    } catch (...) {
      log("error: unregistering the instances of '" + id + "': unknown exception");
    }
  }

  void stop_retirement() {
    {
      std::lock_guard<std::mutex> l(retire_m);
      retire_stop = true;
    }
    retire_cv.notify_all();
    if (retire_thread.joinable()) retire_thread.join();
  }

  struct Listener : fdds::DataReaderListener {
    Impl* s;
    void (Impl::*fn)(fdds::DataReader*);
    Listener(Impl* i, void (Impl::*f)(fdds::DataReader*)) : s(i), fn(f) {}
    void on_data_available(fdds::DataReader* r) override { (s->*fn)(r); }
    // Samples the reader will never see: larger than the topic's maximum
    // sample size, or replaced in the writer's KEEP_LAST history before this
    // reader received them (the service's receive thread was behind: overload,
    // or a CPU-starved machine). They get no answer. Logged at most once per
    // second, with the count (a burst of losses must not add a burst of log lines).
    void on_sample_lost(fdds::DataReader* r, const fdds::SampleLostStatus& st) override {
      const uint64_t n = lost.add(st.total_count_change);
      if (n == 0) return;
      s->log(std::string("warning: ") + std::to_string(n) + " sample(s) lost on " +
             r->get_topicdescription()->get_name() +
             " before the service received them (total " + std::to_string(st.total_count) +
             "): larger than the topic's maximum sample size, or replaced in the writer's KEEP_LAST history "
             "while the service was behind (overloaded or starved of CPU); they get no answer");
    }
    // A count logged at most once a second: add() returns the count since the
    // last log line when one is due now, else 0. Fast DDS calls one reader's
    // listener at a time, so no lock.
    struct ThrottledCount {
      uint64_t since_log = 0;
      double last_log_us = -1e300;
      uint64_t add(int64_t change) {
        since_log += static_cast<uint64_t>(change > 0 ? change : 0);
        const double now = now_us();
        if (since_log == 0 || now - last_log_us < 1e6) return 0;
        last_log_us = now;
        return std::exchange(since_log, 0);
      }
    };
    ThrottledCount lost, rejected;
    // The reader's instance limit (--max-ids): Fast DDS drops samples of new
    // ids while that many ids are registered by live writers. Logged at most
    // once per second (a flood must not flood the log), with the count.
    void on_sample_rejected(fdds::DataReader* r, const fdds::SampleRejectedStatus& st) override {
      const uint64_t n = rejected.add(st.total_count_change);
      if (n == 0) return;
      if (st.last_reason == fdds::REJECTED_BY_INSTANCES_LIMIT)
        s->log("warning: " + std::to_string(n) + " sample(s) of new ids dropped on " +
               r->get_topicdescription()->get_name() + ": " + std::to_string(s->opts.max_ids) +
               " ids are registered there by live writers (option --max-ids); writers must unregister the "
               "ids they stop using (liftmpc::client does after REMOVED), or leave (docs/dds.md, \"Removed ids\")");
      else
        s->log("warning: " + std::to_string(n) + " sample(s) rejected on " + r->get_topicdescription()->get_name() +
               " (reader resource limits)");
    }
  };
  Listener estimate_listener{this, &Impl::on_estimates};
  Listener definition_listener{this, &Impl::on_definitions};
  Listener removal_listener{this, &Impl::on_removals};

  // Remote participants leaving (ownership: their OCPs become ownerless).
  struct ParticipantListener : fdds::DomainParticipantListener {
    Impl* s;
    explicit ParticipantListener(Impl* i) : s(i) {}
    void on_participant_discovery(fdds::DomainParticipant*,
                                  eprosima::fastrtps::rtps::ParticipantDiscoveryInfo&& info) override {
      using S = eprosima::fastrtps::rtps::ParticipantDiscoveryInfo;
      if (info.status != S::REMOVED_PARTICIPANT && info.status != S::DROPPED_PARTICIPANT) return;
      try {
        ParticipantId p{};
        for (std::size_t i = 0; i < p.size(); ++i) p[i] = info.info.m_guid.guidPrefix.value[i];
        s->inbox->on_participant_gone(p);
      } catch (...) {
        s->log("error: participant listener: exception");
      }
    }
  };
  ParticipantListener participant_listener{this};

  // Matched readers per solution writer: a writer without readers is not
  // written (its answers would reach nobody; that saves a serialization).
  // One listener per writer, told apart by its stream (not by the writer's
  // pointer: a writer created after a reader was discovered is matched inside
  // create_datawriter, before the pointer is stored).
  struct SolutionWriterListener : fdds::DataWriterListener {
    Impl* s;
    int stream;  // -1 SHARED, 0 primary, 1 standby
    SolutionWriterListener(Impl* i, int st) : s(i), stream(st) {}
    void on_publication_matched(fdds::DataWriter*, const fdds::PublicationMatchedStatus& st) override {
      if (stream < 0) {
        s->shared_matched.store(st.current_count);
        return;
      }
      s->owned_matched[static_cast<std::size_t>(stream)].store(st.current_count);
      {
        std::lock_guard<std::mutex> l(s->assert_m);  // the assertion thread never calls Fast DDS under it
      }
      s->assert_cv.notify_all();  // it sleeps while no EXCLUSIVE reader is matched
    }
    void on_offered_incompatible_qos(fdds::DataWriter*, const fdds::OfferedIncompatibleQosStatus& st) override {
      if (stream < 0) return;  // EXCLUSIVE readers do not match the SHARED writer, by design
      if (st.last_policy_id == fdds::LIVELINESS_QOS_POLICY_ID)
        s->log("warning: a reader of liftmpc/solution requested a liveliness lease shorter than this service's "
               "--solution-lease-ms (or a kind above MANUAL_BY_TOPIC): it gets no answers from this service");
    }
  };
  std::array<SolutionWriterListener, 3> solution_writer_listener{
      {SolutionWriterListener{this, -1}, SolutionWriterListener{this, 0}, SolutionWriterListener{this, 1}}};

  fdds::DataWriter* make_solution_writer(int stream, std::string* error) {
    fdds::DataWriterQos q = participant->writer_qos(TopicId::SOLUTION);
    auto& hb = q.reliable_writer_qos().times.heartbeatPeriod;
    if (hb == fdds::DataWriterQos().reliable_writer_qos().times.heartbeatPeriod) hb = kWriterHeartbeat;
    q.writer_data_lifecycle().autodispose_unregistered_instances = false;
    if (opts.solution_depth > q.history().depth && q.history().kind == fdds::KEEP_LAST_HISTORY_QOS) {
      q.history().depth = opts.solution_depth;
      q.resource_limits().max_samples_per_instance = opts.solution_depth;
    }
    if (stream < 0) {  // SHARED, whatever a profile says
      q.ownership().kind = fdds::SHARED_OWNERSHIP_QOS;
      q.liveliness() = fdds::LivelinessQosPolicy();
      q.writer_data_lifecycle().autodispose_unregistered_instances = true;  // as before (retirement)
    } else {
      q.ownership().kind = fdds::EXCLUSIVE_OWNERSHIP_QOS;
      q.ownership_strength().value = stream == 0 ? DdsEndpoints::kPrimaryStrength : DdsEndpoints::kStandbyStrength;
      q.liveliness().kind = fdds::MANUAL_BY_TOPIC_LIVELINESS_QOS;
      q.liveliness().lease_duration = eprosima::fastrtps::Duration_t(opts.solution_lease_ms * 1e-3);
      q.liveliness().announcement_period = eprosima::fastrtps::Duration_t(opts.solution_lease_ms * 0.25e-3);
    }
    fdds::DataWriter* w = participant->publisher()->create_datawriter(
        participant->topic(TopicId::SOLUTION), q, &solution_writer_listener[static_cast<std::size_t>(stream + 1)],
        fdds::StatusMask::publication_matched() << fdds::StatusMask::offered_incompatible_qos());
    if (!w && error) *error = "writer: cannot create a writer on liftmpc/solution";
    return w;
  }

  // Writes solution_out (solution_m held) on the primary stream (stream 0:
  // SHARED + primary EXCLUSIVE) or the standby stream (1).
  bool write_streams(int stream) {
    bool ok = true;
    if (stream == 0 && shared_matched.load(std::memory_order_relaxed) > 0) {
      hot_trace::count_write();
      ok = participant->write(solution_writer, &solution_out) && ok;
    }
    const auto i = static_cast<std::size_t>(stream);
    if (owned_matched[i].load(std::memory_order_relaxed) > 0) {
      hot_trace::count_write();
      owned_last_write[i].store(now_us(), std::memory_order_relaxed);
      ok = participant->write(owned_writer[i], &solution_out) && ok;
    }
    return ok;
  }
  // After an answer for an id without an OCP (UNKNOWN_OCP: probes, typos,
  // removed ids): its EXCLUSIVE instance is unregistered at once, so that the
  // readers take the next answer for it from whichever service is its primary
  // then (a placement change never leaves a reader owned by this writer).
  void release_unknown(int stream) {  // solution_m held
    const auto i = static_cast<std::size_t>(stream);
    if (owned_matched[i].load(std::memory_order_relaxed) > 0)
      (void)owned_writer[i]->unregister_instance(&solution_out, fdds::HANDLE_NIL);
  }

  void write_solution(int stream, const RtiSolution& x) {
    std::lock_guard<std::mutex> l(solution_m);
    dds::to_msg(x, solution_out);  // capacity reused: no allocation in steady state
    solution_out.service().assign(opts.service_name);
    if (!write_streams(stream)) log("warning: could not publish the solution of ocp '" + x.ocp_id + "'");
  }
  // The hot path's answer (publish_solution_in_place): the trajectories (u0, U,
  // X: 441 doubles for the delta robot) change hands instead of being copied.
  // They are parked while the generic conversion copies everything else (it
  // then copies three empty vectors), swapped into the wire sample for the
  // write and back into `x` after it: `x` is as before, its capacity kept, and
  // a field added to the contract is still carried by to_msg.
  std::vector<double> parked_u0, parked_U, parked_X;  // empty between calls (solution_m)
  void write_solution_in_place(int stream, RtiSolution& x) {
    std::lock_guard<std::mutex> l(solution_m);
    x.u0.swap(parked_u0);
    x.U.swap(parked_U);
    x.X.swap(parked_X);
    struct Restore {  // also when the conversion or the write throws
      Impl& m;
      RtiSolution& x;
      bool in_sample = false;
      ~Restore() {
        if (in_sample) {
          m.solution_out.u0().swap(m.parked_u0);
          m.solution_out.U().swap(m.parked_U);
          m.solution_out.X().swap(m.parked_X);
        }
        x.u0.swap(m.parked_u0);
        x.U.swap(m.parked_U);
        x.X.swap(m.parked_X);
      }
    } restore{*this, x};
    dds::to_msg(x, solution_out);  // the trajectories are empty here: nothing to copy
    solution_out.service().assign(opts.service_name);
    solution_out.u0().swap(parked_u0);
    solution_out.U().swap(parked_U);
    solution_out.X().swap(parked_X);
    restore.in_sample = true;
    hot_trace::mark(hot_trace::CONVERTED_OUT);
    if (!write_streams(stream)) log("warning: could not publish the solution of ocp '" + x.ocp_id + "'");
    hot_trace::mark(hot_trace::WRITTEN);
  }
  void write_error(int stream, const std::string& ocp_id, uint64_t sequence, int64_t stamp_ns, SolveStatus status,
                   const std::string& message) {
    if (t_in_estimate_listener && defer_error(stream, ocp_id, sequence, stamp_ns, status, message)) return;
    write_error_now(stream, ocp_id, sequence, stamp_ns, status, message);
  }
  void write_error_now(int stream, const std::string& ocp_id, uint64_t sequence, int64_t stamp_ns,
                       SolveStatus status, const std::string& message) {
    std::lock_guard<std::mutex> l(solution_m);
    msg::RtiSolution& o = solution_out;
    o.ocp_id().assign(ocp_id);
    o.sequence(sequence);
    o.stamp_ns(stamp_ns);
    o.status(static_cast<int32_t>(status));
    o.message().assign(message);
    o.u0().clear();
    o.U().clear();
    o.X().clear();
    dds::to_msg(SolveStatistics{}, o.stats());
    o.service().assign(opts.service_name);
    if (!write_streams(stream)) log("warning: could not publish the error answer of ocp '" + ocp_id + "'");
    if (status == SolveStatus::UNKNOWN_OCP) {
      release_unknown(stream);
      note_unknown(ocp_id);
    }
  }

  // Error answers of the estimate listener (header comment): a ring of
  // opts.answer_queue entries (strings keep their capacity), served FIFO by
  // the answer thread. Full: the listener writes the answer itself.
  struct DeferredAnswer {
    int stream = 0;
    std::string id;
    uint64_t sequence = 0;
    int64_t stamp_ns = 0;
    SolveStatus status = SolveStatus::NOT_READY;
    std::string message;
  };
  std::mutex answer_m;
  std::condition_variable answer_cv;
  std::vector<DeferredAnswer> answer_ring;
  std::size_t answer_head = 0, answer_count = 0;
  bool answer_stop = false;
  std::atomic<std::size_t> answers_waiting{0};  // answer_count, read without the lock by the listener
  std::thread answer_thread;
  bool defer_error(int stream, const std::string& id, uint64_t sequence, int64_t stamp_ns, SolveStatus status,
                   const std::string& message) {
    {
      std::lock_guard<std::mutex> l(answer_m);
      if (answer_stop || answer_count == answer_ring.size()) return false;
      DeferredAnswer& a = answer_ring[(answer_head + answer_count) % answer_ring.size()];
      a.stream = stream;
      a.id.assign(id);
      a.sequence = sequence;
      a.stamp_ns = stamp_ns;
      a.status = status;
      a.message.assign(message);
      ++answer_count;
      answers_waiting.store(answer_count, std::memory_order_relaxed);
    }
    answer_cv.notify_one();
    return true;
  }
  void answer_loop() {
    pthread_setname_np(pthread_self(), "liftmpc-answer");
    DeferredAnswer a;
    std::unique_lock<std::mutex> l(answer_m);
    for (;;) {
      answer_cv.wait(l, [&] { return answer_stop || answer_count > 0; });
      if (answer_count == 0) return;  // stopping, everything answered
      std::swap(a, answer_ring[answer_head]);
      answer_head = (answer_head + 1) % answer_ring.size();
      --answer_count;
      l.unlock();
      try {
        write_error_now(a.stream, a.id, a.sequence, a.stamp_ns, a.status, a.message);
      } catch (...) {
        log("error: answer thread: exception while writing an error answer");
      }
      l.lock();
      answers_waiting.store(answer_count, std::memory_order_relaxed);
    }
  }
  /// Writes what is queued, then joins the answer thread (after the listeners stopped).
  void stop_answering() {
    {
      std::lock_guard<std::mutex> l(answer_m);
      answer_stop = true;
    }
    answer_cv.notify_all();
    if (answer_thread.joinable()) answer_thread.join();
  }

  // The hot standby's sink (DdsEndpoints::standby_sink).
  struct StandbySink : SolutionSink {
    Impl* s;
    explicit StandbySink(Impl* i) : s(i) {}
    void publish_solution(const RtiSolution& x) override { s->write_solution(1, x); }
    void publish_solution_in_place(RtiSolution& x) override { s->write_solution_in_place(1, x); }
    void publish_error(const std::string& id, uint64_t seq, int64_t stamp, SolveStatus st,
                       const std::string& message) override {
      s->write_error(1, id, seq, stamp, st, message);
    }
    void publish_failure(const std::string& id, const std::string& why, const OcpDimensions&) override {
      s->log("standby of ocp '" + id + "' failed: " + why);
    }
    void log(const std::string& line) override { s->log(line); }
  };
  StandbySink standby{this};

  // Liveliness of the EXCLUSIVE writers (header comment): every lease / 4,
  // unless the writer wrote meanwhile. Runs at SCHED_FIFO 1 when allowed (a
  // starved assertion makes readers switch to the standby stream for nothing).
  // Sleeps while neither EXCLUSIVE writer has a matched reader (readers with the
  // default SHARED QoS only): 4 wake-ups per lease that found nothing to do cost
  // a context switch each on the CPUs the answers need. Fast DDS is never called
  // under assert_m (the matched listener takes it from a Fast DDS thread).
  std::mutex assert_m;
  std::condition_variable assert_cv;
  bool assert_stop = false;
  std::thread assert_thread;
  void assert_loop() {
    sched_param sp{};
    sp.sched_priority = 1;
    const bool rt = pthread_setschedparam(pthread_self(), SCHED_FIFO, &sp) == 0;
    if (!rt) log("note: solution liveliness thread runs without real-time priority (SCHED_FIFO refused)");
    const double period_us = opts.solution_lease_ms * 250.0;
    auto any_matched = [&] {
      return owned_matched[0].load(std::memory_order_relaxed) > 0 || owned_matched[1].load(std::memory_order_relaxed) > 0;
    };
    std::unique_lock<std::mutex> l(assert_m);
    while (!assert_stop) {
      if (!any_matched()) {
        assert_cv.wait(l, [&] { return assert_stop || any_matched(); });
        continue;
      }
      assert_cv.wait_for(l, std::chrono::microseconds(static_cast<long long>(period_us)));
      if (assert_stop) break;
      l.unlock();
      const double now = now_us();
      for (std::size_t i = 0; i < 2; ++i) {
        if (owned_matched[i].load(std::memory_order_relaxed) <= 0) continue;
        if (now - owned_last_write[i].load(std::memory_order_relaxed) < period_us * 0.75) continue;
        (void)owned_writer[i]->assert_liveliness();
      }
      l.lock();
    }
  }
  void stop_asserting() {
    {
      std::lock_guard<std::mutex> l(assert_m);
      assert_stop = true;
    }
    assert_cv.notify_all();
    if (assert_thread.joinable()) assert_thread.join();
  }

  void log(const std::string& line) {
    try {
      if (inbox) {
        inbox->log(line);
        return;
      }
      std::lock_guard<std::mutex> l(log_m);
      std::cerr << "[liftmpc-service] " << line << std::endl;
    } catch (...) {
    }
  }

  // Definition instance handle -> id, for disposals: Fast DDS 2.9's
  // DataReader::get_key_value is unsupported (RETCODE_UNSUPPORTED) and an
  // invalid (disposed) sample carries no key. Entries are forgotten when the id
  // is removed (removal or disposal accepted).
  // Also forgotten when a retired id's status is unregistered (a REJECTED id:
  // unless a definition of it arrived after the status that retired it).
  using HandleKey = std::array<uint8_t, 16>;
  struct InstanceId {
    std::string id;
    double since_us = 0;  // when the last definition sample of the instance arrived
  };
  std::mutex instances_m;
  std::map<HandleKey, InstanceId> instance_ids;
  static HandleKey handle_key(const eprosima::fastrtps::rtps::InstanceHandle_t& h) {
    HandleKey k{};
    for (std::size_t i = 0; i < k.size(); ++i) k[i] = h.value[i];
    return k;
  }
  void remember_instance(const eprosima::fastrtps::rtps::InstanceHandle_t& h, const std::string& id) {
    std::lock_guard<std::mutex> l(instances_m);
    instance_ids[handle_key(h)] = InstanceId{id, now_us()};
  }
  bool instance_id(const eprosima::fastrtps::rtps::InstanceHandle_t& h, std::string* id) {
    std::lock_guard<std::mutex> l(instances_m);
    auto it = instance_ids.find(handle_key(h));
    if (it == instance_ids.end()) return false;
    *id = it->second.id;
    return true;
  }
  /// Forgets the instances of `id` whose last definition arrived before `before_us`.
  void forget_instance(const std::string& id, double before_us = 1e300) {
    std::lock_guard<std::mutex> l(instances_m);
    for (auto it = instance_ids.begin(); it != instance_ids.end();)
      it = it->second.id == id && it->second.since_us <= before_us ? instance_ids.erase(it) : std::next(it);
  }

  // Service readers: payload buffers of exactly the topic's maximum sample
  // size (PREALLOCATED): larger samples are dropped before any allocation.
  // At most opts.max_ids instances (ids) per reader: Fast DDS keeps an entry
  // per id while a live remote writer has it registered (~0.3 KB each); at
  // the limit it replaces an instance no writer has registered any more, and
  // drops samples of new ids when there is none (logged, on_sample_rejected).
  fdds::DataReader* make_reader(TopicId t, Listener* l, std::string* error) {
    fdds::DataReaderQos q = participant->reader_qos(t);
    q.endpoint().history_memory_policy = eprosima::fastrtps::rtps::PREALLOCATED_MEMORY_MODE;
    if (opts.max_ids > 0) q.resource_limits().max_instances = opts.max_ids;
    fdds::DataReader* r = participant->subscriber()->create_datareader(
        participant->topic(t), q, l,
        fdds::StatusMask::data_available() << fdds::StatusMask::sample_lost() << fdds::StatusMask::sample_rejected());
    if (!r && error) *error = std::string("reader: cannot create a reader on ") + dds::topic_name(t);
    return r;
  }

  // Service writers: the topic's QoS, with a heartbeat every 250 ms instead of
  // Fast DDS's 3 s unless a profile set another period: readers acknowledge
  // within a fraction of a second (and a lost sample is repaired sooner).
  // Needed by the retirement: Fast DDS 2.9 loses track of a VOLATILE writer's
  // acknowledgements when an unregistration is acknowledged together with an
  // earlier, still unacknowledged sample of its instance (that sample, and
  // with it the instance, then stay in the writer's history: measured 8-9 KB
  // per removed id with the 3 s heartbeat and a 0.3 s retirement delay;
  // 0.2-0.5 KB with 250 ms). The retirement delay (>= 1 s = 4 heartbeats)
  // leaves every earlier sample of the id time to be acknowledged.
  fdds::DataWriter* make_writer(TopicId t, std::string* error, bool autodispose = true) {
    fdds::DataWriterQos q = participant->writer_qos(t);
    if (!autodispose) q.writer_data_lifecycle().autodispose_unregistered_instances = false;
    auto& hb = q.reliable_writer_qos().times.heartbeatPeriod;
    if (hb == fdds::DataWriterQos().reliable_writer_qos().times.heartbeatPeriod) hb = kWriterHeartbeat;
    fdds::DataWriter* w = participant->publisher()->create_datawriter(participant->topic(t), q, nullptr,
                                                                       fdds::StatusMask::none());
    if (!w && error) *error = std::string("writer: cannot create a writer on ") + dds::topic_name(t);
    return w;
  }
  static inline const eprosima::fastrtps::Duration_t kWriterHeartbeat{0, 250000000};

  // The hot-path trace (hot_path_trace.hpp): the file named by
  // LIFTMPC_SERVICE_TRACE at creation ("" = off), the last kTraceMax records of
  // inline-solved estimates (estimate_m).
  std::string trace_path;
  std::vector<hot_trace::Record> trace_ring;
  std::size_t trace_next = 0, trace_total = 0;
  static constexpr std::size_t kTraceMax = 20000;
  static void thread_usage(double* cpu_us, double* invol) {
    rusage ru{};
    getrusage(RUSAGE_THREAD, &ru);
    *cpu_us = (static_cast<double>(ru.ru_utime.tv_sec) + static_cast<double>(ru.ru_stime.tv_sec)) * 1e6 +
              static_cast<double>(ru.ru_utime.tv_usec) + static_cast<double>(ru.ru_stime.tv_usec);
    *invol = static_cast<double>(ru.ru_nivcsw);
  }
  void write_trace() {  // at stop, after the listeners
    if (trace_path.empty()) return;
    std::FILE* f = std::fopen(trace_path.c_str(), "w");
    if (!f) return;
    std::fprintf(f, "entry,taken,converted,feedback_start,feedback_end,converted_out,written,returned,cpu_us,invol,writes\n");
    const std::size_t n = std::min(trace_total, trace_ring.size());
    for (std::size_t k = 0; k < n; ++k) {
      const hot_trace::Record& r = trace_ring[(trace_next + trace_ring.size() - n + k) % trace_ring.size()];
      for (int p = 0; p < hot_trace::kPhases; ++p) std::fprintf(f, "%.3f,", r.t[p]);
      std::fprintf(f, "%.1f,%.0f,%d\n", r.cpu_us, r.invol, r.writes);
    }
    std::fclose(f);
  }

  void on_estimates(fdds::DataReader* r) {
    struct InListener {  // error answers go to the answer thread (header comment)
      InListener() { t_in_estimate_listener = true; }
      ~InListener() {
        t_in_estimate_listener = false;
        hot_trace::t_current = nullptr;
      }
    } in_listener;
    try {
      std::lock_guard<std::mutex> l(estimate_m);
      fdds::SampleInfo info;
      hot_trace::Record rec;
      const bool tracing = !trace_ring.empty();
      double cpu0 = 0, invol0 = 0;
      if (tracing) {
        rec.t[hot_trace::ENTRY] = hot_trace::steady_us();
        thread_usage(&cpu0, &invol0);
        hot_trace::t_current = &rec;
      }
      while (dds::ok(r->take_next_sample(&estimate_in, &info))) {
        if (!info.valid_data) continue;
        hot_trace::mark(hot_trace::TAKEN);
        const double arrival = now_us();
        const double lag_us = realtime_us() - static_cast<double>(info.source_timestamp.to_ns()) * 1e-3;
        const bool behind = r->get_unread_count() > 0 || lag_us > kBehindLagUs ||
                            answers_waiting.load(std::memory_order_relaxed) > 0;
        dds::from_msg(estimate_in, estimate_plain);
        hot_trace::mark(hot_trace::CONVERTED);
        inbox->on_estimate(estimate_plain, arrival, !behind);
        release_if_large();
        if (tracing) {
          hot_trace::mark(hot_trace::RETURNED);
          double cpu1 = 0, invol1 = 0;
          thread_usage(&cpu1, &invol1);
          rec.cpu_us = cpu1 - cpu0;
          rec.invol = invol1 - invol0;
          if (rec.t[hot_trace::FEEDBACK_START] > 0) {  // solved inline
            trace_ring[trace_next] = rec;
            trace_next = (trace_next + 1) % trace_ring.size();
            ++trace_total;
          }
          rec = hot_trace::Record{};
          rec.t[hot_trace::ENTRY] = hot_trace::steady_us();
          cpu0 = cpu1;
          invol0 = invol1;
        }
      }
    } catch (const std::exception& ex) {
      log(std::string("error: estimate listener: ") + ex.what());
    } catch (...) {
      log("error: estimate listener: unknown exception");
    }
  }

  // An oversized estimate must not keep its memory: drop the buffers (they
  // are rebuilt at the next sample) and give the heap back to the kernel.
  void release_if_large() {
    if (held_bytes(estimate_in) + held_bytes(estimate_plain) <= opts.keep_buffer_bytes) return;
    estimate_in = msg::StateEstimate();
    estimate_plain = StateEstimate();
    malloc_trim(0);
  }

  void on_definitions(fdds::DataReader* r) {
    try {
      msg::OcpDefinition m;
      fdds::SampleInfo info;
      while (dds::ok(r->take_next_sample(&m, &info))) {
        if (info.valid_data) {
          auto def = std::make_shared<OcpDefinition>();
          std::string wire_errors;
          if (dds::from_msg(m, *def, &wire_errors)) wire_errors.clear();
          remember_instance(info.instance_handle, m.id());
          inbox->on_definition(std::move(def), std::move(wire_errors), writer_participant(info));
        } else if (info.instance_state == fdds::NOT_ALIVE_DISPOSED_INSTANCE_STATE) {
          std::string id;
          if (instance_id(info.instance_handle, &id) &&
              inbox->on_removal(id, "definition disposed", writer_participant(info)))
            forget_instance(id);
        }
      }
    } catch (const std::exception& ex) {
      log(std::string("error: definition listener: ") + ex.what());
    } catch (...) {
      log("error: definition listener: unknown exception");
    }
    malloc_trim(0);  // definitions are rare and may be large
  }

  void on_removals(fdds::DataReader* r) {
    try {
      msg::OcpRemoval m;
      fdds::SampleInfo info;
      while (dds::ok(r->take_next_sample(&m, &info))) {
        if (info.valid_data && inbox->on_removal(m.ocp_id(), "removal requested", writer_participant(info)))
          forget_instance(m.ocp_id());
      }
    } catch (const std::exception& ex) {
      log(std::string("error: removal listener: ") + ex.what());
    } catch (...) {
      log("error: removal listener: unknown exception");
    }
  }
};

DdsEndpoints::DdsEndpoints(std::unique_ptr<Impl> impl) : impl_(std::move(impl)) {}

DdsEndpoints::~DdsEndpoints() {
  stop();
  impl_->stop_asserting();
  impl_->participant.reset();
}

std::unique_ptr<DdsEndpoints> DdsEndpoints::create(const EndpointOptions& options, Inbox& inbox, std::string* error) {
  auto impl = std::make_unique<Impl>();
  impl->opts = options;
  if (const char* tp = std::getenv("LIFTMPC_SERVICE_TRACE"); tp && *tp) {  // hot_path_trace.hpp
    impl->trace_path = tp;
    impl->trace_ring.resize(Impl::kTraceMax);
  }
  dds::ParticipantOptions po = options.participant;
  if (po.name.empty() || po.name == "liftmpc") po.name = "liftmpc-service";
  po.service_limits = true;  // bounded reader payloads; the service never reads a topic it writes
  impl->participant = dds::Participant::create(po, error);
  if (!impl->participant) return nullptr;
  // Writers before readers: a definition received at once can be answered.
  // A status this service stops serving is unregistered, not disposed: the
  // serving service's status of the same OCP stays alive (docs/scale-out.md).
  impl->status_writer = impl->make_writer(TopicId::STATUS, error, /*autodispose=*/false);
  impl->solution_writer = impl->make_solution_writer(-1, error);
  impl->owned_writer[0] = impl->make_solution_writer(0, error);
  impl->owned_writer[1] = impl->make_solution_writer(1, error);
  if (!impl->status_writer || !impl->solution_writer || !impl->owned_writer[0] || !impl->owned_writer[1])
    return nullptr;
  {
    Impl* m = impl.get();
    impl->assert_thread = std::thread([m] { m->assert_loop(); });
    impl->answer_ring.resize(std::max<std::size_t>(1, options.answer_queue));
    impl->answer_thread = std::thread([m] { m->answer_loop(); });
  }
  impl->inbox = &inbox;
  // Diagnostics are optional: without the writer (e.g. DDS Security permissions
  // that do not allow liftmpc/diagnostics) the service runs without them.
  std::string diag_error;
  impl->diagnostics_writer =
      impl->participant->create_writer(TopicId::DIAGNOSTICS, nullptr, fdds::StatusMask::none(), &diag_error);
  if (!impl->diagnostics_writer)
    impl->log("warning: no diagnostics: " + diag_error +
              " (with DDS Security the permissions must allow publishing liftmpc/diagnostics)");
  return std::unique_ptr<DdsEndpoints>(new DdsEndpoints(std::move(impl)));
}

bool DdsEndpoints::start(std::string* error) {
  Impl& m = *impl_;
  m.participant->participant()->set_listener(&m.participant_listener, fdds::StatusMask::none());
  m.estimate_reader = m.make_reader(TopicId::ESTIMATE, &m.estimate_listener, error);
  m.removal_reader = m.make_reader(TopicId::REMOVAL, &m.removal_listener, error);
  m.definition_reader = m.make_reader(TopicId::DEFINITION, &m.definition_listener, error);
  if (!m.retire_thread.joinable()) m.retire_thread = std::thread([&m] { m.retire_loop(); });
  return m.estimate_reader && m.removal_reader && m.definition_reader;
}

void DdsEndpoints::stop() {
  if (!impl_->participant) return;
  impl_->stop_retirement();
  {
    // A clean stop disposes this service's diagnostics instance: clients drop it
    // at once (a crashed service's goes stale instead; client.hpp).
    std::lock_guard<std::mutex> l(impl_->diagnostics_m);
    if (impl_->diagnostics_writer && !impl_->diagnostics_out.service_name().empty()) {
      (void)impl_->diagnostics_writer->dispose(&impl_->diagnostics_out, fdds::HANDLE_NIL);
      impl_->diagnostics_out.service_name().clear();
    }
  }
  for (auto* r : {impl_->estimate_reader, impl_->definition_reader, impl_->removal_reader})
    if (r) r->set_listener(nullptr);
  impl_->participant->participant()->set_listener(nullptr);
  // Fast DDS 2.9's set_listener(nullptr) does not wait for a callback in
  // flight: take the estimate lock once so that none is, then answer what the
  // listener queued.
  {
    std::lock_guard<std::mutex> l(impl_->estimate_m);
    impl_->write_trace();
  }
  impl_->stop_answering();
}

void DdsEndpoints::publish_status(const std::string& id, OcpStatusCode code, const std::string& message,
                                  const OcpDimensions& dims, bool no_ocp, double step_cpu_us) {
  Impl& m = *impl_;
  std::lock_guard<std::mutex> l(m.status_m);
  OcpStatus st;
  st.ocp_id = id;
  st.code = code;
  st.message = message;
  st.dims = dims;
  st.service = m.opts.service_name;
  st.step_cpu_us = step_cpu_us;
  dds::to_msg(st, m.status_out);
  if (!m.participant->write(m.status_writer, &m.status_out))
    m.log("warning: could not publish the status of ocp '" + id + "'");
  m.note_status(id, code, no_ocp);
}

bool DdsEndpoints::has_diagnostics() const { return impl_->diagnostics_writer != nullptr; }

void DdsEndpoints::publish_diagnostics(const ServiceDiagnostics& d) {
  Impl& m = *impl_;
  if (!m.diagnostics_writer) return;
  std::lock_guard<std::mutex> l(m.diagnostics_m);
  dds::to_msg(d, m.diagnostics_out);
  if (!m.participant->write(m.diagnostics_writer, &m.diagnostics_out))
    m.log("warning: could not publish the diagnostics");
}

void DdsEndpoints::publish_solution(const RtiSolution& s) { impl_->write_solution(0, s); }
void DdsEndpoints::publish_solution_in_place(RtiSolution& s) { impl_->write_solution_in_place(0, s); }

void DdsEndpoints::publish_error(const std::string& ocp_id, uint64_t sequence, int64_t stamp_ns, SolveStatus status,
                                 const std::string& message) {
  impl_->write_error(0, ocp_id, sequence, stamp_ns, status, message);
}

SolutionSink& DdsEndpoints::standby_sink() { return impl_->standby; }

void DdsEndpoints::release_solution(const std::string& id, bool primary, bool standby) {
  Impl& m = *impl_;
  std::lock_guard<std::mutex> l(m.solution_m);
  msg::RtiSolution key;
  key.ocp_id(id);
  for (std::size_t i = 0; i < 2; ++i) {
    if (!(i == 0 ? primary : standby)) continue;
    fdds::DataWriter* w = m.owned_writer[i];
    const auto h = w->lookup_instance(&key);
    if (h.isDefined()) (void)w->unregister_instance(&key, h);
  }
}

void DdsEndpoints::publish_failure(const std::string& ocp_id, const std::string& why, const OcpDimensions& dims) {
  publish_status(ocp_id, OcpStatusCode::FAILED, why, dims);
}

void DdsEndpoints::release_status(const std::string& id) {
  Impl& m = *impl_;
  std::lock_guard<std::mutex> l(m.status_m);
  m.status_out.ocp_id(id);
  const auto h = m.status_writer->lookup_instance(&m.status_out);
  if (h.isDefined()) m.status_writer->unregister_instance(&m.status_out, h);
}

dds::Participant& DdsEndpoints::participant() { return *impl_->participant; }

void DdsEndpoints::log(const std::string& line) { impl_->log(line); }

std::string DdsEndpoints::describe() const { return impl_->participant->describe(); }

std::size_t DdsEndpoints::retiring_ids() const {
  std::lock_guard<std::mutex> l(impl_->retire_m);
  return impl_->retiring.size();
}

}  // namespace liftmpc::service
