// liftmpc-bench dds [--json [FILE|-]] [--samples N] [--period-us P] [--service PATH] [--trace]
//                   [--domain D] [--transport shm,udp] [--echo-work-us W] [--nack-suppression-ms M]
// liftmpc-bench dds --loss-test [--loss-percent P] [--loss-samples N] [--period-us P] [--domain D]
//
// Round-trip latency of one RTI step through a real liftmpc-service process
// (estimate out -> solution in, delta robot OCP) against
//   - the solver called in-process on the same OCP (feedback() wall time), and
//   - a raw Fast DDS echo: a second process (this binary, --echo-server) that
//     answers each StateEstimate with an RtiSolution of the same size as the
//     service's, from its DataReaderListener,
// measured in the same run, over shared memory and over UDP loopback. The
// service and the echo run at the same time on two domains and are measured in
// alternating blocks of 100 samples, so both see the same machine load.
// Estimates are paced (--period-us, default 2000 us) so that the service's
// preparation of the next sample has finished, as in a control loop.
// Only loopback transports are used (liftmpc_dds's defaults).
// Equal terms: the echo answers with the service's sample (the same u0/U/X
// sizes, a `service` name of the same form, no message; checked after the
// warm-up) on a writer with the service's solution-writer QoS (heartbeat,
// depth, nack suppression); both get the same estimate sample from the same
// client code. After the rows: the CPU time per round trip of every thread of
// the service, the echo and the client (/proc/PID/task/*/schedstat over the
// measured blocks; ThreadCpu in dds_client.hpp). --trace adds the service's
// own per-phase stamps (LIFTMPC_SERVICE_TRACE, service/src/hot_path_trace.hpp).
#if __has_include("liftmpc/dds/participant.hpp") && __has_include("liftmpc/ocp_solver.hpp") && \
    __has_include("liftmpc/problems.hpp")

#include <pthread.h>
#include <sched.h>
#include <signal.h>
#include <time.h>
#include <sys/resource.h>
#include <unistd.h>

#include <algorithm>
#include <array>
#include <atomic>
#include <cmath>
#include <chrono>
#include <condition_variable>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <mutex>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include <fastdds/dds/domain/DomainParticipantFactory.hpp>
#include <fastdds/dds/publisher/Publisher.hpp>
#include <fastdds/dds/subscriber/Subscriber.hpp>
#include <fastdds/rtps/transport/test_UDPv4TransportDescriptor.h>
#include <fastrtps/xmlparser/XMLProfileManager.h>

#include "cli.hpp"
#include "liftmpc/dds/safe_type_support.hpp"
#include "dds_client.hpp"
#include "liftmpc/dds/convert.hpp"
#include "liftmpc/dds/participant.hpp"
#include "liftmpc/msg/liftmpc.h"
#include "liftmpc/ocp_solver.hpp"
#include "liftmpc/problems.hpp"
#include "launch.hpp"
#include "machine.hpp"

namespace {

namespace fdds = eprosima::fastdds::dds;
namespace ldds = liftmpc::dds;
using liftmpc::bench::now_us;
using liftmpc::bench::summarize;
using liftmpc::bench::Summary;
using namespace std::chrono_literals;

liftmpc::OcpDefinition bench_ocp() {
  liftmpc::OcpDefinition d = liftmpc::problems::delta_robot(liftmpc::IntegratorScheme::EXACT_LIFTED, 4, 1);
  d.id = "bench_robot";
  return d;
}

liftmpc::StateEstimate bench_estimate(uint64_t seq) {
  liftmpc::StateEstimate e;
  e.ocp_id = "bench_robot";
  e.sequence = seq;
  e.stamp_ns = static_cast<int64_t>(seq);
  e.x0 = liftmpc::problems::delta_robot_equilibrium_state();
  for (std::size_t i = 0; i < e.x0.size(); ++i) e.x0[i] += 1e-3 * std::sin(0.05 * static_cast<double>(seq) + static_cast<double>(i));
  return e;
}

double cpu_us() {
  timespec t{};
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &t);
  return static_cast<double>(t.tv_sec) * 1e6 + static_cast<double>(t.tv_nsec) * 1e-3;
}

// A writer of topic `t` with the participant's QoS for it and, when
// `nack_suppression_us` >= 0, that nackSupressionDuration (Fast DDS: 0).
// `like_service`: the service's solution-writer QoS besides (heartbeat 250 ms,
// depth 2 x --queue = 128: service/src/dds_endpoints.cpp), for the echo: equal terms.
fdds::DataWriter* bench_writer(ldds::Participant& p, ldds::TopicId t, double nack_suppression_us,
                               bool like_service = false) {
  fdds::DataWriterQos q = p.writer_qos(t);
  if (nack_suppression_us >= 0)
    q.reliable_writer_qos().times.nackSupressionDuration = eprosima::fastrtps::Duration_t(nack_suppression_us * 1e-6);
  if (like_service) {
    q.reliable_writer_qos().times.heartbeatPeriod = eprosima::fastrtps::Duration_t(0, 250000000);
    q.history().depth = 128;
    q.resource_limits().max_samples_per_instance = 128;
  }
  return p.publisher()->create_datawriter(p.topic(t), q, nullptr, fdds::StatusMask::none());
}

