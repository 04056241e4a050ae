// requires: liftmpc_client liftmpc_dds liftmpc_solver liftmpc-service
// liftmpc-bench group [--services 1,2,3] [--ocps 10,20,30,40] [--seconds T] [--rate HZ]
//                     [--kills N] [--pin|--no-pin] [--threads N] [--group-lease-ms L]
//                     [--service PATH] [--domain D] [--dir DIR] [--json [FILE|-]]
//
// Several liftmpc-service processes as one group (docs/scale-out.md, issue #13):
//
// 1. Capacity. For each service count S of --services and each OCP count K of
//    --ocps: S fresh service processes (named, one group; each pinned with
//    taskset to its share of the cores: S <= cores gives each service
//    cores/S cores, more services share cores round robin; --no-pin: none),
//    the group view awaited in every service's log, then K delta robots
//    (exact lifted collocation S = 4) defined and fed at --rate Hz for
//    --seconds by the raw-DDS load client of `liftmpc-bench load`
//    (bench/load_client.hpp). Per configuration: sent, SUCCESS, NOT_READY,
//    other, lost (never answered), twice (answered by two services: both
//    took themselves for the primary), median / p99 round trip of the
//    SUCCESS answers, the services' CPU (cores, summed), the group views the
//    services logged during the run (a change: a member's lease lapsed, e.g.
//    starved), the answers per service. Per S: the largest K "served" (every
//    estimate answered once, SUCCESS) and "on time" (and p99 below the period).
//
// 2. Failover. --kills times: two fresh services (group lease
//    --group-lease-ms), one delta robot with a hot standby defined through
//    liftmpc::client::Client (EXCLUSIVE solution reader), a 50 Hz loop of
//    solve() calls with a 15 ms timeout, SIGKILL of the primary after 1 s,
//    2 s more. Per kill: the gap between the last solution of the killed
//    primary and the first of the standby, the estimates in between without a
//    solution, the time from the SIGKILL to the standby's first solution, the
//    timeouts after the kill, estimates delivered twice. Then median, p90 and
//    max over the kills.
//
// Loopback only (the services' and clients' default: shared memory + UDPv4 on
// 127.0.0.1). Exit code 1 when a configuration failed to start, an estimate
// was answered twice, or a kill saw no standby solution.
#include <signal.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <fstream>
#include <memory>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "cli.hpp"
#include "launch.hpp"
#include "liftmpc/client.hpp"
#include "liftmpc/closed_loop.hpp"
#include "load_client.hpp"
#include "machine.hpp"

namespace {

using clk = std::chrono::steady_clock;
using namespace std::chrono_literals;
namespace lc = liftmpc::client;
using liftmpc::bench::load::Row;

std::string slurp(const std::string& path) {
  std::ifstream f(path);
  std::stringstream s;
  s << f.rdbuf();
  return s.str();
}

std::string load_average() {
  std::string s = slurp("/proc/loadavg");
  return s.substr(0, s.find(' ', s.find(' ', s.find(' ') + 1) + 1));  // the 1, 5 and 15 min averages
}

std::vector<int> split_ints(const std::string& s) {
  std::vector<int> out;
  std::stringstream in(s);
  std::string t;
  while (std::getline(in, t, ','))
    if (!t.empty()) out.push_back(std::atoi(t.c_str()));
  return out;
}

/// The cores (taskset list) of service i of n on `cores` cores: n <= cores
/// gives each service its own block of cores/n, else round robin.
std::string cores_of(int i, int n, int cores) {
  if (n >= cores) return std::to_string(i % cores);
  const int per = cores / n, first = i * per;
  return per == 1 ? std::to_string(first) : std::to_string(first) + "-" + std::to_string(first + per - 1);
}

/// A group of named service processes with their logs in `dir`.
struct Group {
  std::string bin, dir;
  int domain = 0;
  bool pin = true;
  int cores = 1;
  std::vector<std::string> names, logs;
  std::vector<std::unique_ptr<liftmpc::support::ChildProcess>> procs;

