// Test harness for the DDS tests: a raw-DDS test client built on liftmpc_dds
// (participant.hpp + convert.hpp, no liftmpc::client), and a liftmpc-service
// child process (fork + exec of the real binary, stderr to a log file).
#pragma once

#include <fcntl.h>
#include <signal.h>
#include <sys/stat.h>
#include <sys/types.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cmath>
#include <condition_variable>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <ctime>
#include <dirent.h>
#include <fstream>
#include <functional>
#include <map>
#include <mutex>
#include <set>
#include <sstream>
#include <stdexcept>
#include <string>
#include <thread>
#include <utility>
#include <vector>

#include "child_process.hpp"
#include "liftmpc/dds/convert.hpp"
#include "liftmpc/dds/participant.hpp"
#include "liftmpc/msg/liftmpc.h"
#include "liftmpc/problems.hpp"
#include "liftmpc/types.hpp"

namespace liftmpc::ddstest {

namespace fdds = eprosima::fastdds::dds;
using Clock = std::chrono::steady_clock;
using namespace std::chrono_literals;

// ------------------------------------------------------------------ shm cleanup
// Removes /dev/shm/fastrtps_* and sem.fastrtps_* files that no live process
// maps or holds open, restricted to (a) port segments of `domain` (ports
// 7400 + 250 * domain .. + 249) and (b) participant segments created since
// `since` and at least five seconds older than the scan. Used after a SIGKILL (Fast DDS cannot
// clean up for a killed process). Returns the number of files removed.
// Mappings held by this process do not count: Fast DDS caches the segments of
// remote (also dead) participants process-wide, and unlinking a name leaves
// existing mappings valid. Call it when this process has no live participant.
inline std::set<std::string> shm_files_in_use() {
  const std::string self = std::to_string(getpid());
  std::set<std::string> used;
  DIR* proc = opendir("/proc");
  if (!proc) return used;
  while (dirent* d = readdir(proc)) {
    if (d->d_name[0] < '0' || d->d_name[0] > '9' || self == d->d_name) continue;
    const std::string base = std::string("/proc/") + d->d_name;
    std::ifstream maps(base + "/maps");
    std::string line;
    while (std::getline(maps, line)) {
      const auto pos = line.find("/dev/shm/");
      if (pos != std::string::npos) used.insert(line.substr(pos + 9));
    }
    if (DIR* fds = opendir((base + "/fd").c_str())) {
      while (dirent* f = readdir(fds)) {
        char target[512];
        const std::string link = base + "/fd/" + f->d_name;
        const ssize_t n = readlink(link.c_str(), target, sizeof target - 1);
        if (n > 0) {
          target[n] = 0;
          if (std::strncmp(target, "/dev/shm/", 9) == 0) used.insert(target + 9);
        }
      }
      closedir(fds);
    }
  }
  closedir(proc);
  return used;
}

inline int cleanup_shm(int domain, std::time_t since) {
  // Only files older than the scan by a margin: scanning /proc takes seconds on a
  // loaded machine, and a segment that another test's live process created
  // meanwhile (not mapped yet when its maps were read) must not be unlinked
  // (that made fresh shared-memory clients of parallel tests undiscoverable).
  const std::time_t scan_start = std::time(nullptr);
  const std::set<std::string> used = shm_files_in_use();
  const int port_lo = 7400 + 250 * domain, port_hi = port_lo + 249;
  int removed = 0;
  DIR* dir = opendir("/dev/shm");
  if (!dir) return 0;
  std::vector<std::string> victims;
  const std::time_t now = std::time(nullptr);
  while (dirent* d = readdir(dir)) {
    std::string name = d->d_name;
    std::string core = name;
    if (core.rfind("sem.", 0) == 0) core = core.substr(4);
    if (core.rfind("fastrtps_", 0) != 0) continue;
    if (used.count(name)) continue;
    bool ours = false;
    if (core.rfind("fastrtps_port", 0) == 0) {
      const int port = std::atoi(core.c_str() + 13);
      ours = port >= port_lo && port <= port_hi;
    } else {
      struct stat st {};
      const std::string path = "/dev/shm/" + name;
      std::string seg = core;
      if (seg.size() > 3 && seg.compare(seg.size() - 3, 3, "_el") == 0) seg.resize(seg.size() - 3);
      if (used.count(seg)) continue;  // lock file of a live segment
      ours = stat(path.c_str(), &st) == 0 && st.st_mtime >= since && st.st_mtime + 5 <= scan_start &&
             st.st_mtime + 1 <= now;
    }
    if (ours) victims.push_back(name);
  }
  closedir(dir);
  for (const auto& v : victims)
    if (unlink(("/dev/shm/" + v).c_str()) == 0) ++removed;
  return removed;
}

// ------------------------------------------------------------------ service process
// liftmpc-service as a child process (the shared launcher, tests/support/child_process.hpp),
// stdout+stderr appended to a temporary log file that is removed unless keep_log().
class ServiceProcess {
 public:
  ServiceProcess() = default;
  ServiceProcess(const ServiceProcess&) = delete;
  ServiceProcess& operator=(const ServiceProcess&) = delete;
  ~ServiceProcess() {
    kill9();
    if (!log_path_.empty() && !keep_log_) unlink(log_path_.c_str());
  }
  /// Keep the log file after destruction (the fixture does so for failed tests).
  void keep_log() { keep_log_ = true; }

