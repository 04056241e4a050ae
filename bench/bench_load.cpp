// requires: liftmpc_dds liftmpc_solver liftmpc-service
// liftmpc-bench load [--models pendulum,delta_robot] [--ocps 1,5,10,20,40] [--seconds T]
//                    [--rate HZ] [--threads N] [--service PATH] [--domain D] [--json [FILE|-]]
//
// Load test of a real liftmpc-service process: K OCPs of one model, each fed
// estimates at --rate Hz (default 50, staggered over the period) for T
// seconds by one raw-DDS client process (this one). Per configuration: sent,
// answered (SUCCESS / NOT_READY / other), lost (sent but never answered within
// 2 s after the end: must be 0), answers twice (must be 0), median / p99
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

#include "liftmpc/dds/convert.hpp"
#include "liftmpc/dds/participant.hpp"
#include "liftmpc/models/pendulum.hpp"
#include "liftmpc/msg/liftmpc.h"
#include "liftmpc/problems.hpp"
#include "cli.hpp"
#include "dds_client.hpp"
#include "launch.hpp"
#include "machine.hpp"

namespace {

namespace fdds = eprosima::fastdds::dds;
namespace ldds = liftmpc::dds;
using liftmpc::bench::now_us;
using liftmpc::bench::summarize;
using liftmpc::bench::Summary;
using namespace std::chrono_literals;

struct ModelCase {
  std::string name;
  liftmpc::OcpDefinition def;
  std::vector<double> x0;
};

ModelCase pendulum_case() {
  ModelCase c;
  c.name = "pendulum";
  liftmpc::OcpDefinition& d = c.def;
  d.model = "pendulum";
  d.N = 20;
  d.Ts = 0.05;
  d.integrator.scheme = liftmpc::IntegratorScheme::EXACT_LIFTED;
  d.integrator.stages = 2;
  d.integrator.steps = 1;
  d.cost.outputs = {"px", "py", "F"};
  d.cost.W = liftmpc::Matrix::diagonal({10.0, 10.0, 0.01});
  d.cost.yref = {0.0, -1.0, 0.0};
  d.cost.outputs_N = {"px", "py"};
  d.cost.W_N = liftmpc::Matrix::diagonal({10.0, 10.0});
  d.cost.yref_N = {0.0, -1.0};
  d.constraints.u.idx = {0};
  d.constraints.u.lower = {-20.0};
  d.constraints.u.upper = {20.0};
  std::array<double, 4> x{};
  double z = 0;
  liftmpc::pendulum_consistent_state(0.3, 0.0, 0.0, {}, x, z);
  c.x0.assign(x.begin(), x.end());
  return c;
}

ModelCase robot_case() {
  ModelCase c;
  c.name = "delta_robot";
  c.def = liftmpc::problems::delta_robot(liftmpc::IntegratorScheme::EXACT_LIFTED, 4, 1);
  c.x0 = liftmpc::problems::delta_robot_equilibrium_state();
  return c;
}

// CPU seconds (user + system) of a process.
double cpu_seconds(pid_t pid) {
  std::ifstream f("/proc/" + std::to_string(pid) + "/stat");
  std::string s((std::istreambuf_iterator<char>(f)), std::istreambuf_iterator<char>());
  const auto p = s.rfind(')');
  if (p == std::string::npos) return 0;
  std::istringstream in(s.substr(p + 2));
  std::string tok;
  double ut = 0, st = 0;
  for (int i = 3; i <= 15 && in >> tok; ++i) {
    if (i == 14) ut = std::atof(tok.c_str());
    if (i == 15) st = std::atof(tok.c_str());
  }
  return (ut + st) / static_cast<double>(sysconf(_SC_CLK_TCK));
}

struct LoadClient : fdds::DataReaderListener {
  std::unique_ptr<ldds::Participant> p;
  fdds::DataWriter* def_w = nullptr;
  fdds::DataWriter* est_w = nullptr;
  fdds::DataReader* sol_r = nullptr;
  fdds::DataReader* status_r = nullptr;
  liftmpc::msg::RtiSolution sol;
  liftmpc::msg::OcpStatus status;
  std::mutex m;
  std::condition_variable cv;
  // (ocp index, sequence) -> send time; answers
  std::unordered_map<uint64_t, double> sent_at;
  std::unordered_map<uint64_t, int> answers;
  std::vector<double> latencies;
  uint64_t ok = 0, not_ready = 0, other = 0, twice = 0;
  std::map<std::string, int> accepted;
  std::unordered_map<std::string, int> index_of;

  static uint64_t key(int ocp, uint64_t seq) { return (static_cast<uint64_t>(ocp) << 40) | seq; }

  bool init(int domain, int depth) {
    ldds::ParticipantOptions o;
    o.domain_id = domain;
    o.name = "liftmpc-bench-load";
    o.history_depth = depth;
    p = liftmpc::bench::bench_participant(o, "load client");
    if (!p) return false;
    def_w = p->create_writer(ldds::TopicId::DEFINITION);
    est_w = p->create_writer(ldds::TopicId::ESTIMATE);
    sol_r = p->create_reader(ldds::TopicId::SOLUTION, this);
    status_r = p->create_reader(ldds::TopicId::STATUS, this);
    return def_w && est_w && sol_r && status_r;
  }
  ~LoadClient() override { p.reset(); }

