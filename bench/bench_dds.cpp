// liftmpc-bench dds [--json [FILE|-]] [--samples N] [--period-us P] [--service PATH] [--trace]
//                   [--domain D] [--transport shm|udp|both-separately]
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
#if __has_include("liftmpc/dds/participant.hpp") && __has_include("liftmpc/ocp_solver.hpp") && \
    __has_include("liftmpc/problems.hpp")

#include <pthread.h>
#include <sched.h>
#include <signal.h>
#include <time.h>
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

#include "cli.hpp"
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

// ---------------------------------------------------------------- echo server
struct EchoServer : fdds::DataReaderListener {
  ldds::Participant* p = nullptr;
  fdds::DataWriter* w = nullptr;
  liftmpc::msg::StateEstimate in;
  liftmpc::msg::RtiSolution out;
  bool trace = false;  // also the CPU time of each write (a clock_gettime system call before and after)
  double last_write_us = 0, last_write_cpu_us = 0;  // the previous write's duration, CPU time (slots 3, 6)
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
    }
  }
};

int run_echo_server(int domain, ldds::Transport t, int nu, int nU, int nX, bool trace) {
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
  echo.out.u0().assign(nu, 0.5);
  echo.out.U().assign(nU, 0.25);
  echo.out.X().assign(nX, 0.125);
  echo.w = p->create_writer(ldds::TopicId::SOLUTION);
  fdds::DataReader* r = p->create_reader(ldds::TopicId::ESTIMATE, &echo);
  if (!echo.w || !r) return 2;
  int sig = 0;
  sigwait(&set, &sig);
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
  // Trace (--trace): the answer's first 8 U values (the echo's / an instrumented
  // service's stamps), when this listener was entered and took it.
  std::array<double, 8> last_stamps{};
  double cb_entry_us = 0, cb_taken_us = 0, write_cpu_us = 0;
  bool trace = false;  // the CPU time of each estimate write (two clock_gettime system calls)

  bool init(int domain, ldds::Transport t, bool with_definition) {
    ldds::ParticipantOptions o;
    o.domain_id = domain;
    o.transport = t;
    o.name = "liftmpc-bench-client";
    p = liftmpc::bench::bench_participant(o, "bench client");
    if (!p) return false;
    est_w = p->create_writer(ldds::TopicId::ESTIMATE);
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

}  // namespace

int liftmpc_bench_dds(int argc, char** argv) {
  std::string json_path, service_path, transports = "shm,udp";
  int samples = 1000, period_us = 2000, domain = 210;
  bool echo_mode = false, trace = false;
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
  // Internal: the echo process (TRANSPORT NU NU_TOTAL NX_TOTAL TRACE).
  cli.add_option("--echo-server", echo_args, "internal: run as the echo process")->expected(5)->group("");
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
    return run_echo_server(domain, t, echo_sizes[0], echo_sizes[1], echo_sizes[2], echo_args[4] == "1");
  }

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
    liftmpc::bench::start_child(svc, {service, "--domain", std::to_string(d_service), "--transport", tname,
                                      "--stats-period", "0"});
    liftmpc::bench::start_child(echo, {self, "dds", "--domain", std::to_string(d_echo), "--echo-server", tname,
                                       std::to_string(dims.nu), std::to_string(nU), std::to_string(nX),
                                       trace ? "1" : "0"});
    BenchClient sc, ec;
    sc.trace = ec.trace = trace;
    bool ok = sc.init(d_service, t, true) && ec.init(d_echo, t, false);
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
    if (sc.last_u_size != static_cast<std::size_t>(nU) || sc.last_x_size != static_cast<std::size_t>(nX) ||
        ec.last_u_size != sc.last_u_size || ec.last_x_size != sc.last_x_size || sc.last_solve_status != 0) {
      std::fprintf(stderr, "dds bench: unexpected answer sizes/status (service U %zu X %zu status %d, echo U %zu X %zu)\n",
                   sc.last_u_size, sc.last_x_size, sc.last_solve_status, ec.last_u_size, ec.last_x_size);
    }
    for (int done = 0; done < samples; done += block) {
      const int n = std::min(block, samples - done);
      run(sc, seq_s, &rs, &lost_s, n, &ts);
      run(ec, seq_e, &re, &lost_e, n, &te);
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
    const Row a{"liftmpc-service (" + tname + ")", summarize(rs), lost_s};
    const Row b{"raw DDS echo (" + tname + ")", summarize(re), lost_e};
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
  std::printf("solution sample: u0 %d + U %d + X %d doubles; estimate: x0 %d doubles\n\n", dims.nu, nU, nX, dims.nx);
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