  /// Starts `binary --domain D --stats-period 1 <extra...>` with stderr+stdout to the log file.
  void start(const std::string& binary, int domain, const std::vector<std::string>& extra = {}) {
    if (log_path_.empty()) log_path_ = support::temp_file("liftmpc-service-test-");
    std::vector<std::string> args = {binary, "--domain", std::to_string(domain), "--stats-period", "1"};
    args.insert(args.end(), extra.begin(), extra.end());
    support::ChildOptions o;
    o.stdout_path = o.stderr_path = log_path_;
    o.append = true;
    child_.start(args, o);
  }

  bool running() const { return child_.pid() > 0; }
  pid_t pid() const { return child_.pid(); }

  /// SIGTERM, then waits (up to `timeout`); returns the exit code (-1 when it
  /// had to be killed or died from a signal).
  int stop(std::chrono::milliseconds timeout = 10s) {
    if (!running()) return -1;
    return child_.stop(timeout, SIGTERM);
  }

  void kill9() { child_.kill(); }

  /// Still alive (not exited, not crashed)?
  bool alive() { return child_.running(); }

  std::string log() const { return support::read_file(log_path_); }
  const std::string& log_path() const { return log_path_; }

 private:
  support::ChildProcess child_;
  bool keep_log_ = false;
  std::string log_path_;
};

/// A delta-robot estimate near the equilibrium, perturbed by the sequence number
/// (the same for every DDS test that drives problems::delta_robot).
inline StateEstimate delta_robot_estimate(const std::string& id, uint64_t seq) {
  StateEstimate e;
  e.ocp_id = id;
  e.sequence = seq;
  e.stamp_ns = static_cast<int64_t>(seq) * 1000;
  e.x0 = problems::delta_robot_equilibrium_state();
  for (std::size_t i = 0; i < e.x0.size(); ++i) e.x0[i] += 1e-3 * std::sin(0.7 * static_cast<double>(seq) + static_cast<double>(i));
  return e;
}

// ------------------------------------------------------------------ raw DDS clients
// The endpoints every raw-DDS test client has (a participant with the definition,
// removal and estimate writers and the status and solution readers) and the take
// loop of its readers. What a client records is its own: it overrides on_solution
// and on_status (called on the listener thread, one reader at a time, without m_;
// they lock m_ themselves) and waits on cv_, which is notified after each batch.
// A derived class calls close() first in its destructor, so that no callback runs
// into members already destroyed.
class RawClient : public fdds::DataReaderListener {
 public:
  /// `exclusive_lease_ms` > 0: the solution reader asks for EXCLUSIVE ownership
  /// and liveliness MANUAL_BY_TOPIC with that lease, as liftmpc::client does
  /// (docs/scale-out.md); else the topic's default QoS (SHARED).
  RawClient(const std::string& name, int domain, dds::Transport transport, const std::string& profile,
            double exclusive_lease_ms = 0) {
    dds::ParticipantOptions o;
    o.domain_id = domain;
    o.transport = transport;
    o.profile_file = profile;
    o.name = name;
    std::string err;
    part_ = dds::Participant::create(o, &err);
    if (!part_) throw std::runtime_error(name + ": " + err);
    def_w_ = part_->create_writer(dds::TopicId::DEFINITION);
    rem_w_ = part_->create_writer(dds::TopicId::REMOVAL);
    est_w_ = part_->create_writer(dds::TopicId::ESTIMATE);
    status_r_ = part_->create_reader(dds::TopicId::STATUS, this);
    if (exclusive_lease_ms > 0) {
      fdds::DataReaderQos q = part_->reader_qos(dds::TopicId::SOLUTION);
      q.ownership().kind = fdds::EXCLUSIVE_OWNERSHIP_QOS;
      q.liveliness().kind = fdds::MANUAL_BY_TOPIC_LIVELINESS_QOS;
      q.liveliness().lease_duration = eprosima::fastrtps::Duration_t(exclusive_lease_ms * 1e-3);
      sol_r_ = part_->subscriber()->create_datareader(
          part_->topic(dds::TopicId::SOLUTION), q, this,
          fdds::StatusMask::data_available() << fdds::StatusMask::liveliness_changed());
    } else {
      sol_r_ = part_->create_reader(dds::TopicId::SOLUTION, this);
    }
    if (!def_w_ || !rem_w_ || !est_w_ || !status_r_ || !sol_r_) throw std::runtime_error(name + ": endpoints");
  }
  RawClient(const RawClient&) = delete;
  RawClient& operator=(const RawClient&) = delete;
  ~RawClient() override { close(); }