// ---------------------------------------------------------------- echo server
struct EchoServer : fdds::DataReaderListener {
  ldds::Participant* p = nullptr;
  fdds::DataWriter* w = nullptr;
  liftmpc::msg::StateEstimate in;
  liftmpc::msg::RtiSolution out;
  bool trace = false;  // also the CPU time of each write (a clock_gettime system call before and after)
  double last_write_us = 0, last_write_cpu_us = 0;  // the previous write's duration, CPU time (slots 3, 6)
  // --echo-work-us W: after each answer a worker thread spends W us of CPU time,
  // as the service's preparation does (the same hand-off: woken after the write,
  // nice +5, moved to the listener's CPU first); 0 = a plain echo.
  double work_us = 0;
  std::mutex wm;
  std::condition_variable wcv;
  bool want = false, stop = false;
  int listener_cpu = -1;
  std::thread worker;
  void start_worker() {
    if (work_us <= 0) return;
    worker = std::thread([this] {
      (void)setpriority(PRIO_PROCESS, static_cast<id_t>(gettid()), getpriority(PRIO_PROCESS, 0) + 5);
      std::unique_lock<std::mutex> l(wm);
      for (;;) {
        wcv.wait(l, [&] { return want || stop; });
        if (stop) return;
        want = false;
        const int cpu = listener_cpu;
        l.unlock();
        cpu_set_t allowed, one;
        if (cpu >= 0 && sched_getcpu() != cpu && pthread_getaffinity_np(pthread_self(), sizeof allowed, &allowed) == 0) {
          CPU_ZERO(&one);
          CPU_SET(cpu, &one);
          if (pthread_setaffinity_np(pthread_self(), sizeof one, &one) == 0)
            (void)pthread_setaffinity_np(pthread_self(), sizeof allowed, &allowed);
        }
        const double c0 = cpu_us();
        volatile double acc = 0;
        while (cpu_us() - c0 < work_us)
          for (int i = 0; i < 2000; ++i) acc = acc + std::sqrt(static_cast<double>(i) + acc * 1e-9);
        l.lock();
      }
    });
  }
  void stop_worker() {
    {
      std::lock_guard<std::mutex> l(wm);
      stop = true;
    }
    wcv.notify_all();
    if (worker.joinable()) worker.join();
  }
  void on_data_available(fdds::DataReader* r) override {
    const double entry = now_us();
    fdds::SampleInfo info;
    while (ldds::ok(r->take_next_sample(&in, &info))) {
      if (!info.valid_data) continue;
      const double taken = now_us();
      out.ocp_id(in.ocp_id());
      out.sequence(in.sequence());
      out.stamp_ns(in.stamp_ns());
      // Trace stamps (steady clock, us; the same clock in every process of the host):
      // listener entry, sample taken, write start, previous write's duration.
      if (out.U().size() >= 8) {
        out.U()[0] = entry;
        out.U()[1] = taken;
        out.U()[3] = last_write_us;
        out.U()[6] = last_write_cpu_us;
        out.U()[2] = now_us();
      }
      const double ws = now_us(), wc = trace ? cpu_us() : 0;
      p->write(w, &out);
      last_write_us = now_us() - ws;
      if (trace) last_write_cpu_us = cpu_us() - wc;
      if (work_us > 0) {
        {
          std::lock_guard<std::mutex> l(wm);
          want = true;
          listener_cpu = sched_getcpu();
        }
        wcv.notify_one();
      }
    }
  }
};

int run_echo_server(int domain, ldds::Transport t, int nu, int nU, int nX, bool trace, double nack_us, double work_us) {
  sigset_t set;
  sigemptyset(&set);
  sigaddset(&set, SIGTERM);
  sigaddset(&set, SIGINT);
  pthread_sigmask(SIG_BLOCK, &set, nullptr);
  ldds::ParticipantOptions o;
  o.domain_id = domain;
  o.transport = t;
  o.name = "liftmpc-bench-echo";
  std::string err;
  auto p = ldds::Participant::create(o, &err);
  if (!p) {
    std::fprintf(stderr, "echo: %s\n", err.c_str());
    return 2;
  }
  EchoServer echo;
  echo.p = p.get();
  echo.trace = trace;
  echo.work_us = work_us;
  echo.start_worker();
  // The same sample as the service's answer: besides u0/U/X (sizes given) and the
  // fixed-size stats, a `service` name of the service's form (<host>-<pid>).
  {
    char host[256] = {};
    if (gethostname(host, sizeof host - 1) != 0 || host[0] == 0) std::snprintf(host, sizeof host, "host");
    echo.out.service(std::string(host) + "-" + std::to_string(getpid()));
  }
  echo.out.u0().assign(nu, 0.5);
  echo.out.U().assign(nU, 0.25);
  echo.out.X().assign(nX, 0.125);
  echo.w = bench_writer(*p, ldds::TopicId::SOLUTION, nack_us, /*like_service=*/true);
  fdds::DataReader* r = p->create_reader(ldds::TopicId::ESTIMATE, &echo);
  if (!echo.w || !r) return 2;
  int sig = 0;
  sigwait(&set, &sig);
  p->participant()->delete_contained_entities();  // no callback after this
  echo.stop_worker();
  p.reset();
  return 0;
}

// ---------------------------------------------------------------- bench client
struct BenchClient : fdds::DataReaderListener {
  std::unique_ptr<ldds::Participant> p;
  fdds::DataWriter* def_w = nullptr;
  fdds::DataWriter* est_w = nullptr;
  fdds::DataReader* sol_r = nullptr;
  fdds::DataReader* status_r = nullptr;
  fdds::DataReader* diag_r = nullptr;
  liftmpc::msg::RtiSolution sol;
  liftmpc::msg::OcpStatus status;
  liftmpc::msg::ServiceDiagnostics diag_msg;
  liftmpc::OcpDiagnostics diag;  // the service's own view of bench_robot (latest sample)
  std::mutex m;
  std::condition_variable cv;
  uint64_t last_seq = 0;
  int last_status_code = -1;
  std::size_t last_u_size = 0, last_x_size = 0;
  int32_t last_solve_status = 0;
  std::size_t last_service_size = 0, last_message_size = 0;
  // Trace (--trace): the answer's first 8 U values (the echo's / an instrumented
  // service's stamps), when this listener was entered and took it.
  std::array<double, 8> last_stamps{};
  double cb_entry_us = 0, cb_taken_us = 0, write_cpu_us = 0;
  bool trace = false;  // the CPU time of each estimate write (two clock_gettime system calls)

  bool init(int domain, ldds::Transport t, bool with_definition, double nack_us = -1) {
    ldds::ParticipantOptions o;
    o.domain_id = domain;
    o.transport = t;
    o.name = "liftmpc-bench-client";
    p = liftmpc::bench::bench_participant(o, "bench client");
    if (!p) return false;
    est_w = bench_writer(*p, ldds::TopicId::ESTIMATE, nack_us);
    sol_r = p->create_reader(ldds::TopicId::SOLUTION, this);
    if (with_definition) {
      def_w = p->create_writer(ldds::TopicId::DEFINITION);
      status_r = p->create_reader(ldds::TopicId::STATUS, this);
      diag_r = p->create_reader(ldds::TopicId::DIAGNOSTICS, this);
    }
    return est_w && sol_r;
  }
  ~BenchClient() override { p.reset(); }

  void on_data_available(fdds::DataReader* r) override {
    fdds::SampleInfo info;
    const double entry = now_us();
    if (r == sol_r) {
      while (ldds::ok(r->take_next_sample(&sol, &info))) {
        if (!info.valid_data) continue;
        const double taken = now_us();
        std::lock_guard<std::mutex> l(m);
        cb_entry_us = entry;
        cb_taken_us = taken;
        for (std::size_t k = 0; k < last_stamps.size() && k < sol.U().size(); ++k) last_stamps[k] = sol.U()[k];
        last_seq = sol.sequence();
        last_u_size = sol.U().size();
        last_x_size = sol.X().size();
        last_solve_status = sol.status();
        last_service_size = sol.service().size();
        last_message_size = sol.message().size();
      }
    } else if (r == diag_r) {
      while (ldds::ok(r->take_next_sample(&diag_msg, &info))) {
        if (!info.valid_data) continue;
        liftmpc::ServiceDiagnostics d;
        ldds::from_msg(diag_msg, d);
        std::lock_guard<std::mutex> l(m);
        for (const auto& o : d.ocps)
          if (o.ocp == "bench_robot") diag = o;
      }
    } else {
      while (ldds::ok(r->take_next_sample(&status, &info))) {
        if (!info.valid_data) continue;
        std::lock_guard<std::mutex> l(m);
        last_status_code = status.code();
      }
    }
    cv.notify_all();
  }

