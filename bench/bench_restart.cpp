// requires: liftmpc_client liftmpc-service
// liftmpc-bench restart: how long after a liftmpc-service restart (SIGKILL,
// then a new process) a running client gets its first solution again.
//
// Per repetition: a service runs, a liftmpc::client defined a delta robot and
// solves; the service is SIGKILLed; a new service process starts (t = 0). The
// client keeps calling solve() (short timeouts) until one is answered SUCCESS.
// Phases (times since the exec of the new service, from the client's clock;
// the service's log is polled every 2 ms for its lines):
//   ready     the new service logged "ready" (participant and endpoints up)
//   accepted  it logged "accepted ocp" (the definition came from the client's
//             TRANSIENT_LOCAL writer and was set up)
//   answer    the client's first answer of any status
//   solution  the client's first SUCCESS
// Loopback only (--transport, default udp). Median, p99 (= max for few
// repetitions) and max over --reps.
#include <signal.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "liftmpc/client.hpp"
#include "liftmpc/problems.hpp"
#include "cli.hpp"
#include "launch.hpp"
#include "machine.hpp"

namespace {

using clk = std::chrono::steady_clock;
using namespace std::chrono_literals;
namespace lc = liftmpc::client;

// The service with stdout and stderr to `log` (truncated), the shared launcher.
void start_service(liftmpc::support::ChildProcess& svc, const std::string& bin, int domain,
                   const std::string& transport, const std::string& log) {
  liftmpc::bench::start_child(svc, {bin, "--domain", std::to_string(domain), "--transport", transport,
                                    "--stats-period", "0"}, log);
}

std::string slurp(const std::string& path) {
  std::ifstream f(path);
  std::stringstream s;
  s << f.rdbuf();
  return s.str();
}

struct Stats {
  std::vector<double> v;
  void add(double x) { v.push_back(x); }
  std::string str() {
    if (v.empty()) return "-";
    std::sort(v.begin(), v.end());
    const double med = v[v.size() / 2];
    const double p99 = v[std::min(v.size() - 1, static_cast<std::size_t>(0.99 * static_cast<double>(v.size())))];
    char b[96];
    std::snprintf(b, sizeof b, "%7.0f %7.0f %7.0f", med, p99, v.back());
    return b;
  }
};

double ms_since(clk::time_point t0) { return std::chrono::duration<double, std::milli>(clk::now() - t0).count(); }

}  // namespace