  void start(const std::vector<std::string>& ns, int threads, const std::vector<std::string>& extra) {
    for (std::size_t i = 0; i < ns.size(); ++i) {
      std::vector<std::string> argv;
      if (pin) argv = {"taskset", "-c", cores_of(static_cast<int>(i), static_cast<int>(ns.size()), cores)};
      for (const std::string& a : {bin, std::string("--name"), ns[i], std::string("--domain"), std::to_string(domain),
                                   std::string("--stats-period"), std::string("0"), std::string("--depth"),
                                   std::string("32"), std::string("--threads"), std::to_string(threads)})
        argv.push_back(a);
      argv.insert(argv.end(), extra.begin(), extra.end());
      names.push_back(ns[i]);
      logs.push_back(dir + "/liftmpc-bench-group-" + std::to_string(getpid()) + "-" + ns[i] + ".log");
      procs.push_back(std::make_unique<liftmpc::support::ChildProcess>());
      liftmpc::bench::start_child(*procs.back(), argv, logs.back());
    }
  }
  int index(const std::string& name) const {
    for (std::size_t i = 0; i < names.size(); ++i)
      if (names[i] == name) return static_cast<int>(i);
    return -1;
  }
  std::string log(const std::string& name) const { return slurp(logs[static_cast<std::size_t>(index(name))]); }
  /// Every service's latest group view names exactly `members` (sorted); a
  /// lone service logs no view: its "ready" line.
  bool wait_view(const std::vector<std::string>& members, std::chrono::milliseconds timeout) const {
    if (members.size() == 1) return wait_log(members[0], "ready: service '" + members[0] + "'", timeout);
    std::string line = "group: " + std::to_string(members.size()) + " live service(s): ";
    for (std::size_t i = 0; i < members.size(); ++i) line += (i ? ", " : "") + members[i];
    const auto deadline = clk::now() + timeout;
    while (clk::now() < deadline) {
      bool all = true;
      for (const auto& m : members) {
        const std::string t = log(m);
        const auto pos = t.rfind("live service(s): ");
        const auto ls = pos == std::string::npos ? pos : t.rfind("group: ", pos);
        all = all && ls != std::string::npos && t.compare(ls, line.size(), line) == 0;
      }
      if (all) return true;
      std::this_thread::sleep_for(20ms);
    }
    return false;
  }
  bool wait_log(const std::string& name, const std::string& text, std::chrono::milliseconds timeout) const {
    const auto deadline = clk::now() + timeout;
    while (log(name).find(text) == std::string::npos) {
      if (clk::now() > deadline) return false;
      std::this_thread::sleep_for(10ms);
    }
    return true;
  }
  /// Group views logged so far by all services together (a change while
  /// running: a member's lease lapsed, e.g. a starved service).
  int view_changes() const {
    int n = 0;
    for (const auto& name : names) {
      const std::string t = log(name);
      for (auto p = t.find("live service(s): "); p != std::string::npos; p = t.find("live service(s): ", p + 1)) ++n;
    }
    return n;
  }
  std::vector<pid_t> pids() const {
    std::vector<pid_t> v;
    for (const auto& p : procs) v.push_back(p->pid());
    return v;
  }
  void kill(const std::string& name) { procs[static_cast<std::size_t>(index(name))]->kill(); }
  /// SIGTERM for the running ones (SIGKILL after 5 s); logs removed unless `keep`.
  void stop(bool keep = false) {
    for (auto& p : procs)
      if (p->running()) p->stop(5s, SIGTERM);
    if (!keep)
      for (const auto& l : logs) std::remove(l.c_str());
  }
  /// Forgets the (stopped) processes: the next start() begins a new group.
  void clear() {
    names.clear();
    logs.clear();
    procs.clear();
  }
};

std::vector<std::string> sorted(std::vector<std::string> v) {
  std::sort(v.begin(), v.end());
  return v;
}

// --- 1. capacity ----------------------------------------------------------------

Row capacity_run(Group& g, int S, int K, double rate, double seconds, int threads, std::string* detail,
                 int* view_changes) {
  Row row;
  row.model = "delta_robot";
  row.services = S;
  row.ocps = K;
  std::vector<std::string> names;
  for (int i = 0; i < S; ++i) names.push_back("s" + std::to_string(S) + "k" + std::to_string(K) + "-" + std::to_string(i));
  g.start(names, threads, {"--group-settle-ms", "500"});
  if (!g.wait_view(sorted(names), 30s)) {
    row.error = "the group did not form within 30 s";
    g.stop(true);
    *detail = "logs kept: " + g.logs.front();
    return row;
  }
  const liftmpc::bench::load::ModelCase mc = liftmpc::bench::load::robot_case();
  liftmpc::bench::load::LoadClient c;
  if (!c.init(g.domain, 32, "liftmpc-bench-group") || !c.wait_matched(20s)) {
    row.error = "services not matched";
    g.stop();
    return row;
  }
  std::this_thread::sleep_for(300ms);  // let every service's readers match us too
  std::vector<std::string> ids;
  for (int k = 0; k < K; ++k) ids.push_back("robot" + std::to_string(k));
  if (std::string err = liftmpc::bench::load::define_all(c, mc, ids); !err.empty()) {
    row.error = err;
    g.stop();
    return row;
  }
  std::this_thread::sleep_for(300ms);  // status corrections of a late view settle
  const int views0 = g.view_changes();
  row = liftmpc::bench::load::drive(c, mc, ids, rate, seconds, g.pids());
  row.services = S;
  *view_changes = g.view_changes() - views0;
  g.stop();
  return row;
}

// --- 2. failover ----------------------------------------------------------------

struct Kill {
  double gap_ms = -1, first_ms = -1;
  int missed = -1, timeouts_after = 0, timeouts_before = 0, twice = 0, from_standby_before = 0;
  std::string error;
};

Kill failover_run(Group& g, int r, int lease_ms) {
  Kill k;
  const std::vector<std::string> names = {"f" + std::to_string(r) + "a", "f" + std::to_string(r) + "b"};
  g.start(names, 1, {"--group-lease-ms", std::to_string(lease_ms), "--group-settle-ms", "500"});
  auto fail = [&](const std::string& why) {
    k.error = why;
    g.stop();
    return k;
  };
  if (!g.wait_view(names, 30s)) return fail("the group did not form within 30 s");
  std::unique_ptr<lc::Client> c;
  try {
    c = std::make_unique<lc::Client>(g.domain);
  } catch (const std::exception& e) {
    return fail(e.what());
  }
  if (!c->wait_for_service(20s)) return fail("no service matched the client");
  liftmpc::OcpDefinition def = liftmpc::problems::delta_robot(liftmpc::IntegratorScheme::EXACT_LIFTED, 4, 1);
  def.id = "arm";
  def.hot_standby = 1;
  liftmpc::OcpStatus st;
  try {
    st = c->define(def, 20s);
  } catch (const std::exception& e) {
    return fail(std::string("define: ") + e.what());
  }
  if (st.code != liftmpc::OcpStatusCode::ACCEPTED) return fail("define: " + st.message);
  const std::string primary = st.service, standby = primary == names[0] ? names[1] : names[0];
  if (g.index(primary) < 0) return fail("ACCEPTED by an unknown service '" + primary + "'");
  if (!g.wait_log(standby, "standby of ocp 'arm' warm", 10s)) return fail("no warm standby on " + standby);
  std::mutex m;
  std::map<uint64_t, int> seen;
  lc::Subscription sub = c->subscribe("arm", [&](const liftmpc::RtiSolution& s) {
    std::lock_guard<std::mutex> l(m);
    ++seen[s.sequence];
  });
  const std::vector<double> x = liftmpc::problems::delta_robot_equilibrium_state();
  const std::array<double, 3> target = liftmpc::problems::delta_robot_targets()[0];
  const int kill_at = 50, samples = 150;  // 1 s before the kill, 2 s after
  struct Sample {
    clk::time_point received;
    bool success = false, answered = false;
    std::string service;
  };
  std::vector<Sample> s(samples);
  clk::time_point killed;
  const auto t0 = clk::now();
  for (int i = 0; i < samples; ++i) {
    std::this_thread::sleep_until(t0 + std::chrono::milliseconds(20 * i));
    if (i == kill_at) {
      g.kill(primary);
      killed = clk::now();
    }
    const liftmpc::StateEstimate est = liftmpc::delta_robot_estimate(def, x, target, 100 + static_cast<uint64_t>(i));
    try {
      const liftmpc::RtiSolution sol = c->solve(est, 15ms);
      s[static_cast<std::size_t>(i)].received = clk::now();
      s[static_cast<std::size_t>(i)].answered = true;
      s[static_cast<std::size_t>(i)].success = sol.status == liftmpc::SolveStatus::SUCCESS;
      s[static_cast<std::size_t>(i)].service = sol.service;
    } catch (const lc::TimeoutError&) {
      (i < kill_at ? k.timeouts_before : k.timeouts_after)++;
    }
  }
  std::this_thread::sleep_for(200ms);  // late or double answers
  sub.cancel();
  int last_ok = -1, first_after = -1;
  for (int i = 0; i < samples; ++i) {
    const Sample& x_ = s[static_cast<std::size_t>(i)];
    if (!x_.success) continue;
    if (i < kill_at) {
      last_ok = i;
      k.from_standby_before += x_.service != primary;
    } else if (first_after < 0 && x_.service == standby) {
      first_after = i;
    }
  }
  {
    std::lock_guard<std::mutex> l(m);
    for (const auto& [seq, n] : seen) k.twice += n > 1;
  }
  c.reset();
  g.stop();
  if (last_ok < 0) {
    k.error = "no solution before the kill";
    return k;
  }
  if (first_after < 0) {
    k.error = "the standby never answered";
    return k;
  }
  k.missed = first_after - last_ok - 1;
  const auto ms = [](clk::duration d) { return std::chrono::duration<double, std::milli>(d).count(); };
  k.gap_ms = ms(s[static_cast<std::size_t>(first_after)].received - s[static_cast<std::size_t>(last_ok)].received);
  k.first_ms = ms(s[static_cast<std::size_t>(first_after)].received - killed);
  return k;
}

/// Median, p90 and max of v ("-" when empty).
std::string med_p90_max(std::vector<double> v, const char* fmt = "%7.1f") {
  if (v.empty()) return "      -       -       -";
  std::sort(v.begin(), v.end());
  const std::size_t n = v.size();
  const double med = n % 2 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]);
  const double p90 = v[std::min(n - 1, static_cast<std::size_t>(0.9 * static_cast<double>(n - 1) + 0.5))];
  char a[32], b[32], c[32], out[112];
  std::snprintf(a, sizeof a, fmt, med);
  std::snprintf(b, sizeof b, fmt, p90);
  std::snprintf(c, sizeof c, fmt, v.back());
  std::snprintf(out, sizeof out, "%s %s %s", a, b, c);
  return out;
}