  bool wait_matched(std::chrono::milliseconds timeout) {
    return liftmpc::bench::wait_matched({est_w}, {sol_r}, timeout);
  }

  // One round trip: returns the latency in us, or -1 when not answered in 1 s.
  struct Trace {
    double t0 = 0, written = 0, cb_entry = 0, cb_taken = 0, woken = 0, write_cpu = 0;
    std::array<double, 8> stamps{};
  };
  double round_trip(liftmpc::msg::StateEstimate& e, Trace* tr = nullptr) {
    const uint64_t seq = e.sequence();
    const double t0 = now_us(), c0 = trace ? cpu_us() : 0;
    p->write(est_w, &e);
    const double written = now_us();
    if (trace) write_cpu_us = cpu_us() - c0;
    std::unique_lock<std::mutex> l(m);
    if (!cv.wait_for(l, 1s, [&] { return last_seq >= seq; })) return -1;
    const double woken = now_us();
    if (tr) *tr = Trace{t0, written, cb_entry_us, cb_taken_us, woken, write_cpu_us, last_stamps};
    return woken - t0;
  }
};

struct Row {
  std::string name;
  Summary s;
  std::size_t lost = 0;
};

void print_row(const Row& r) {
  std::printf("  %-28s %9.1f %9.1f %9.1f %9.1f %8zu %5zu\n", r.name.c_str(), r.s.median, r.s.p99, r.s.max, r.s.min,
              r.s.samples, r.lost);
}

std::string json_row(const Row& r) {
  std::ostringstream s;
  s << "{\"name\": \"" << r.name << "\", \"median_us\": " << r.s.median << ", \"p99_us\": " << r.s.p99
    << ", \"max_us\": " << r.s.max << ", \"min_us\": " << r.s.min << ", \"samples\": " << r.s.samples
    << ", \"lost\": " << r.lost << "}";
  return s.str();
}

// --trace: where the round trip goes. The client's stamps (write start, write
// returned, its solution listener entered, sample taken, main thread woken) and,
// for the echo, the stamps its answer carries in U[0..3] and U[6] (its listener
// entered, sample taken, write start, its previous write's wall and CPU time;
// steady clock, the same in every process of the host). Medians / p90 in us.
void print_trace(const std::string& name, const std::vector<BenchClient::Trace>& ts, bool server_stamps) {
  using T = BenchClient::Trace;
  struct Stage {
    const char* what;
    bool server;
    double (*f)(const T&);
  };
  const Stage stages[] = {
      {"client write()", false, [](const T& t) { return t.written - t.t0; }},
      {"  its CPU time", false, [](const T& t) { return t.write_cpu; }},
      {"client write start -> echo listener", true, [](const T& t) { return t.stamps[0] - t.t0; }},
      {"echo take", true, [](const T& t) { return t.stamps[1] - t.stamps[0]; }},
      {"echo taken -> echo write start", true, [](const T& t) { return t.stamps[2] - t.stamps[1]; }},
      {"echo write() (the previous one)", true, [](const T& t) { return t.stamps[3]; }},
      {"  its CPU time", true, [](const T& t) { return t.stamps[6]; }},
      {"echo write start -> client listener", true, [](const T& t) { return t.cb_entry - t.stamps[2]; }},
      {"client write start -> client listener", false, [](const T& t) { return t.cb_entry - t.t0; }},
      {"client take", false, [](const T& t) { return t.cb_taken - t.cb_entry; }},
      {"client taken -> main thread woken", false, [](const T& t) { return t.woken - t.cb_taken; }},
      {"round trip", false, [](const T& t) { return t.woken - t.t0; }},
  };
  std::printf("  trace %s (%zu samples): median / p90 [us]\n", name.c_str(), ts.size());
  for (const Stage& st : stages) {
    if (st.server && !server_stamps) continue;
    std::vector<double> v;
    for (const auto& t : ts) v.push_back(st.f(t));
    if (v.empty()) continue;
    std::sort(v.begin(), v.end());
    std::printf("    %-40s %9.1f %9.1f\n", st.what, v[v.size() / 2], v[v.size() * 9 / 10]);
  }
}

// --trace: the service's own per-phase stamps of its inline-solved estimates
// (LIFTMPC_SERVICE_TRACE, service/src/hot_path_trace.hpp), written when it
// stops. Medians / p90 of each phase over all of them, and over those whose
// listener callback was not preempted (no involuntary context switch: its wall
// time is then its CPU time, whatever the machine's load).
void print_service_trace(const std::string& name, const std::string& path) {
  std::ifstream f(path);
  std::string line;
  std::getline(f, line);  // header
  std::vector<std::array<double, 11>> recs;
  while (std::getline(f, line)) {
    std::array<double, 11> r{};
    std::stringstream ss(line);
    std::string cell;
    for (std::size_t k = 0; k < r.size() && std::getline(ss, cell, ','); ++k) r[k] = std::atof(cell.c_str());
    recs.push_back(r);
  }
  std::remove(path.c_str());
  if (recs.empty()) {
    std::printf("  service trace %s: no records (%s)\n", name.c_str(), path.c_str());
    return;
  }
  struct Stage {
    const char* what;
    int from, to;  // phase indices; -1: a column (8 cpu, 9 invol, 10 writes)
  };
  const Stage stages[] = {
      {"listener entry -> sample taken", 0, 1},     {"from_msg (estimate)", 1, 2},
      {"lookup, checks, copy", 2, 3},               {"feedback()", 3, 4},
      {"to_msg (solution)", 4, 5},                  {"write() (all writers)", 5, 6},
      {"after the write (stats, worker wake)", 6, 7}, {"taken -> written", 1, 6},
      {"whole sample (entry -> returned)", 0, 7},     {"  its CPU time (getrusage)", -8, 0},
      {"  writes per estimate", -10, 0},
  };
  std::size_t clean = 0;
  for (const auto& r : recs) clean += r[9] == 0;
  std::printf("  service trace %s: %zu inline estimates, %zu not preempted; median / p90 [us] (all | not preempted)\n",
              name.c_str(), recs.size(), clean);
  for (const Stage& st : stages) {
    std::vector<double> all, np;
    for (const auto& r : recs) {
      const double v = st.from < 0 ? r[static_cast<std::size_t>(-st.from)] : r[static_cast<std::size_t>(st.to)] - r[static_cast<std::size_t>(st.from)];
      all.push_back(v);
      if (r[9] == 0) np.push_back(v);
    }
    auto q = [](std::vector<double>& v, double p) {
      if (v.empty()) return 0.0;
      std::sort(v.begin(), v.end());
      return v[std::min(v.size() - 1, static_cast<std::size_t>(p * static_cast<double>(v.size())))];
    };
    std::printf("    %-40s %8.1f %8.1f | %8.1f %8.1f\n", st.what, q(all, 0.5), q(all, 0.9), q(np, 0.5), q(np, 0.9));
  }
}