int liftmpc_bench_restart(int argc, char** argv) {
  int reps = 5, domain = 29;
  std::string transport = "udp", bin, dir = "/tmp";
  int pause_ms = 300;
  auto cli = liftmpc::bench::make_subcommand("restart", "First solution after SIGKILL + a new liftmpc-service");
  cli.add_option("--reps", reps, "restarts")->capture_default_str()->check(CLI::Range(1, 100000));
  cli.add_option("--domain", domain, "DDS domain id")->capture_default_str()->check(CLI::Range(0, 232));
  cli.add_option("--transport", transport, "udp, shm or both")->capture_default_str()->check(CLI::IsMember({"udp", "shm", "both"}));
  cli.add_option("--pause-ms", pause_ms, "pause between the SIGKILL and the new service [ms]")->capture_default_str();
  cli.add_option("--service", bin, "liftmpc-service binary; default: the build tree's, else next to this one, else PATH");
  cli.add_option("--dir", dir, "directory of the service logs")->capture_default_str();
  if (const int rc = liftmpc::bench::parse_subcommand(cli, argc, argv); rc >= 0) return rc;
  bin = liftmpc::bench::find_service(bin);
  std::fflush(stdout);
  std::printf("# liftmpc-bench restart: first solution after SIGKILL + a new liftmpc-service (%s, domain %d, %s)\n",
              bin.c_str(), domain, transport.c_str());
  std::printf("# %s, load average %s", liftmpc::bench::machine_description().c_str(),
              slurp("/proc/loadavg").c_str());
  std::fflush(stdout);  // not again by the forked children

  lc::ClientOptions co;
  co.transport = transport == "shm" ? lc::Transport::SHM : transport == "both" ? lc::Transport::BOTH : lc::Transport::UDP;
  const std::string log1 = dir + "/liftmpc-bench-restart-" + std::to_string(getpid()) + "-a.log";
  const std::string log2 = dir + "/liftmpc-bench-restart-" + std::to_string(getpid()) + "-b.log";
  liftmpc::support::ChildProcess svc;  // stopped with SIGINT (SIGKILL after 5 s)
  start_service(svc, bin, domain, transport, log1);
  lc::Client c(domain, co);
  auto def = liftmpc::problems::delta_robot(liftmpc::IntegratorScheme::SINGLE_NEWTON, 4, 1);
  def.id = "robot";
  try {
    const auto st = c.define(def, 30s);
    if (st.code != liftmpc::OcpStatusCode::ACCEPTED) {
      std::fprintf(stderr, "define: %s\n", st.message.c_str());
      svc.stop(5s, SIGINT);
      return 1;
    }
  } catch (const std::exception& ex) {
    std::fprintf(stderr, "define: %s\n", ex.what());
    svc.stop(5s, SIGINT);
    return 1;
  }
  liftmpc::StateEstimate est;
  est.ocp_id = def.id;
  est.x0 = liftmpc::problems::delta_robot_equilibrium_state();
  uint64_t seq = 0;
  auto solve_once = [&](std::chrono::milliseconds timeout, liftmpc::SolveStatus* status) {
    est.sequence = ++seq;
    try {
      *status = c.solve(est, timeout).status;
      return true;
    } catch (const lc::TimeoutError&) {
      return false;
    }
  };
  liftmpc::SolveStatus s{};
  if (!solve_once(10s, &s) || s != liftmpc::SolveStatus::SUCCESS) {
    std::fprintf(stderr, "the first service did not solve\n");
    svc.stop(5s, SIGINT);
    return 1;
  }

  Stats ready, accepted, answer, solution;
  int failed = 0;
  for (int r = 0; r < reps; ++r) {
    svc.kill();
    std::this_thread::sleep_for(std::chrono::milliseconds(pause_ms));
    const std::string& log = (r % 2 == 0) ? log2 : log1;
    std::remove(log.c_str());  // the watcher must not see an older run's lines
    const auto t0 = clk::now();
    start_service(svc, bin, domain, transport, log);
    double t_ready = -1, t_acc = -1, t_ans = -1, t_sol = -1;
    std::atomic<bool> done{false};
    std::thread watcher([&] {
      while (!done.load()) {
        const std::string t = slurp(log);
        if (t_ready < 0 && t.find("ready") != std::string::npos) t_ready = ms_since(t0);
        if (t_acc < 0 && t.find("accepted ocp") != std::string::npos) t_acc = ms_since(t0);
        if (t_ready >= 0 && t_acc >= 0) break;
        std::this_thread::sleep_for(2ms);
      }
    });
    while (ms_since(t0) < 30000) {
      liftmpc::SolveStatus st{};
      if (solve_once(50ms, &st)) {
        if (t_ans < 0) t_ans = ms_since(t0);
        if (st == liftmpc::SolveStatus::SUCCESS) {
          t_sol = ms_since(t0);
          break;
        }
        std::this_thread::sleep_for(5ms);  // NOT_READY / UNKNOWN_OCP: the set-up is on its way
      }
    }
    std::this_thread::sleep_for(50ms);
    done = true;
    watcher.join();
    std::printf("rep %d: ready %.0f ms, accepted %.0f ms, first answer %.0f ms, first solution %.0f ms\n", r + 1,
                t_ready, t_acc, t_ans, t_sol);
    std::fflush(stdout);
    if (t_sol < 0) {
      ++failed;
      continue;
    }
    ready.add(t_ready);
    accepted.add(t_acc);
    answer.add(t_ans);
    solution.add(t_sol);
  }
  svc.stop(5s, SIGINT);
  std::printf("\n%-16s %7s %7s %7s   (ms since the new service's exec, %d repetitions, %d without a solution in 30 s)\n",
              "phase", "median", "p99", "max", reps, failed);
  std::printf("%-16s %s\n", "ready", ready.str().c_str());
  std::printf("%-16s %s\n", "accepted", accepted.str().c_str());
  std::printf("%-16s %s\n", "first answer", answer.str().c_str());
  std::printf("%-16s %s\n", "first solution", solution.str().c_str());
  std::remove(log1.c_str());
  std::remove(log2.c_str());
  return failed == 0 ? 0 : 1;
}
