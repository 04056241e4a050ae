// requires: liftmpc_dds liftmpc_solver liftmpc-service
// liftmpc-bench load [--models pendulum,delta_robot] [--ocps 1,5,10,20,40] [--seconds T]
//                    [--rate HZ] [--threads N] [--service PATH] [--domain D] [--json [FILE|-]]
//
// Load test of a real liftmpc-service process: K OCPs of one model, each fed
// estimates at --rate Hz (default 50, staggered over the period) for T
// seconds by one raw-DDS client process (this one). Per configuration: sent,
// answered (SUCCESS / NOT_READY / other), lost (sent but never answered within
// 6 s after the end: must be 0; the service answers within ~1.1 x its 2 s
// --max-wait-ms), answers twice (must be 0), median / p99
// round-trip latency of the SUCCESS answers, and the service's CPU use
// (utime + stime from /proc over the run, in cores). The service is started
// fresh for every configuration. "Saturated" marks rows where the service
// could not keep up (NOT_READY answers or p99 above the period).
// Loopback only (shared memory + UDPv4 on 127.0.0.1).
#include <signal.h>
#include <unistd.h>

#include <array>
#include <atomic>
#include <chrono>
#include <cmath>
#include <condition_variable>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <map>
#include <mutex>
#include <sstream>
#include <string>
#include <thread>
#include <unordered_map>
#include <vector>

#include "cli.hpp"
#include "launch.hpp"
#include "load_client.hpp"
#include "machine.hpp"

namespace {

using namespace std::chrono_literals;

using liftmpc::bench::load::LoadClient;
using liftmpc::bench::load::ModelCase;
using liftmpc::bench::load::Row;

Row run_one(const ModelCase& mc, int K, double rate, double seconds, int threads, const std::string& service,
            int domain) {
  Row row;
  row.model = mc.name;
  row.ocps = K;
  row.rate = rate;
  row.seconds = seconds;
  std::vector<std::string> args = {service, "--domain", std::to_string(domain), "--stats-period", "0", "--depth",
                                   "32"};
  if (threads > 0) {
    args.push_back("--threads");
    args.push_back(std::to_string(threads));
  }
  liftmpc::support::ChildProcess svc;  // quiet; stopped with SIGTERM (SIGKILL after 5 s)
  liftmpc::bench::start_child(svc, args);
  const pid_t pid = svc.pid();
  LoadClient c;
  // The client's estimate writer keeps kBacklog unacknowledged estimates per OCP
  // (5 s at 50 Hz) before it replaces the oldest (then lost): docs/dds.md,
  // "Overload". KEEP_ALL (refuse instead) was tried: a Fast DDS 2.9 deadlock in
  // StatefulWriter::matched_reader_remove hung this client once when the
  // service stopped.
  constexpr int kBacklog = 256;
  // A lost estimate (a starved service's full shared-memory port) is repaired
  // at the writer's next heartbeat; meanwhile every later estimate waits
  // (in-order delivery per writer). Fast DDS's 3 s default: seconds of stall.
  constexpr double kHeartbeatMs = 50;
  if (!c.init(domain, kBacklog, "liftmpc-bench-load", kHeartbeatMs) || !c.wait_matched(20s)) {
    row.error = "service not matched";
    svc.stop(5s, SIGTERM);
    return row;
  }
  std::this_thread::sleep_for(300ms);  // let the service's readers match us too
  std::vector<std::string> ids;
  for (int k = 0; k < K; ++k) ids.push_back(mc.name + "_" + std::to_string(k));
  if (std::string err = liftmpc::bench::load::define_all(c, mc, ids); !err.empty()) {
    row.error = err;
    svc.stop(5s, SIGTERM);
    return row;
  }
  // The service answers NOT_READY within about 1.1 x --max-wait-ms (2 s).
  row = liftmpc::bench::load::drive(c, mc, ids, rate, seconds, {pid}, 6s);
  // This client leaves first: its writers then never drop a stopped service's
  // readers (where the deadlock above was).
  c.p.reset();
  svc.stop(5s, SIGTERM);
  return row;
}

std::vector<std::string> split(const std::string& s) {
  std::vector<std::string> out;
  std::stringstream in(s);
  std::string t;
  while (std::getline(in, t, ','))
    if (!t.empty()) out.push_back(t);
  return out;
}

}  // namespace