// ---------------------------------------------------------------- loss test
// --loss-test: what a lost sample costs, and what nackSupressionDuration changes
// about it. A writer of liftmpc/solution with the service's solution-writer QoS
// (the topic's defaults, heartbeat 250 ms, depth 128) on Fast DDS's test UDP transport,
// whose filter drops every (100 / --loss-percent)-th first send of a sample
// (resends are never dropped, so each loss is repaired by one resend); a reader
// on liftmpc_dds's loopback UDP; samples of the service's answer size every
// --period-us. For each setting: the write's CPU time (clock_gettime before and
// after, the same overhead in every row) and the delivery latency of the samples
// delivered at once and of the dropped ones (write -> reader listener).
struct LossCounter {
  std::atomic<bool> in_write{false};
  std::atomic<uint64_t> current{0};
  uint64_t every = 50, first_sends = 0;  // the writing thread's (the filter runs inside write(): synchronous)
  std::mutex m;
  std::vector<uint64_t> dropped;
  std::atomic<uint64_t> resends{0};
};

struct LossReader : fdds::DataReaderListener {
  liftmpc::msg::RtiSolution in;
  std::mutex m;
  std::vector<double> arrival;  // by sequence, steady us; 0 = not yet
  void on_data_available(fdds::DataReader* r) override {
    fdds::SampleInfo info;
    while (ldds::ok(r->take_next_sample(&in, &info))) {
      if (!info.valid_data) continue;
      const double t = now_us();
      std::lock_guard<std::mutex> l(m);
      if (in.sequence() < arrival.size() && arrival[in.sequence()] == 0) arrival[in.sequence()] = t;
    }
  }
};