  dds::Participant& participant() { return *part_; }

  void define(const OcpDefinition& def) {
    msg::OcpDefinition m;
    dds::to_msg(def, m);
    if (!part_->write(def_w_, &m)) throw std::runtime_error("define: write failed");
  }
  /// Publishes a raw definition message (to send values the plain structs cannot hold).
  void define_raw(msg::OcpDefinition& m) {
    if (!part_->write(def_w_, &m)) throw std::runtime_error("define: write failed");
  }
  /// The removal sample alone.
  void write_removal(const std::string& id) {
    msg::OcpRemoval m;
    dds::to_removal_msg(id, m);
    if (!part_->write(rem_w_, &m)) throw std::runtime_error("remove: write failed");
  }
  void send(const StateEstimate& e) {
    msg::StateEstimate m;
    dds::to_msg(e, m);
    if (!part_->write(est_w_, &m)) throw std::runtime_error("send: write failed");
  }

  void on_data_available(fdds::DataReader* r) final {
    std::lock_guard<std::mutex> take(take_m_);
    fdds::SampleInfo info;
    if (r == sol_r_) {
      msg::RtiSolution m;
      while (dds::ok(r->take_next_sample(&m, &info))) {
        if (!info.valid_data) continue;
        RtiSolution s;
        dds::from_msg(m, s);
        on_solution(std::move(s));
      }
    } else {
      msg::OcpStatus m;
      while (dds::ok(r->take_next_sample(&m, &info))) {
        if (!info.valid_data) continue;
        OcpStatus s;
        dds::from_msg(m, s);
        on_status(std::move(s));
      }
    }
    cv_.notify_all();
  }

 protected:
  virtual void on_solution(RtiSolution&& s) = 0;
  virtual void on_status(OcpStatus&& s) = 0;
  /// Deletes the participant (no callback after it returns). Idempotent.
  void close() { part_.reset(); }

  std::unique_ptr<dds::Participant> part_;
  fdds::DataWriter* def_w_ = nullptr;
  fdds::DataWriter* rem_w_ = nullptr;
  fdds::DataWriter* est_w_ = nullptr;
  fdds::DataReader* status_r_ = nullptr;
  fdds::DataReader* sol_r_ = nullptr;
  std::mutex take_m_;
  std::mutex m_;
  std::condition_variable cv_;
};

// The DDS tests' client: every status per id, the latest solution per (id, sequence)
// with its arrival index, pings ("__ping__") counted apart.
class TestClient : public RawClient {
 public:
  explicit TestClient(int domain, dds::Transport transport = dds::Transport::BOTH, const std::string& profile = "")
      : RawClient("liftmpc-test-client", domain, transport, profile) {}
  ~TestClient() override { close(); }

  /// Waits until a service matched every endpoint (estimates are VOLATILE).
  /// With `full` false only the estimate and solution endpoints must match (echo servers).
  bool wait_service(std::chrono::milliseconds timeout = 15s, bool full = true) {
    const auto deadline = Clock::now() + timeout;
    while (Clock::now() < deadline) {
      fdds::PublicationMatchedStatus pe, pd, pr;
      fdds::SubscriptionMatchedStatus ss, sst;
      est_w_->get_publication_matched_status(pe);
      def_w_->get_publication_matched_status(pd);
      rem_w_->get_publication_matched_status(pr);
      sol_r_->get_subscription_matched_status(ss);
      status_r_->get_subscription_matched_status(sst);
      if (pe.current_count > 0 && ss.current_count > 0 &&
          (!full || (pd.current_count > 0 && pr.current_count > 0 && sst.current_count > 0)))
        return true;
      std::this_thread::sleep_for(10ms);
    }
    return false;
  }