int liftmpc_bench_load(int argc, char** argv) {
  std::string models = "pendulum,delta_robot", ocps = "1,5,10,20,40", service, json_path;
  double seconds = 5, rate = 50;
  int threads = 0, domain = 215;
  auto cli = liftmpc::bench::make_subcommand("load", "Load test of a real liftmpc-service: K OCPs fed at a rate");
  cli.add_option("--models", models, "models, comma-separated (pendulum, delta_robot)")->capture_default_str();
  cli.add_option("--ocps", ocps, "OCP counts K, comma-separated: one configuration each")->capture_default_str();
  cli.add_option("--seconds", seconds, "seconds of estimates per configuration")->capture_default_str();
  cli.add_option("--rate", rate, "estimates per second per OCP [Hz]")->capture_default_str();
  cli.add_option("--threads", threads, "the service's --threads (0: its default)")->capture_default_str();
  cli.add_option("--service", service, "liftmpc-service binary; default: the build tree's, else next to this one, else PATH");
  cli.add_option("--domain", domain, "DDS domain id")->capture_default_str();
  auto* json_opt = liftmpc::bench::add_json_option(cli, json_path);
  if (const int rc = liftmpc::bench::parse_subcommand(cli, argc, argv); rc >= 0) return rc;
  liftmpc::bench::finish_json_option(json_opt, json_path);
  if (seconds <= 0 || rate <= 0 || domain < 0 || domain > 232) {
    std::fprintf(stderr, "load: bad --seconds/--rate/--domain\n");
    return 2;
  }
  service = liftmpc::bench::find_service(service);
  std::printf("liftmpc-bench load: %s; service %s; %.0f Hz per OCP for %.1f s; loopback (shm + udp)\n",
              liftmpc::bench::machine_description().c_str(), service.c_str(), rate, seconds);
  std::printf("%-12s %5s %7s %7s %9s %6s %5s %5s %10s %10s %6s %s\n", "model", "K", "sent", "solved", "not_ready",
              "other", "lost", "twice", "median_us", "p99_us", "cpu", "");
  std::vector<Row> rows;
  for (const std::string& mname : split(models)) {
    ModelCase mc;
    if (mname == "pendulum") mc = liftmpc::bench::load::pendulum_case();
    else if (mname == "delta_robot") mc = liftmpc::bench::load::robot_case();
    else {
      std::fprintf(stderr, "load: unknown model '%s' (pendulum, delta_robot)\n", mname.c_str());
      return 2;
    }
    for (const std::string& ks : split(ocps)) {
      const int K = std::max(1, std::atoi(ks.c_str()));
      Row r = run_one(mc, K, rate, seconds, threads, service, domain);
      if (!r.error.empty()) {
        std::printf("%-12s %5d  error: %s\n", r.model.c_str(), K, r.error.c_str());
      } else {
        std::printf("%-12s %5d %7llu %7llu %9llu %6llu %5llu %5llu %10.0f %10.0f %5.2f %s\n", r.model.c_str(), K,
                    static_cast<unsigned long long>(r.sent), static_cast<unsigned long long>(r.ok),
                    static_cast<unsigned long long>(r.not_ready), static_cast<unsigned long long>(r.other),
                    static_cast<unsigned long long>(r.lost), static_cast<unsigned long long>(r.twice), r.lat.median,
                    r.lat.p99, r.cpu_cores, r.saturated ? "saturated" : "");
      }
      std::fflush(stdout);
      rows.push_back(r);
    }
  }
  if (!json_path.empty()) {
    std::ostringstream j;
    j << "{\"benchmark\":\"load\",\"rate_hz\":" << rate << ",\"seconds\":" << seconds << ",\"rows\":[";
    for (std::size_t i = 0; i < rows.size(); ++i) {
      const Row& r = rows[i];
      j << (i ? "," : "") << "{\"model\":\"" << r.model << "\",\"ocps\":" << r.ocps << ",\"sent\":" << r.sent
        << ",\"solved\":" << r.ok << ",\"not_ready\":" << r.not_ready << ",\"other\":" << r.other
        << ",\"lost\":" << r.lost << ",\"twice\":" << r.twice << ",\"median_us\":" << r.lat.median
        << ",\"p99_us\":" << r.lat.p99 << ",\"cpu_cores\":" << r.cpu_cores
        << ",\"saturated\":" << (r.saturated ? "true" : "false") << ",\"error\":\"" << r.error << "\"}";
    }
    j << "]}\n";
    if (json_path == "-") {
      std::fputs(j.str().c_str(), stdout);
    } else {
      std::ofstream f(json_path);
      f << j.str();
    }
  }
  bool bad = false;
  for (const Row& r : rows) bad = bad || r.lost > 0 || r.twice > 0 || !r.error.empty();
  return bad ? 1 : 0;
}