int run_loss_test(int domain, double percent, int n, int period_us) {
  using eprosima::fastrtps::Duration_t;
  struct Setting {
    const char* name;
    Duration_t heartbeat, nack;
  };
  const Setting settings[] = {
      {"heartbeat 250 ms, nack suppression 0 (the service)", Duration_t(0, 250000000), Duration_t(0, 0)},
      {"heartbeat 250 ms, nack suppression 5 ms", Duration_t(0, 250000000), Duration_t(0, 5000000)},
      {"heartbeat 250 ms, nack suppression 20 ms", Duration_t(0, 250000000), Duration_t(0, 20000000)},
      {"heartbeat 3 s (Fast DDS), nack suppression 0", Duration_t(3, 0), Duration_t(0, 0)},
      {"heartbeat 3 s (Fast DDS), nack suppression 20 ms", Duration_t(3, 0), Duration_t(0, 20000000)},
  };
  {
    // Both participants live in this process: without this Fast DDS would hand
    // the samples over in memory, past the (lossy) transport.
    eprosima::fastrtps::LibrarySettingsAttributes ls;
    ls.intraprocess_delivery = eprosima::fastrtps::INTRAPROCESS_OFF;
    eprosima::fastrtps::xmlparser::XMLProfileManager::library_settings(ls);
  }
  std::printf("liftmpc-bench dds --loss-test: %d samples every %d us per setting, every %.0fth first send dropped "
              "(test UDP transport, loopback); machine: %s\n",
              n, period_us, std::max(1.0, std::round(100.0 / percent)), liftmpc::bench::machine_description().c_str());
  std::printf("  %-48s %9s %9s | %5s %9s %9s %9s | %9s %9s %6s | %5s\n", "setting", "write CPU", "p90", "drops",
              "repair p50", "p90", "max", "others p50", "p99", ">2ms", "never");
  int dom = domain;
  for (const Setting& st : settings) {
    LossCounter lc;
    lc.every = static_cast<uint64_t>(std::max(1.0, std::round(100.0 / percent)));
    fdds::DomainParticipantQos pq = fdds::PARTICIPANT_QOS_DEFAULT;
    pq.name("liftmpc-bench-lossy-writer");
    pq.transport().use_builtin_transports = false;
    auto td = std::make_shared<eprosima::fastdds::rtps::test_UDPv4TransportDescriptor>();
    td->drop_data_messages_filter_ = [&lc](eprosima::fastrtps::rtps::CDRMessage_t& msg) {
      if (msg.length < 2000) return false;  // discovery and other small messages: not ours
      if (!lc.in_write.load()) {
        ++lc.resends;
        return false;
      }
      if (++lc.first_sends % lc.every != 0) return false;
      std::lock_guard<std::mutex> l(lc.m);
      lc.dropped.push_back(lc.current.load());
      return true;
    };
    pq.transport().user_transports.push_back(td);
    auto& b = pq.wire_protocol().builtin;
    eprosima::fastrtps::rtps::Locator_t peer;
    peer.kind = LOCATOR_KIND_UDPv4;
    eprosima::fastrtps::rtps::IPLocator::setIPv4(peer, 127, 0, 0, 1);
    b.initialPeersList.push_back(peer);
    eprosima::fastrtps::rtps::Locator_t uc = peer;
    uc.port = 0;
    b.metatrafficUnicastLocatorList.push_back(uc);
    pq.wire_protocol().default_unicast_locator_list.push_back(uc);
    b.discovery_config.leaseDuration_announcementperiod = Duration_t(0, 250000000);
    auto* factory = fdds::DomainParticipantFactory::get_instance();
    fdds::DomainParticipant* dp = factory->create_participant(dom, pq);
    ldds::ParticipantOptions ro;
    ro.domain_id = dom;
    ro.transport = ldds::Transport::UDP;
    ro.name = "liftmpc-bench-loss-reader";
    auto rp = liftmpc::bench::bench_participant(ro, "loss test reader");
    ++dom;
    if (!dp || !rp) return 1;
    fdds::TypeSupport ts = ldds::make_safe_type(ldds::TopicId::SOLUTION);
    ts.register_type(dp);
    fdds::Topic* topic = dp->create_topic(ldds::topic_name(ldds::TopicId::SOLUTION), ts.get_type_name(),
                                          fdds::TOPIC_QOS_DEFAULT);
    fdds::Publisher* pub = dp->create_publisher(fdds::PUBLISHER_QOS_DEFAULT);
    fdds::DataWriterQos wq = ldds::default_writer_qos(ldds::TopicId::SOLUTION);
    wq.reliable_writer_qos().times.heartbeatPeriod = st.heartbeat;
    wq.reliable_writer_qos().times.nackSupressionDuration = st.nack;
    wq.publish_mode().kind = fdds::SYNCHRONOUS_PUBLISH_MODE;
    wq.history().depth = 128;  // the service's solution writers: 2 x --queue (64)
    wq.resource_limits().max_samples_per_instance = 128;
    fdds::DataWriter* w = topic && pub ? pub->create_datawriter(topic, wq) : nullptr;
    LossReader lr;
    lr.arrival.assign(static_cast<std::size_t>(n) + 1, 0.0);
    // KEEP_ALL (bounded): every repaired sample reaches the listener (a KEEP_LAST
    // reader replaces the samples held behind a hole beyond its depth, and then
    // drops the repaired one as older than those).
    fdds::DataReaderQos rq = rp->reader_qos(ldds::TopicId::SOLUTION);
    rq.history().kind = fdds::KEEP_ALL_HISTORY_QOS;
    rq.resource_limits().max_samples_per_instance = 4096;
    rq.resource_limits().max_instances = 4;
    rq.resource_limits().max_samples = 4 * 4096;
    fdds::DataReader* r = rp->subscriber()->create_datareader(rp->topic(ldds::TopicId::SOLUTION), rq, &lr);
    if (!w || !r || !liftmpc::bench::wait_matched({w}, {r}, 20s)) {
      std::fprintf(stderr, "loss test: the writer and the reader did not match\n");
      return 1;
    }
    std::this_thread::sleep_for(300ms);  // both sides matched
    liftmpc::msg::RtiSolution x;
    x.ocp_id("bench_robot");
    x.u0().assign(3, 0.5);
    x.U().assign(60, 0.25);
    x.X().assign(378, 0.125);
    x.service("loss-test-0000000");
    std::vector<double> sent(static_cast<std::size_t>(n) + 1, 0.0), cpu;
    for (int k = 1; k <= n; ++k) {
      x.sequence(static_cast<uint64_t>(k));
      const double t0 = now_us();
      lc.current = static_cast<uint64_t>(k);
      lc.in_write = true;
      const double c0 = cpu_us();
      w->write(&x);
      const double c1 = cpu_us();
      lc.in_write = false;
      sent[static_cast<std::size_t>(k)] = t0;
      cpu.push_back(c1 - c0);
      liftmpc::bench::sleep_until_us(t0 + period_us);
    }
    // Repairs: the next heartbeat (<= its period) plus Fast DDS's response delays.
    const double end = now_us() + 2.0 * (static_cast<double>(st.heartbeat.seconds) * 1e6 +
                                         static_cast<double>(st.heartbeat.nanosec) * 1e-3) + 1e6;
    std::vector<uint64_t> dropped;
    {
      std::lock_guard<std::mutex> l(lc.m);
      dropped = lc.dropped;
    }
    for (;;) {
      bool all = true;
      {
        std::lock_guard<std::mutex> l(lr.m);
        for (uint64_t sq : dropped) all = all && lr.arrival[sq] > 0;
      }
      if (all || now_us() > end) break;
      std::this_thread::sleep_for(20ms);
    }
    std::vector<double> repair, others;
    std::size_t never = 0;
    {
      std::lock_guard<std::mutex> l(lr.m);
      std::vector<bool> is_dropped(static_cast<std::size_t>(n) + 1, false);
      for (uint64_t sq : dropped) is_dropped[sq] = true;
      for (int k = 1; k <= n; ++k) {
        const double a = lr.arrival[static_cast<std::size_t>(k)];
        if (a == 0) {
          ++never;
          continue;
        }
        (is_dropped[static_cast<std::size_t>(k)] ? repair : others).push_back(a - sent[static_cast<std::size_t>(k)]);
      }
    }
    const Summary c = summarize(cpu), rp_s = summarize(repair), o = summarize(others);
    std::vector<double> cs = cpu;
    std::sort(cs.begin(), cs.end());
    std::size_t held = 0;  // delivered in order: the samples after a hole wait for its repair
    for (double v : others) held += v > 2000;
    std::printf("  %-48s %9.1f %9.1f | %5zu %9.1f %9.1f %9.1f | %9.1f %9.1f %6zu | %5zu\n", st.name, c.median,
                cs[cs.size() * 9 / 10], dropped.size(), rp_s.median * 1e-3,
                repair.empty() ? 0.0 : [&] { std::sort(repair.begin(), repair.end()); return repair[repair.size() * 9 / 10]; }() * 1e-3,
                rp_s.max * 1e-3, o.median, o.p99 * 1e-3, held, never);
    r->set_listener(nullptr);
    rp->subscriber()->delete_datareader(r);
    dp->delete_contained_entities();
    factory->delete_participant(dp);
  }
  std::printf("  (write CPU [us] of each write; repair: write -> reader listener of the dropped samples [ms]; "
              "others: of the samples not dropped, p50 [us], p99 [ms] and how many took > 2 ms (held behind a "
              "hole: delivered in order); never: not delivered within 2 heartbeats + 1 s)\n");
  return 0;
}

}  // namespace

