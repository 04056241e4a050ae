// liftmpc::client implementation: one liftmpc::dds::Participant, writers for
// definitions / removals / estimates, readers for statuses / solutions.
//
// Synchronization (see the thread-safety note of client.hpp):
// - mu_ guards the pending solves, the status waiters, the sequence counters
//   and the matched counts; cv_ signals status arrivals and matches.
// - dispatch_mu_ (recursive) is held while subscription callbacks run, so that
//   Subscription::cancel() can wait for a running callback, also from inside one.
// - take_mu_ serializes taking samples of one reader (listener threads of
//   different transports may call on_data_available concurrently).
#include "liftmpc/client.hpp"

#include <algorithm>
#include <atomic>
#include <condition_variable>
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

struct PendingSolve {
  std::promise<RtiSolution> promise;
  clock::time_point deadline;
  std::string what;  // for the timeout message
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
  SolutionCallback cb;
  std::atomic<bool> active{true};
};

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

  std::mutex mu;
  std::condition_variable cv;
  std::map<std::pair<std::string, uint64_t>, PendingSolve> pending;
  std::vector<StatusWaiter*> status_waiters;
  std::map<std::string, uint64_t> next_seq;  // next automatic sequence per OCP
  int matched_def = 0, matched_rem = 0, matched_est = 0, matched_status = 0, matched_sol = 0;
  bool stopping = false;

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

  // --- matching -------------------------------------------------------------------
  // Endpoints are told apart by topic name: callbacks may arrive before
  // create_writer / create_reader have returned their pointers.
  static bool is_topic(const std::string& name, dds::TopicId t) { return name == dds::topic_name(t); }

  void on_publication_matched(fdds::DataWriter* w, const fdds::PublicationMatchedStatus& s) override {
    const std::string name = w->get_topic()->get_name();
    {
      std::lock_guard<std::mutex> lk(mu);
      if (is_topic(name, dds::TopicId::DEFINITION)) matched_def = s.current_count;
      else if (is_topic(name, dds::TopicId::REMOVAL)) matched_rem = s.current_count;
      else if (is_topic(name, dds::TopicId::ESTIMATE)) matched_est = s.current_count;
    }
    cv.notify_all();
  }
  void on_subscription_matched(fdds::DataReader* r, const fdds::SubscriptionMatchedStatus& s) override {
    const std::string name = r->get_topicdescription()->get_name();
    {
      std::lock_guard<std::mutex> lk(mu);
      if (is_topic(name, dds::TopicId::STATUS)) matched_status = s.current_count;
      else if (is_topic(name, dds::TopicId::SOLUTION)) matched_sol = s.current_count;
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
      {
        std::lock_guard<std::mutex> lk(mu);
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
        if (e->ocp_id.empty() || e->ocp_id == sol.ocp_id) targets.push_back(e);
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

  // --- requests -------------------------------------------------------------------
  OcpStatus request_status(const char* verb, const std::string& ocp_id, fdds::DataWriter* w, void* sample,
                           std::vector<OcpStatusCode> codes, bool need_match, Milliseconds timeout) {
    const auto deadline = clock::now() + timeout;
    StatusWaiter waiter;
    waiter.ocp_id = ocp_id;
    waiter.codes = std::move(codes);
    std::unique_lock<std::mutex> lk(mu);
    if (need_match && !wait_until(lk, deadline, [&] { return matched_rem > 0; }))
      throw TimeoutError(std::string(verb) + " '" + ocp_id + "': no liftmpc-service matched within " +
                         std::to_string(timeout.count()) + " ms (" + where() + ")");
    waiter.after_ns = dds_now_ns();
    status_waiters.push_back(&waiter);
    lk.unlock();
    bool written;
    if (w == def_w) {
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
      const bool service = matched_def > 0 && matched_status > 0;
      throw TimeoutError(std::string(verb) + " '" + ocp_id + "': no status within " +
                         std::to_string(timeout.count()) + " ms (" +
                         (service ? "a liftmpc-service is matched but did not answer"
                                  : "no liftmpc-service matched") +
                         "; " + where() + ")");
    }
    return waiter.status;
  }

  /// Registers the pending solve and writes the estimate. The returned future
  /// holds the solution or an exception (timeout via the reaper / caller).
  std::future<RtiSolution> submit(const StateEstimate& est, clock::time_point deadline, Milliseconds timeout) {
    std::promise<RtiSolution> local;
    std::future<RtiSolution> fut = local.get_future();
    const std::string what = "solve '" + est.ocp_id + "' #" + std::to_string(est.sequence);
    if (est.ocp_id.empty()) {
      local.set_exception(std::make_exception_ptr(Error("solve: ocp_id: must not be empty")));
      return fut;
    }
    msg::StateEstimate m;
    dds::to_msg(est, m);
    std::unique_lock<std::mutex> lk(mu);
    if (!wait_until(lk, deadline, [&] { return matched_est > 0 && matched_sol > 0; })) {
      local.set_exception(std::make_exception_ptr(
          TimeoutError(what + ": no liftmpc-service matched within " + std::to_string(timeout.count()) +
                       " ms (" + where() + ")")));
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
    if (!part->write(est_w, &m)) {
      std::lock_guard<std::mutex> g(mu);
      auto it = pending.find(key);
      if (it != pending.end()) {
        it->second.promise.set_exception(
            std::make_exception_ptr(Error(what + ": the DDS write failed (" + where() + ")")));
        pending.erase(it);
      }
    }
    return fut;
  }

  /// Expires pending solves whose deadline passed (the asynchronous form's timeouts).
  void reap() {
    std::unique_lock<std::mutex> lk(mu);
    while (!stopping) {
      auto next = clock::time_point::max();
      const auto now = clock::now();
      for (auto it = pending.begin(); it != pending.end();) {
        if (it->second.deadline <= now) {
          it->second.promise.set_exception(std::make_exception_ptr(
              TimeoutError(it->second.what + " (" + where() + ")")));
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
  std::string err;
  d.part = dds::Participant::create(po, &err);
  if (!d.part)
    throw Error("cannot create the DDS participant (domain " + std::to_string(domain_id) + ", transport " +
                to_string(options.transport) + ", profile " +
                (options.profile_file.empty() ? std::string("none") : options.profile_file) + "): " + err);
  const auto pub_mask = fdds::StatusMask::publication_matched();
  const auto sub_mask = fdds::StatusMask::data_available() << fdds::StatusMask::subscription_matched();
  auto check = [&](auto* e, const char* topic) {
    if (!e) throw Error(std::string("cannot create the DDS endpoint on ") + topic + ": " + err);
    return e;
  };
  // The pointers are written here, before any method that reads them can run
  // (listeners identify endpoints by topic name, not by these pointers).
  d.def_w = check(d.part->create_writer(dds::TopicId::DEFINITION, &d, pub_mask, &err), "liftmpc/ocp/definition");
  d.rem_w = check(d.part->create_writer(dds::TopicId::REMOVAL, &d, pub_mask, &err), "liftmpc/ocp/removal");
  d.est_w = check(d.part->create_writer(dds::TopicId::ESTIMATE, &d, pub_mask, &err), "liftmpc/estimate");
  d.status_r = check(d.part->create_reader(dds::TopicId::STATUS, &d, sub_mask, &err), "liftmpc/ocp/status");
  d.sol_r = check(d.part->create_reader(dds::TopicId::SOLUTION, &d, sub_mask, &err), "liftmpc/solution");
  d.reaper = std::thread([&d] { d.reap(); });
}

Client::~Client() {
  if (impl_) impl_->shutdown();
}

int Client::domain_id() const { return impl_->domain; }

bool Client::wait_for_service(Milliseconds timeout) {
  Impl& d = *impl_;
  std::unique_lock<std::mutex> lk(d.mu);
  return d.wait_until(lk, clock::now() + timeout, [&] {
    return d.matched_def > 0 && d.matched_rem > 0 && d.matched_est > 0 && d.matched_status > 0 &&
           d.matched_sol > 0;
  });
}

OcpStatus Client::define(const OcpDefinition& def, Milliseconds timeout) {
  if (def.id.empty()) throw Error("define: id: must not be empty");
  msg::OcpDefinition m;
  dds::to_msg(def, m);
  return impl_->request_status("define", def.id, impl_->def_w, &m,
                               {OcpStatusCode::ACCEPTED, OcpStatusCode::REJECTED, OcpStatusCode::FAILED},
                               /*need_match=*/false, timeout);
}

OcpStatus Client::remove(const std::string& ocp_id, Milliseconds timeout) {
  if (ocp_id.empty()) throw Error("remove: ocp_id: must not be empty");
  msg::OcpRemoval m;
  dds::to_removal_msg(ocp_id, m);
  OcpStatus st = impl_->request_status("remove", ocp_id, impl_->rem_w, &m,
                                       {OcpStatusCode::REMOVED, OcpStatusCode::REJECTED, OcpStatusCode::FAILED},
                                       /*need_match=*/true, timeout);
  if (st.code == OcpStatusCode::REMOVED) {
    // Drop this client's definition of the id from the (transient-local) writer
    // history, so that a service started later does not define it again.
    // Unregistering (not disposing) does not make a running service remove anything.
    msg::OcpDefinition key;
    key.id(ocp_id);
    std::lock_guard<std::mutex> g(impl_->def_mu);
    (void)impl_->def_w->unregister_instance(&key, eprosima::fastrtps::rtps::c_InstanceHandle_Unknown);
  }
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
      const std::string what = it->second.what;
      impl_->pending.erase(it);
      throw TimeoutError(what + " (" + impl_->where() + ")");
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

}  // namespace liftmpc::client