  /// Round trip of a "ping" estimate (ocp id "__ping__": the service answers
  /// UNKNOWN_OCP, an echo echoes it), repeated until one is answered. Matching
  /// as seen from this side does not prove the other side matched us yet, and a
  /// VOLATILE reader drops what was written before it matched the writer.
  bool ping(std::chrono::milliseconds timeout = 15s) {
    const auto deadline = Clock::now() + timeout;
    StateEstimate e;
    e.ocp_id = kPing;
    e.x0 = {0.0};
    while (Clock::now() < deadline) {
      e.sequence = ++ping_seq_;
      send(e);
      std::unique_lock<std::mutex> l(m_);
      if (cv_.wait_for(l, 200ms, [&] { return pings_ > 0; })) return true;
    }
    return false;
  }
  static constexpr const char* kPing = "__ping__";

  void remove(const std::string& id) { write_removal(id); }
  /// What liftmpc::client does after a REMOVED status: unregister this
  /// participant's definition (without disposing), removal and estimate
  /// instances of the id, so that the service's readers can forget it.
  void forget(const std::string& id) {
    msg::OcpDefinition d;
    d.id(id);
    (void)def_w_->unregister_instance(&d, fdds::HANDLE_NIL);
    msg::OcpRemoval r;
    r.ocp_id(id);
    (void)rem_w_->unregister_instance(&r, fdds::HANDLE_NIL);
    msg::StateEstimate e;
    e.ocp_id(id);
    (void)est_w_->unregister_instance(&e, fdds::HANDLE_NIL);
  }

  /// Waits for a status of `id` received after `after` statuses of that id
  /// (0 = any) and returns it.
  bool wait_status(const std::string& id, OcpStatus* out, std::chrono::milliseconds timeout = 20s,
                   std::size_t after = 0) {
    std::unique_lock<std::mutex> l(m_);
    const bool ok = cv_.wait_for(l, timeout, [&] { return statuses_[id].size() > after; });
    if (ok && out) *out = statuses_[id].back();
    return ok;
  }
  std::size_t status_count(const std::string& id) {
    std::lock_guard<std::mutex> l(m_);
    return statuses_[id].size();
  }

  bool wait_solution(const std::string& id, uint64_t seq, RtiSolution* out,
                     std::chrono::milliseconds timeout = 20s) {
    std::unique_lock<std::mutex> l(m_);
    const auto key = std::make_pair(id, seq);
    const bool ok = cv_.wait_for(l, timeout, [&] { return solutions_.count(key) > 0; });
    if (ok && out) *out = solutions_[key];
    return ok;
  }
  /// All solutions received so far (key: ocp id, sequence) and how many arrived in total.
  std::map<std::pair<std::string, uint64_t>, RtiSolution> solutions() {
    std::lock_guard<std::mutex> l(m_);
    return solutions_;
  }
  /// 1-based arrival index of a solution (0 = not received).
  std::size_t arrival(const std::string& id, uint64_t seq) {
    std::lock_guard<std::mutex> l(m_);
    auto it = order_.find({id, seq});
    return it == order_.end() ? 0 : it->second;
  }
  std::size_t solutions_received() {
    std::lock_guard<std::mutex> l(m_);
    return received_;
  }
  bool wait_solutions(std::size_t n, std::chrono::milliseconds timeout) {
    std::unique_lock<std::mutex> l(m_);
    return cv_.wait_for(l, timeout, [&] { return solutions_.size() >= n; });
  }

  /// Sends the estimate and waits for its answer.
  RtiSolution solve(const StateEstimate& e, std::chrono::milliseconds timeout = 20s) {
    send(e);
    RtiSolution s;
    if (!wait_solution(e.ocp_id, e.sequence, &s, timeout))
      throw std::runtime_error("no solution for '" + e.ocp_id + "' #" + std::to_string(e.sequence));
    return s;
  }

 protected:
  void on_solution(RtiSolution&& s) override {
    std::lock_guard<std::mutex> l(m_);
    if (s.ocp_id == kPing) {
      ++pings_;
      return;
    }
    ++received_;
    order_[{s.ocp_id, s.sequence}] = received_;
    solutions_[{s.ocp_id, s.sequence}] = std::move(s);
  }
  void on_status(OcpStatus&& s) override {
    std::lock_guard<std::mutex> l(m_);
    statuses_[s.ocp_id].push_back(std::move(s));
  }

 private:
  std::map<std::string, std::vector<OcpStatus>> statuses_;
  std::map<std::pair<std::string, uint64_t>, RtiSolution> solutions_;
  std::map<std::pair<std::string, uint64_t>, std::size_t> order_;
  std::size_t received_ = 0;
  std::size_t pings_ = 0;
  uint64_t ping_seq_ = 0;
};

}  // namespace liftmpc::ddstest