std::string json_list(const std::vector<double>& v) {
  std::ostringstream o;
  o << "[";
  for (std::size_t i = 0; i < v.size(); ++i) o << (i ? "," : "") << v[i];
  o << "]";
  return o.str();
}

}  // namespace

int liftmpc_bench_group(int argc, char** argv) {
  std::string services = "1,2,3", ocps = "10,20,30,40", bin, dir = "/tmp", json_path;
  double seconds = 5, rate = 50;
  int kills = 20, domain = 216, threads = 0, lease_ms = 500;
  bool no_pin = false;
  auto cli = liftmpc::bench::make_subcommand(
      "group", "Several liftmpc-service processes as one group: OCPs served at a rate, failover gaps");
  cli.add_option("--services", services, "service counts S, comma-separated (0 skips the capacity runs)")
      ->capture_default_str();
  cli.add_option("--ocps", ocps, "OCP counts K (delta robots), comma-separated: one run per (S, K)")
      ->capture_default_str();
  cli.add_option("--seconds", seconds, "seconds of estimates per capacity run")->capture_default_str();
  cli.add_option("--rate", rate, "estimates per second per OCP in the capacity runs [Hz]")->capture_default_str();
  cli.add_option("--kills", kills, "SIGKILLs of a hot-standby primary (0: no failover runs)")
      ->capture_default_str()
      ->check(CLI::Range(0, 10000));
  cli.add_option("--threads", threads, "each service's --threads (0: its share of the cores, at least 1)")
      ->capture_default_str()
      ->check(CLI::Range(0, 256));
  cli.add_flag("--no-pin", no_pin, "do not pin the services to cores (taskset)");
  cli.add_option("--group-lease-ms", lease_ms, "the services' group lease in the failover runs")
      ->capture_default_str()
      ->check(CLI::Range(50, 60000));
  cli.add_option("--service", bin, "liftmpc-service binary; default: the build tree's, else next to this one, else PATH");
  cli.add_option("--domain", domain, "DDS domain id")->capture_default_str()->check(CLI::Range(0, 232));
  cli.add_option("--dir", dir, "directory of the service logs (kept when a group did not form)")->capture_default_str();
  auto* json_opt = liftmpc::bench::add_json_option(cli, json_path);
  if (const int rc = liftmpc::bench::parse_subcommand(cli, argc, argv); rc >= 0) return rc;
  liftmpc::bench::finish_json_option(json_opt, json_path);
  if (seconds <= 0 || rate <= 0) {
    std::fprintf(stderr, "group: --seconds and --rate must be > 0\n");
    return 2;
  }
  std::vector<int> S_list = split_ints(services), K_list = split_ints(ocps);
  for (int S : S_list)
    if (S < 0 || S > 16) {
      std::fprintf(stderr, "group: --services: %d is not in 0..16\n", S);
      return 2;
    }
  for (int K : K_list)
    if (K < 1 || K > 1000) {
      std::fprintf(stderr, "group: --ocps: %d is not in 1..1000\n", K);
      return 2;
    }
  const int cores = std::max(1, static_cast<int>(sysconf(_SC_NPROCESSORS_ONLN)));
  const bool pin = !no_pin && access("/usr/bin/taskset", X_OK) == 0;
  Group g;
  g.bin = liftmpc::bench::find_service(bin);
  g.dir = dir;
  g.domain = domain;
  g.pin = pin;
  g.cores = cores;
  std::printf("# liftmpc-bench group: %s; service %s; domain %d; loopback (shm + udp); %s\n",
              liftmpc::bench::machine_description().c_str(), g.bin.c_str(), domain,
              pin ? "services pinned with taskset" : "services not pinned");
  std::printf("# load average at the start: %s\n", load_average().c_str());
  std::fflush(stdout);  // not again by the forked children
  bool bad = false;

  std::vector<Row> rows;
  std::ostringstream j;
  j << "{\"benchmark\":\"group\",\"machine\":\"" << liftmpc::bench::machine_description() << "\",\"pinned\":"
    << (pin ? "true" : "false") << ",\"load_average_start\":\"" << load_average() << "\",\"rate_hz\":" << rate
    << ",\"seconds\":" << seconds << ",\"capacity\":[";
  const bool capacity = !S_list.empty() && !(S_list.size() == 1 && S_list[0] == 0);
  if (capacity) {
    std::printf("\ncapacity: delta robots (exact lifted S = 4) at %.0f Hz each for %.1f s\n", rate, seconds);
    std::printf("%3s %4s %5s %7s %7s %9s %6s %5s %5s %10s %10s %5s %5s  %s\n", "S", "K", "cores", "sent", "solved",
                "not_ready", "other", "lost", "twice", "median_us", "p99_us", "cpu", "views", "answers per service");
    std::fflush(stdout);
  }
  int row_i = 0;
  for (int S : S_list) {
    if (S == 0) continue;
    const int thr = threads > 0 ? threads : std::max(1, cores / S);
    for (int K : K_list) {
      std::string detail;
      int views = 0;
      Row r = capacity_run(g, S, K, rate, seconds, thr, &detail, &views);
      g.clear();
      std::string per;
      for (const auto& [svc, n] : r.by_service) per += (per.empty() ? "" : " ") + std::to_string(n);
      const std::string cs = pin ? (S >= cores ? "1" : std::to_string(cores / S)) : "-";
      if (!r.error.empty()) {
        std::printf("%3d %4d  error: %s %s\n", S, K, r.error.c_str(), detail.c_str());
        bad = true;
      } else {
        std::printf("%3d %4d %5s %7llu %7llu %9llu %6llu %5llu %5llu %10.0f %10.0f %5.2f %5d  %s%s\n", S, K,
                    cs.c_str(), static_cast<unsigned long long>(r.sent), static_cast<unsigned long long>(r.ok),
                    static_cast<unsigned long long>(r.not_ready), static_cast<unsigned long long>(r.other),
                    static_cast<unsigned long long>(r.lost), static_cast<unsigned long long>(r.twice), r.lat.median,
                    r.lat.p99, r.cpu_cores, views, per.c_str(), r.saturated ? "  saturated" : "");
        bad = bad || r.twice > 0;
      }
      std::fflush(stdout);
      j << (row_i++ ? "," : "") << "{\"services\":" << S << ",\"ocps\":" << K << ",\"threads\":" << thr
        << ",\"sent\":" << r.sent << ",\"solved\":" << r.ok << ",\"not_ready\":" << r.not_ready
        << ",\"other\":" << r.other << ",\"lost\":" << r.lost << ",\"twice\":" << r.twice
        << ",\"median_us\":" << r.lat.median << ",\"p99_us\":" << r.lat.p99 << ",\"cpu_cores\":" << r.cpu_cores
        << ",\"view_changes\":" << views << ",\"per_service\":[";
      int q = 0;
      for (const auto& [svc, n] : r.by_service) j << (q++ ? "," : "") << n;
      j << "],\"saturated\":" << (r.saturated ? "true" : "false") << ",\"error\":\"" << r.error << "\"}";
      rows.push_back(r);
    }
  }
  j << "],\"served\":[";
  if (capacity)
    std::printf("\nlargest K tried served at %.0f Hz: every estimate answered once, SUCCESS (0 lost, 0 NOT_READY, "
                "0 twice); on time: and p99 below the period\n",
                rate);
  int served_i = 0;
  for (int S : S_list) {
    if (S == 0) continue;
    int served = 0, on_time = 0;
    for (const Row& r : rows) {
      if (r.services != S || !r.error.empty() || r.lost > 0 || r.not_ready > 0 || r.other > 0 || r.twice > 0) continue;
      served = std::max(served, r.ocps);
      if (!r.saturated) on_time = std::max(on_time, r.ocps);
    }
    std::printf("  %d service%s: served %d OCPs, on time %d OCPs\n", S, S == 1 ? "" : "s", served, on_time);
    j << (served_i++ ? "," : "") << "{\"services\":" << S << ",\"served\":" << served << ",\"on_time\":" << on_time
      << "}";
  }
  j << "],\"failover\":";

  if (kills > 0) {
    std::printf("\nfailover: %d SIGKILLs of the primary of a hot-standby delta robot (2 services, group lease %d ms, "
                "50 Hz solve() with a 15 ms timeout, solution lease 20/25 ms)\n",
                kills, lease_ms);
    std::fflush(stdout);
  }
  std::vector<double> gaps, firsts, missed, timeouts;
  int failed = 0, twice = 0, early = 0;
  for (int r = 0; r < kills; ++r) {
    const Kill k = failover_run(g, r, lease_ms);
    g.clear();
    if (!k.error.empty()) {
      std::printf("kill %2d: error: %s\n", r + 1, k.error.c_str());
      ++failed;
    } else {
      std::printf("kill %2d: gap %6.1f ms, %d estimates without a solution, first standby solution %6.1f ms after "
                  "the SIGKILL, timeouts after the kill %d (before %d), twice %d\n",
                  r + 1, k.gap_ms, k.missed, k.first_ms, k.timeouts_after, k.timeouts_before, k.twice);
      gaps.push_back(k.gap_ms);
      firsts.push_back(k.first_ms);
      missed.push_back(k.missed);
      timeouts.push_back(k.timeouts_after);
      twice += k.twice;
      early += k.from_standby_before;
    }
    std::fflush(stdout);
  }
  if (kills > 0) {
    std::printf("\n%-44s %7s %7s %7s   (%d kills, %d failed)\n", "", "median", "p90", "max", kills, failed);
    std::printf("%-44s %s\n", "gap between two solutions [ms]", med_p90_max(gaps).c_str());
    std::printf("%-44s %s\n", "estimates without a solution (in a row)", med_p90_max(missed, "%7.0f").c_str());
    std::printf("%-44s %s\n", "first standby solution after the SIGKILL [ms]", med_p90_max(firsts).c_str());
    std::printf("%-44s %s\n", "solve() timeouts after the kill (of 100)", med_p90_max(timeouts, "%7.0f").c_str());
    std::printf("estimates delivered twice: %d; answered by the standby before the kill: %d\n", twice, early);
  }
  std::printf("# load average at the end: %s\n", load_average().c_str());
  j << "{\"kills\":" << kills << ",\"failed\":" << failed << ",\"group_lease_ms\":" << lease_ms
    << ",\"gap_ms\":" << json_list(gaps) << ",\"missed\":" << json_list(missed)
    << ",\"first_standby_solution_ms\":" << json_list(firsts) << ",\"timeouts_after_kill\":" << json_list(timeouts)
    << ",\"twice\":" << twice << "},\"load_average_end\":\"" << load_average() << "\"}\n";
  if (!json_path.empty()) {
    if (json_path == "-") {
      std::fputs(j.str().c_str(), stdout);
    } else {
      std::ofstream f(json_path);
      f << j.str();
    }
  }
  bad = bad || failed > 0 || twice > 0;
  return bad ? 1 : 0;
}