  void on_data_available(fdds::DataReader* r) override {
    fdds::SampleInfo info;
    if (r == sol_r) {
      while (ldds::ok(r->take_next_sample(&sol, &info))) {
        if (!info.valid_data) continue;
        const double t = now_us();
        std::lock_guard<std::mutex> l(m);
        auto idx = index_of.find(sol.ocp_id());
        if (idx == index_of.end()) continue;  // pings
        const uint64_t k = key(idx->second, sol.sequence());
        auto s = sent_at.find(k);
        if (s == sent_at.end()) continue;
        if (++answers[k] > 1) {
          ++twice;
          continue;
        }
        if (sol.status() == static_cast<int32_t>(liftmpc::SolveStatus::SUCCESS)) {
          ++ok;
          latencies.push_back(t - s->second);
        } else if (sol.status() == static_cast<int32_t>(liftmpc::SolveStatus::NOT_READY)) {
          ++not_ready;
        } else {
          ++other;
        }
      }
    } else {
      while (ldds::ok(r->take_next_sample(&status, &info))) {
        if (!info.valid_data) continue;
        std::lock_guard<std::mutex> l(m);
        accepted[status.ocp_id()] = status.code();
      }
    }
    cv.notify_all();
  }

  bool wait_matched(std::chrono::milliseconds timeout) {
    return liftmpc::bench::wait_matched({est_w, def_w}, {sol_r, status_r}, timeout);
  }
};

struct Row {
  std::string model;
  int ocps = 0;
  double rate = 0, seconds = 0;
  uint64_t sent = 0, ok = 0, not_ready = 0, other = 0, lost = 0, twice = 0;
  Summary lat;
  double cpu_cores = 0;
  bool saturated = false;
  std::string error;
};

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
  if (!c.init(domain, 32) || !c.wait_matched(20s)) {
    row.error = "service not matched";
    svc.stop(5s, SIGTERM);
    return row;
  }
  std::this_thread::sleep_for(300ms);  // let the service's readers match us too
  std::vector<std::string> ids;
  for (int k = 0; k < K; ++k) {
    ids.push_back(mc.name + "_" + std::to_string(k));
    std::lock_guard<std::mutex> l(c.m);
    c.index_of[ids.back()] = k;
  }
  for (int k = 0; k < K; ++k) {
    liftmpc::OcpDefinition d = mc.def;
    d.id = ids[k];
    liftmpc::msg::OcpDefinition m;
    ldds::to_msg(d, m);
    c.p->write(c.def_w, &m);
  }
  {
    std::unique_lock<std::mutex> l(c.m);
    const bool all = c.cv.wait_for(l, 120s, [&] { return static_cast<int>(c.accepted.size()) >= K; });
    int acc = 0;
    for (auto& [id, code] : c.accepted) acc += code == static_cast<int>(liftmpc::OcpStatusCode::ACCEPTED);
    if (!all || acc < K) {
      row.error = "only " + std::to_string(acc) + " of " + std::to_string(K) + " OCPs accepted";
      l.unlock();
      svc.stop(5s, SIGTERM);
      return row;
    }
  }
  // Send: each OCP at `rate`, OCP k offset by k/K of the period.
  const double period_us = 1e6 / rate;
  const uint64_t per_ocp = static_cast<uint64_t>(std::llround(seconds * rate));
  std::vector<liftmpc::msg::StateEstimate> msgs(K);
  for (int k = 0; k < K; ++k) {
    liftmpc::StateEstimate e;
    e.ocp_id = ids[k];
    e.x0 = mc.x0;
    ldds::to_msg(e, msgs[k]);
  }
  const double cpu0 = cpu_seconds(pid);
  const double t_start = now_us() + 10000;
  struct Event {
    double t;
    int k;
    uint64_t seq;
  };
  for (uint64_t i = 0; i < per_ocp; ++i) {
    for (int k = 0; k < K; ++k) {
      const double t = t_start + static_cast<double>(i) * period_us + period_us * k / K;
      liftmpc::bench::sleep_until_us(t);
      liftmpc::msg::StateEstimate& m = msgs[k];
      m.sequence(i + 1);
      for (std::size_t j = 0; j < m.x0().size(); ++j)
        m.x0()[j] = mc.x0[j] + 1e-3 * std::sin(0.05 * static_cast<double>(i) + static_cast<double>(j));
      {
        std::lock_guard<std::mutex> l(c.m);
        c.sent_at[LoadClient::key(k, i + 1)] = now_us();
      }
      c.p->write(c.est_w, &m);
      ++row.sent;
    }
  }
  const double t_end = now_us();
  {
    std::unique_lock<std::mutex> l(c.m);
    c.cv.wait_for(l, 2s, [&] { return c.ok + c.not_ready + c.other >= row.sent; });
  }
  const double cpu1 = cpu_seconds(pid);
  row.cpu_cores = (cpu1 - cpu0) / ((t_end - t_start) * 1e-6 + 1e-9);
  {
    std::lock_guard<std::mutex> l(c.m);
    row.ok = c.ok;
    row.not_ready = c.not_ready;
    row.other = c.other;
    row.twice = c.twice;
    row.lost = row.sent - std::min<uint64_t>(row.sent, c.ok + c.not_ready + c.other);
    row.lat = summarize(c.latencies);
  }
  row.saturated = row.not_ready > 0 || row.lost > 0 || row.lat.p99 > period_us;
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
    if (mname == "pendulum") mc = pendulum_case();
    else if (mname == "delta_robot") mc = robot_case();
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