int liftmpc_bench_dds(int argc, char** argv) {
  std::string json_path, service_path, transports = "shm,udp";
  int samples = 1000, period_us = 2000, domain = 210;
  bool echo_mode = false, trace = false, loss_test = false;
  double nack_ms = -1, loss_percent = 2, echo_work_us = 0;
  int loss_samples = 3000;
  std::string echo_transport = "shm";
  int echo_sizes[3] = {0, 0, 0};
  std::vector<std::string> echo_args;
  auto cli = liftmpc::bench::make_subcommand("dds", "RTI round trip through a real liftmpc-service vs a raw DDS echo");
  auto* json_opt = liftmpc::bench::add_json_option(cli, json_path);
  cli.add_option("--samples", samples, "round trips per transport")->capture_default_str()->check(CLI::Range(10, 100000000));
  cli.add_option("--period-us", period_us, "estimate period [us]")->capture_default_str()->check(CLI::Range(0, 10000000));
  cli.add_option("--service", service_path, "liftmpc-service binary; default: next to this one, else PATH");
  cli.add_option("--domain", domain, "first DDS domain id (uses D..D+3)")->capture_default_str();
  cli.add_option("--transport", transports, "transports, comma-separated (shm, udp)")->capture_default_str();
  cli.add_flag("--trace", trace,
               "print where the round trip goes (client and echo stamps; adds two clock_gettime system calls "
               "around each timed write, a few us on a VM)");
  cli.add_option("--nack-suppression-ms", nack_ms,
                 "nackSupressionDuration of the benchmark's own raw writers (the clients' estimate writers, the "
                 "echo's solution writer; the service keeps its own); default: Fast DDS's (0), as the service's");
  cli.add_flag("--loss-test", loss_test,
               "instead: the recovery time of lost samples (a writer on Fast DDS's test UDP transport dropping "
               "--loss-percent of its first sends, the service's solution-writer QoS, nack suppression 0 and 20 ms)");
  cli.add_option("--loss-percent", loss_percent, "--loss-test: first sends dropped [%]")->capture_default_str()->check(CLI::Range(0.1, 50.0));
  cli.add_option("--loss-samples", loss_samples, "--loss-test: samples per setting")->capture_default_str()->check(CLI::Range(100, 1000000));
  cli.add_option("--echo-work-us", echo_work_us,
                 "the echo spends this much CPU time on a worker thread after each answer (woken after the write, "
                 "nice +5, moved to the listener's CPU: the service's preparation); 0 = a plain echo")
      ->capture_default_str()
      ->check(CLI::Range(0.0, 100000.0));
  // Internal: the echo process (TRANSPORT NU NU_TOTAL NX_TOTAL TRACE NACK_SUPPRESSION_US WORK_US).
  cli.add_option("--echo-server", echo_args, "internal: run as the echo process")->expected(7)->group("");
  if (const int rc = liftmpc::bench::parse_subcommand(cli, argc, argv); rc >= 0) return rc;
  liftmpc::bench::finish_json_option(json_opt, json_path);
  if (!echo_args.empty()) {
    echo_mode = true;
    echo_transport = echo_args[0];
    for (int k = 0; k < 3; ++k) echo_sizes[k] = std::atoi(echo_args[k + 1].c_str());
  }
  if (domain < 0 || domain + 3 > 232) {
    std::fprintf(stderr, "--domain: %d..%d must lie in 0..232\n", domain, domain + 3);
    return 2;
  }
  if (echo_mode) {
    ldds::Transport t;
    if (!ldds::parse_transport(echo_transport, &t)) return 2;
    return run_echo_server(domain, t, echo_sizes[0], echo_sizes[1], echo_sizes[2], echo_args[4] == "1",
                           std::atof(echo_args[5].c_str()), std::atof(echo_args[6].c_str()));
  }
  if (loss_test) return run_loss_test(domain, loss_percent, loss_samples, period_us);

  // ---------------------------------------------------------------- in-process
  const liftmpc::OcpDefinition def = bench_ocp();
  std::string err;
  auto solver = liftmpc::OcpSolver::create(def, &err);
  if (!solver) {
    std::fprintf(stderr, "dds bench: %s\n", err.c_str());
    return 1;
  }
  const liftmpc::OcpDimensions dims = solver->dims();
  std::vector<Row> rows;
  {
    liftmpc::RtiSolution sol;
    std::vector<double> fb, prep;
    for (int k = 0; k < samples + 50; ++k) {
      const liftmpc::StateEstimate e = bench_estimate(k + 1);
      const double t0 = now_us();
      solver->feedback(e, sol);
      const double t1 = now_us();
      solver->prepare(true);
      const double t2 = now_us();
      if (k >= 50) {
        fb.push_back(t1 - t0);
        prep.push_back(t2 - t1);
      }
    }
    rows.push_back({"in-process feedback()", summarize(fb), 0});
    rows.push_back({"in-process prepare() (info)", summarize(prep), 0});
    // Paced like the DDS runs: prepare, then wait until the next period before
    // the feedback (as a control loop does; the caches cool down meanwhile).
    std::vector<double> fbp;
    const int paced = std::min(samples, 400);
    for (int k = 0; k < paced; ++k) {
      const liftmpc::StateEstimate e = bench_estimate(samples + 100 + k);
      const double t0 = now_us();
      solver->feedback(e, sol);
      const double t1 = now_us();
      solver->prepare(true);
      fbp.push_back(t1 - t0);
      liftmpc::bench::sleep_until_us(t0 + period_us);
    }
    rows.push_back({"in-process feedback(), paced", summarize(fbp), 0});
    // The same with prepare() on a second thread, as in the service (feedback in
    // the DDS listener, preparation on a worker), both pinned: on one CPU, and on
    // two CPUs (the feedback then reads what the preparation wrote from the other
    // core's cache; the service moves its worker to the listener's CPU for that).
    for (int other_cpu = 0; other_cpu < 2; ++other_cpu) {
      auto pin = [](int cpu) {
        cpu_set_t cs;
        CPU_ZERO(&cs);
        CPU_SET(cpu, &cs);
        return pthread_setaffinity_np(pthread_self(), sizeof cs, &cs) == 0;
      };
      if (std::thread::hardware_concurrency() < 2 && other_cpu) break;
      cpu_set_t all;
      pthread_getaffinity_np(pthread_self(), sizeof all, &all);
      std::mutex pm;
      std::condition_variable pcv;
      bool want = false, done = true, stop = false;
      std::thread worker([&] {
        (void)pin(other_cpu);
        std::unique_lock<std::mutex> l(pm);
        for (;;) {
          pcv.wait(l, [&] { return want || stop; });
          if (stop) return;
          want = false;
          l.unlock();
          solver->prepare(true);
          l.lock();
          done = true;
          pcv.notify_all();
        }
      });
      const bool pinned = pin(0);
      std::vector<double> fbt;
      for (int k = 0; k < paced; ++k) {
        const liftmpc::StateEstimate e = bench_estimate(samples + 600 + k);
        {
          std::unique_lock<std::mutex> l(pm);
          pcv.wait(l, [&] { return done; });
        }
        const double t0 = now_us();
        solver->feedback(e, sol);
        const double t1 = now_us();
        {
          std::lock_guard<std::mutex> l(pm);
          done = false;
          want = true;
        }
        pcv.notify_all();
        fbt.push_back(t1 - t0);
        liftmpc::bench::sleep_until_us(t0 + period_us);
      }
      {
        std::unique_lock<std::mutex> l(pm);
        pcv.wait(l, [&] { return done; });
        stop = true;
      }
      pcv.notify_all();
      worker.join();
      pthread_setaffinity_np(pthread_self(), sizeof all, &all);
      if (pinned)
        rows.push_back({other_cpu ? "paced, prepare on other CPU" : "paced, prepare on same CPU", summarize(fbt), 0});
    }
  }
  const int nU = dims.N * dims.nu, nX = (dims.N + 1) * dims.nx;

  const std::string service = liftmpc::bench::find_service(service_path);
  const std::string self = liftmpc::bench::self_exe();
  std::vector<std::string> tlist;
  {
    std::stringstream ss(transports);
    std::string t;
    while (std::getline(ss, t, ',')) tlist.push_back(t);
  }
  double overhead[2] = {0, 0};
  std::vector<std::string> overhead_names;
  std::vector<double> overhead_values, overhead_total;
  struct Inside {
    std::string transport;
    liftmpc::OcpDiagnostics d;
  };
  std::vector<Inside> inside;
  struct CpuRow {
    std::string transport;
    liftmpc::bench::ThreadCpu svc, client_s, echo, client_e;
    double n_s, n_e;
  };
  std::vector<CpuRow> cpu_rows;
  int dom = domain;
  for (const std::string& tname : tlist) {
    ldds::Transport t;
    if (!ldds::parse_transport(tname, &t) || t == ldds::Transport::CONFIGURED) {
      std::fprintf(stderr, "--transport: '%s' (expected shm, udp or both)\n", tname.c_str());
      return 2;
    }
    const int d_service = dom++, d_echo = dom++;
    liftmpc::support::ChildProcess svc, echo;
    // Both quiet (stderr to /dev/null); stopped with SIGTERM (SIGKILL after 5 s).
    // --trace: the service stamps its hot path into this file (print_service_trace).
    const std::string trace_file =
        trace ? "/tmp/liftmpc-bench-dds-trace-" + std::to_string(getpid()) + "-" + tname + ".csv" : "";
    if (trace) setenv("LIFTMPC_SERVICE_TRACE", trace_file.c_str(), 1);
    liftmpc::bench::start_child(svc, {service, "--domain", std::to_string(d_service), "--transport", tname,
                                      "--stats-period", "0"});
    if (trace) unsetenv("LIFTMPC_SERVICE_TRACE");
    liftmpc::bench::start_child(echo, {self, "dds", "--domain", std::to_string(d_echo), "--echo-server", tname,
                                       std::to_string(dims.nu), std::to_string(nU), std::to_string(nX),
                                       trace ? "1" : "0", std::to_string(nack_ms < 0 ? -1.0 : nack_ms * 1e3),
                                       std::to_string(echo_work_us)});
    BenchClient sc, ec;
    sc.trace = ec.trace = trace;
    const double nack_us = nack_ms < 0 ? -1.0 : nack_ms * 1e3;
    bool ok = sc.init(d_service, t, true, nack_us) && ec.init(d_echo, t, false, nack_us);
    if (ok) ok = sc.wait_matched(20s) && ec.wait_matched(20s);
    if (ok) {
      liftmpc::msg::OcpDefinition dm;
      ldds::to_msg(def, dm);
      sc.p->write(sc.def_w, &dm);
      std::unique_lock<std::mutex> l(sc.m);
      ok = sc.cv.wait_for(l, 30s, [&] { return sc.last_status_code >= 0; }) &&
           sc.last_status_code == static_cast<int>(liftmpc::OcpStatusCode::ACCEPTED);
    }
    if (!ok) {
      std::fprintf(stderr, "dds bench: the service (%s) or the echo did not come up on %s\n", service.c_str(),
                   tname.c_str());
      svc.stop(5s, SIGTERM);
      echo.stop(5s, SIGTERM);
      return 1;
    }
    std::vector<double> rs, re;
    std::size_t lost_s = 0, lost_e = 0;
    liftmpc::msg::StateEstimate em;
    uint64_t seq_s = 0, seq_e = 0;
    const int warmup = 50, block = 100;
    std::vector<BenchClient::Trace> ts, te;
    auto run = [&](BenchClient& c, uint64_t& seq, std::vector<double>* out, std::size_t* lost, int n,
                   std::vector<BenchClient::Trace>* traces = nullptr) {
      for (int k = 0; k < n; ++k) {
        ldds::to_msg(bench_estimate(++seq), em);
        const double t0 = now_us();
        BenchClient::Trace tr;
        const double rt = c.round_trip(em, &tr);
        if (out) {
          if (rt < 0) ++*lost;
          else out->push_back(rt);
          if (rt >= 0 && traces) traces->push_back(tr);
        }
        liftmpc::bench::sleep_until_us(t0 + period_us);
      }
    };
    run(sc, seq_s, nullptr, nullptr, warmup);
    run(ec, seq_e, nullptr, nullptr, warmup);
    // Equal terms: the echo's answer has the service's sizes (u0, U, X, the name;
    // both have no message); the estimate is the same sample for both.
    if (sc.last_u_size != static_cast<std::size_t>(nU) || sc.last_x_size != static_cast<std::size_t>(nX) ||
        ec.last_u_size != sc.last_u_size || ec.last_x_size != sc.last_x_size || sc.last_solve_status != 0 ||
        sc.last_message_size != ec.last_message_size || sc.last_service_size > ec.last_service_size + 8 ||
        ec.last_service_size > sc.last_service_size + 8) {
      std::fprintf(stderr,
                   "dds bench: unexpected answer sizes/status (service U %zu X %zu name %zu message %zu status %d, "
                   "echo U %zu X %zu name %zu message %zu)\n",
                   sc.last_u_size, sc.last_x_size, sc.last_service_size, sc.last_message_size, sc.last_solve_status,
                   ec.last_u_size, ec.last_x_size, ec.last_service_size, ec.last_message_size);
    }
    // CPU per round trip of every thread of the three processes, counted over
    // the measured blocks only (the kernel's accounting, no clock reads).
    liftmpc::bench::ThreadCpu cpu_svc(svc.pid()), cpu_echo(echo.pid()), cpu_cs(getpid()), cpu_ce(getpid());
    for (int done = 0; done < samples; done += block) {
      const int n = std::min(block, samples - done);
      cpu_svc.take(false);
      cpu_cs.take(false);
      run(sc, seq_s, &rs, &lost_s, n, &ts);
      cpu_svc.take(true);
      cpu_cs.take(true);
      cpu_echo.take(false);
      cpu_ce.take(false);
      run(ec, seq_e, &re, &lost_e, n, &te);
      cpu_echo.take(true);
      cpu_ce.take(true);
    }
    if (trace) {
      print_trace("liftmpc-service (" + tname + ")", ts, false);
      print_trace("raw DDS echo (" + tname + ")", te, true);
    }
    {
      // The service's own view (liftmpc/diagnostics, last 1024 samples): the
      // feedback and "estimate taken -> solution written" medians.
      std::unique_lock<std::mutex> l(sc.m);
      const uint64_t before = sc.diag.samples;
      sc.cv.wait_for(l, 3s, [&] { return sc.diag.samples > before; });
      inside.push_back({tname, sc.diag});
    }
    svc.stop(5s, SIGTERM);
    echo.stop(5s, SIGTERM);
    if (trace) print_service_trace("liftmpc-service (" + tname + ")", trace_file);
    cpu_rows.push_back({tname, cpu_svc, cpu_cs, cpu_echo, cpu_ce, static_cast<double>(rs.size() + lost_s),
                        static_cast<double>(re.size() + lost_e)});
    const Row a{"liftmpc-service (" + tname + ")", summarize(rs), lost_s};
    const Row b{(echo_work_us > 0 ? "echo+work (" : "raw DDS echo (") + tname + ")", summarize(re), lost_e};
    rows.push_back(a);
    rows.push_back(b);
    overhead_names.push_back(tname);
    overhead_total.push_back(a.s.median - b.s.median);
    overhead_values.push_back(a.s.median - b.s.median - rows[2].s.median);  // rows[2]: paced feedback
  }
  (void)overhead;

  std::printf("liftmpc-bench dds: delta robot (exact lifted, S=4, Ns=1, N=%d, nx=%d, nu=%d), %d samples every %d us\n",
              dims.N, dims.nx, dims.nu, samples, period_us);
  std::printf("machine: %s\n", liftmpc::bench::machine_description().c_str());
  std::printf("solution sample: u0 %d + U %d + X %d doubles; estimate: x0 %d doubles\n", dims.nu, nU, nX, dims.nx);
  if (echo_work_us > 0) std::printf("echo+work: the echo spends %.0f us of CPU on a worker after each answer\n", echo_work_us);
  if (nack_ms >= 0) std::printf("benchmark writers (clients, echo): nack suppression %.1f ms\n", nack_ms);
  std::printf("\n");
  std::printf("  %-28s %9s %9s %9s %9s %8s %5s\n", "round trip [us]", "median", "p99", "max", "min", "samples", "lost");
  for (const Row& r : rows) print_row(r);
  std::printf("\n");
  for (std::size_t i = 0; i < overhead_names.size(); ++i) {
    std::printf("  %s: service - echo = %.1f us at the median; minus the paced in-process feedback = %.1f us\n",
                overhead_names[i].c_str(), overhead_total[i], overhead_values[i]);
  }
  for (const Inside& in : inside) {
    std::printf("  %s, inside the service (its diagnostics): feedback p50 %.1f / p99 %.1f us, estimate taken -> "
                "solution written p50 %.1f / p99 %.1f us (%llu samples)\n",
                in.transport.c_str(), in.d.feedback_p50_us, in.d.feedback_p99_us, in.d.roundtrip_p50_us,
                in.d.roundtrip_p99_us, static_cast<unsigned long long>(in.d.samples));
  }
  // CPU per round trip (the kernel's per-thread accounting over the measured
  // blocks, periodic work between the samples included): what the service and
  // its client spend against what the echo and its client spend.
  for (const CpuRow& c : cpu_rows) {
    std::printf("\n  %s: CPU per round trip [us] (voluntary / involuntary context switches per round trip)\n",
                c.transport.c_str());
    auto show = [](const char* what, const liftmpc::bench::ThreadCpu& t, double n) {
      std::printf("    %-22s %8.1f us\n", what, t.total_cpu_us() / n);
      for (const auto& th : t.per(n))
        std::printf("      %-32s %8.1f us  %5.2f / %5.2f\n", th.name.c_str(), th.cpu_us, th.voluntary, th.involuntary);
    };
    show("liftmpc-service", c.svc, c.n_s);
    show("its client (bench)", c.client_s, c.n_s);
    show("raw DDS echo", c.echo, c.n_e);
    show("its client (bench)", c.client_e, c.n_e);
    std::printf("    service - echo: %.1f us CPU per round trip (server side), %.1f us (client side)\n",
                c.svc.total_cpu_us() / c.n_s - c.echo.total_cpu_us() / c.n_e,
                c.client_s.total_cpu_us() / c.n_s - c.client_e.total_cpu_us() / c.n_e);
  }
  if (!json_path.empty()) {
    std::ostringstream js;
    js << "{\n  \"benchmark\": \"dds\",\n  \"machine\": \"" << liftmpc::bench::machine_description()
       << "\",\n  \"samples\": " << samples << ",\n  \"period_us\": " << period_us << ",\n  \"ocp\": {\"model\": \"delta_robot\", \"scheme\": \"exact\", \"stages\": 4, \"N\": "
       << dims.N << ", \"nx\": " << dims.nx << ", \"nu\": " << dims.nu << "},\n  \"rows\": [\n";
    for (std::size_t i = 0; i < rows.size(); ++i) js << "    " << json_row(rows[i]) << (i + 1 < rows.size() ? ",\n" : "\n");
    js << "  ],\n  \"overhead\": [\n";
    for (std::size_t i = 0; i < overhead_names.size(); ++i) {
      js << "    {\"transport\": \"" << overhead_names[i] << "\", \"service_minus_echo_median_us\": " << overhead_total[i]
         << ", \"service_minus_echo_minus_paced_feedback_median_us\": " << overhead_values[i] << "}"
         << (i + 1 < overhead_names.size() ? ",\n" : "\n");
    }
    js << "  ],\n  \"cpu_per_round_trip\": [\n";
    for (std::size_t i = 0; i < cpu_rows.size(); ++i) {
      const CpuRow& c = cpu_rows[i];
      js << "    {\"transport\": \"" << c.transport << "\", \"service_us\": " << c.svc.total_cpu_us() / c.n_s
         << ", \"service_client_us\": " << c.client_s.total_cpu_us() / c.n_s
         << ", \"echo_us\": " << c.echo.total_cpu_us() / c.n_e
         << ", \"echo_client_us\": " << c.client_e.total_cpu_us() / c.n_e << "}"
         << (i + 1 < cpu_rows.size() ? ",\n" : "\n");
    }
    js << "  ],\n  \"inside_service\": [\n";
    for (std::size_t i = 0; i < inside.size(); ++i) {
      const auto& d = inside[i].d;
      js << "    {\"transport\": \"" << inside[i].transport << "\", \"feedback_p50_us\": " << d.feedback_p50_us
         << ", \"feedback_p99_us\": " << d.feedback_p99_us << ", \"taken_to_written_p50_us\": " << d.roundtrip_p50_us
         << ", \"taken_to_written_p99_us\": " << d.roundtrip_p99_us << "}" << (i + 1 < inside.size() ? ",\n" : "\n");
    }
    js << "  ]\n}\n";
    if (json_path == "-") {
      std::printf("%s", js.str().c_str());
    } else {
      std::ofstream(json_path) << js.str();
      std::printf("\nwrote %s\n", json_path.c_str());
    }
  }
  return 0;
}

#else  // the DDS libraries or the solver are not built

#include <cstdio>
int liftmpc_bench_dds(int, char**) {
  std::fprintf(stderr, "liftmpc-bench dds: built without liftmpc_dds / liftmpc_solver\n");
  return 1;
}

#endif
