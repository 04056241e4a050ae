// liftmpc-client: command-line client of liftmpc-service.
//
//   liftmpc-client [--domain D] [--profile XML] [--participant-profile NAME]
//                  [--transport both|shm|udp|profile] [--ros2-names] [--log-level L] <command>
//     define FILE.json              define an OCP (JSON form); prints the status
//     solve --ocp ID --x0 v1,v2,... [--seq N]   one RTI step; prints the solution (JSON)
//     watch --ocp ID [--count N] [--seconds S] [--format json|table|csv]   prints solutions as they arrive
//     define FILE.json --set px=0.05,...   the same with targets by cost-row name (docs/client.md)
//     target FILE.json --set NAME=V,... [--params FIT.json] [--out NEW.json] [--names]
//                                   a consistent definition for a new target / fitted parameters
//     remove --ocp ID               removes an OCP; prints the status
//     list [--format table|json]    the OCPs of every running service (liftmpc/diagnostics)
//     stats [--ocp ID] [--format table|json]   rates, latency percentiles, CPU, memory (one snapshot)
//     top [--ocp ID] [--seconds S] [--count N]  the stats view, refreshed with every diagnostics sample
//     closed-loop [--ocp FILE] [...] closed loop on a simulated plant (default: delta robot; see --help)
//
// Every command takes --help (defaults shown) and --version.
// Exit codes: 0 ok, 1 the service rejected / failed / timed out (watch: no solution
// arrived; list / stats / top: no service's diagnostics, stats --ocp: no such OCP),
// 2 usage or input error.
#include <CLI/CLI.hpp>
#include <atomic>
#include <chrono>
#include <csignal>
#include <ctime>
#include <fstream>
#include <map>
#include <unistd.h>
#include <cstdlib>
#include <iostream>
#include <mutex>
#include <sstream>
#include <string>
#include <thread>
#include <vector>
#include <vector>

#include "liftmpc/client.hpp"
#include "liftmpc/json.hpp"
#include "liftmpc/version.hpp"
#include "diagnostics_view.hpp"
#include "log_line.hpp"
#include "logging.hpp"  // liftmpc_logging (service/src/logging.hpp): the service's logger
#ifdef LIFTMPC_CLIENT_CLOSED_LOOP
#include "closed_loop.hpp"
#include "liftmpc/references.hpp"
#endif

namespace {

std::atomic<bool> g_stop{false};  // set by SIGINT / SIGTERM (watch); signal handlers need a global
extern "C" void on_signal(int) { g_stop.store(true); }

bool parse_doubles(const std::string& text, std::vector<double>& out, std::string* error) {
  out.clear();
  std::stringstream ss(text);
  std::string item;
  int i = 0;
  while (std::getline(ss, item, ',')) {
    std::size_t used = 0;
    try {
      const double v = std::stod(item, &used);
      while (used < item.size() && std::isspace(static_cast<unsigned char>(item[used]))) ++used;
      if (used != item.size()) throw std::invalid_argument("trailing");
      out.push_back(v);
    } catch (const std::exception&) {
      *error = "--x0[" + std::to_string(i) + "]: '" + item + "' is not a number";
      return false;
    }
    ++i;
  }
  if (out.empty()) {
    *error = "--x0: no values (expected v1,v2,...)";
    return false;
  }
  return true;
}

#ifdef LIFTMPC_CLIENT_CLOSED_LOOP
/// "standard, exact, reuse, simplified, single" (the scheme table's names).
std::string scheme_names() {
  std::string out;
  for (const auto& info : liftmpc::kIntegratorSchemes) out += (out.empty() ? "" : ", ") + std::string(info.name);
  return out;
}

std::vector<std::string> scheme_list() {
  std::vector<std::string> out;
  for (const auto& info : liftmpc::kIntegratorSchemes) out.emplace_back(info.name);
  return out;
}

liftmpc::IntegratorScheme parse_scheme(const std::string& s) {
  for (const auto& info : liftmpc::kIntegratorSchemes)
    if (s == info.name) return info.value;
  throw CLI::ValidationError("--scheme", "unknown scheme '" + s + "' (" + scheme_names() + ")");
}
#endif

#ifdef LIFTMPC_CLIENT_CLOSED_LOOP
/// Reads `file`, then applies --params FIT.json and --set targets. False (and a
/// message naming the file / option / field) on any error.
bool load_with_targets(const std::string& file, const std::string& set_text, const std::string& params_file,
                       liftmpc::OcpDefinition* def, std::string* error) {
  std::string text, err;
  if (!liftmpc::read_text_file(file, &text, &err) || !liftmpc::from_json(text, *def, &err)) {
    *error = file + ": " + err;
    return false;
  }
  if (!params_file.empty()) {  // FIT.json (liftmpc-fit identify): its model_parameters
    std::string ftext;
    std::vector<double> params;
    if (!liftmpc::read_text_file(params_file, &ftext, &err) ||
        !liftmpc::client::read_fit_parameters(ftext, *def, &params, &err) ||
        !liftmpc::client::set_model_parameters(*def, params, &err)) {
      *error = "--params " + params_file + ": " + err;
      return false;
    }
  }
  if (!set_text.empty()) {
    liftmpc::client::Targets sets;
    if (!liftmpc::client::parse_targets(set_text, &sets, &err) || !liftmpc::client::set_targets(*def, sets, &err)) {
      *error = err;
      return false;
    }
  }
  return true;
}
#endif

}  // namespace

int main(int argc, char** argv) {
  namespace lc = liftmpc::client;
  CLI::App app{"liftmpc-client: define OCPs on liftmpc-service, solve, watch, remove, closed-loop demo",
               "liftmpc-client"};
  app.require_subcommand(1);
  const std::string version = liftmpc::version_line("liftmpc-client");
  app.set_version_flag("--version", version, "print the version and exit");
  app.option_defaults()->always_capture_default();
  app.footer("Exit codes: 0 ok, 1 the service rejected / failed / timed out (watch: no solution arrived; "
             "list / stats / top: no diagnostics; stats --ocp: no such OCP), "
             "2 usage or input error. Docs: docs/client.md.");
  int domain = 0;
  std::string profile;
  std::string transport = "both";
  int timeout_ms = 5000;
  app.add_option("--domain", domain, "DDS domain id (0..232)")->check(CLI::Range(0, 232))->capture_default_str();
  std::string participant_profile;
  app.add_option("--profile", profile, "Fast DDS XML profile file (default: none)")->check(CLI::ExistingFile);
  app.add_option("--participant-profile", participant_profile,
                 "participant profile in --profile (default: the file's default one), e.g. liftmpc_client "
                 "in profiles/secure.xml");
  app.add_option("--transport", transport,
                 "both (shm + UDP on 127.0.0.1), shm, udp (127.0.0.1) or profile (as the XML profile says)")
      ->check(CLI::IsMember({"both", "shm", "udp", "profile"}))
      ->capture_default_str();
  app.add_option("--timeout-ms", timeout_ms, "timeout of each request [ms]")->check(CLI::PositiveNumber)
      ->capture_default_str();
  std::string log_level = "info";
  app.add_option("--log-level", log_level,
                 std::string("least severe level logged on stderr: ") + liftmpc::service::kLogLevelNames +
                     " (info: also watch's progress lines; debug: also Fast DDS warnings and infos); results stay "
                     "on stdout")
      ->check([](const std::string& v) {
        spdlog::level::level_enum l;
        return liftmpc::service::parse_log_level(v, &l)
                   ? std::string()
                   : "unknown level '" + v + "' (expected " + liftmpc::service::kLogLevelNames + ")";
      })
      ->capture_default_str();
  bool ros2_names = false;
  app.add_flag("--ros2-names", ros2_names,
               "ROS 2 topic and type names (rt/liftmpc/..., liftmpc::msg::dds_::X_; docs/dds.md, \"Naming\"): for a "
               "liftmpc-service started with --ros2-names");

  auto* define = app.add_subcommand("define", "define an OCP from its JSON form; prints the status");
  std::string def_file;
  define->add_option("FILE", def_file, "OCP definition (JSON, docs/ocp.md)")->required()->check(CLI::ExistingFile);
  std::string set_text, params_file;
#ifdef LIFTMPC_CLIENT_CLOSED_LOOP
  define->add_option("--set", set_text,
                     "targets by cost-row name, NAME=VALUE,... (delta robot: px, py, pz derive every dependent "
                     "reference; default: none)");
  define->add_option("--params", params_file,
                     "physical model parameters from a FIT.json (liftmpc-fit identify; default: none)")
      ->check(CLI::ExistingFile);
  auto* target = app.add_subcommand(
      "target", "write a consistent definition for new targets (by cost-row name) and/or fitted parameters");
  std::string target_file, target_out;
  bool target_names = false;
  target->add_option("FILE", target_file, "OCP definition (JSON)")->required()->check(CLI::ExistingFile);
  target->add_option("--set", set_text, "targets NAME=VALUE,... (default: none)");
  target->add_option("--params", params_file, "physical parameters from a FIT.json (default: none)")
      ->check(CLI::ExistingFile);
  target->add_option("--out", target_out, "write the definition here (default: stdout)");
  target->add_flag("--names", target_names, "print the cost-row names (stage rows, terminal rows) and exit");
#endif

  auto* solve = app.add_subcommand("solve", "send one state estimate; prints the solution as JSON");
  std::string ocp_id, x0_text;
  uint64_t seq = 0;
  solve->add_option("--ocp", ocp_id, "OCP id")->required();
  solve->add_option("--x0", x0_text, "initial state, comma separated")->required();
  auto* seq_opt = solve->add_option("--seq", seq, "sequence number (default: the next automatic one)")->default_str("");
  std::string solve_def;
#ifdef LIFTMPC_CLIENT_CLOSED_LOOP
  solve->add_option("--set", set_text,
                    "new targets by cost-row name, NAME=VALUE,... sent with the estimate (needs --definition; default: none)");
  solve->add_option("--definition", solve_def, "the OCP's definition (JSON), for the names of --set (default: none)")
      ->check(CLI::ExistingFile);
#endif

  auto* watch = app.add_subcommand("watch", "print the solutions of an OCP as they arrive (Ctrl-C stops)");
  int watch_count = 0;
  double watch_seconds = 0;
  watch->add_option("--ocp", ocp_id, "OCP id (empty: every OCP)");
  watch->add_option("--count", watch_count, "stop after N solutions (0: never)")->check(CLI::NonNegativeNumber);
  watch->add_option("--seconds", watch_seconds, "stop after S seconds (0: never)")->check(CLI::NonNegativeNumber);
  std::string watch_format = "json";
  watch->add_option("--format", watch_format,
                    "json (one RtiSolution per line), table (one short line per solution) or csv (a header, "
                    "then one row per solution)")
      ->check(CLI::IsMember({"json", "table", "csv"}));

  auto* remove = app.add_subcommand("remove", "remove an OCP; prints the status");
  remove->add_option("--ocp", ocp_id, "OCP id")->required();

  auto* list = app.add_subcommand("list", "list the OCPs of every running service (from the diagnostics topic)");
  std::string diag_format = "table";
  list->add_option("--format", diag_format, "table or json (one ServiceDiagnostics per line)")
      ->check(CLI::IsMember({"table", "json"}));
  auto* stats = app.add_subcommand(
      "stats", "per OCP: rate, feedback / preparation / round-trip p50 and p99, errors, queue; per service: CPU, "
               "memory, OCP count (one snapshot)");
  stats->add_option("--ocp", ocp_id, "only this OCP (empty: every OCP)");
  stats->add_option("--format", diag_format, "table or json (one ServiceDiagnostics per line)")
      ->check(CLI::IsMember({"table", "json"}));
  auto* top = app.add_subcommand("top", "the stats view, redrawn with every diagnostics sample (Ctrl-C stops)");
  double top_seconds = 0;
  int top_count = 0;
  top->add_option("--ocp", ocp_id, "only this OCP (empty: every OCP)");
  top->add_option("--seconds", top_seconds, "stop after S seconds (0: never)")->check(CLI::NonNegativeNumber);
  top->add_option("--count", top_count, "stop after N views (0: never)")->check(CLI::NonNegativeNumber);
  bool top_no_clear = false;
  top->add_flag("--no-clear", top_no_clear,
                "print the views one after another (default when stdout is not a terminal: no screen clearing)");

#ifdef LIFTMPC_CLIENT_CLOSED_LOOP
  liftmpc::cli::ClosedLoopOptions cl;
  std::string scheme = "single";
  auto* closed = app.add_subcommand("closed-loop",
                                    "closed loop: the service controls a simulated plant (the delta-robot "
                                    "benchmark, or --ocp FILE.json); writes closed_loop.csv and closed_loop.png");
  closed->add_option("--ocp", cl.ocp_file,
                     "OCP definition file (JSON, docs/ocp.md); default: the delta-robot benchmark")
      ->check(CLI::ExistingFile);
  closed->add_option("--id", cl.ocp_id, "OCP id (default: the file's id, or delta_robot_closed_loop)");
  closed->add_option("--x0", cl.x0_text, "with --ocp: initial plant state v1,...,v_nx (default: the file's x_init)");
  closed->add_option("--plant-params", cl.plant_params_text,
                     "with --ocp: plant model parameters p1,...,p_np (default: the file's; shows model mismatch)");
  closed->add_option("--scheme", scheme, "benchmark OCP integrator: " + scheme_names())
      ->check(CLI::IsMember(scheme_list()))
      ->capture_default_str();
  closed->add_option("--stages", cl.stages, "OCP integrator stages S")->capture_default_str();
  closed->add_option("--steps", cl.steps, "OCP integrator steps N_s")->capture_default_str();
  closed->add_option("--plant-stages", cl.plant_stages, "plant (STANDARD) stages")->capture_default_str();
  closed->add_option("--plant-steps", cl.plant_steps, "plant (STANDARD) steps per sample")->capture_default_str();
  closed->add_option("--plant-newton", cl.plant_newton, "plant (STANDARD) Newton iterations L")
      ->capture_default_str();
  auto* duration_opt = closed->add_option("--duration", cl.duration,
                                          "simulated time [s] (4 targets x 1 s = 4; --scenario: its duration)")
      ->check(CLI::PositiveNumber)->capture_default_str();
  closed->add_option("--scenario", cl.scenario_file,
                     "with --ocp: time-stamped targets by cost-row name (JSON, docs/client.md; default: none)")
      ->check(CLI::ExistingFile);
  closed->add_option("--set", cl.set_text,
                     "with --ocp: targets by cost-row name from t = 0, NAME=VALUE,... (default: none)");
  closed->add_option("--params", cl.params_file,
                     "with --ocp: the OCP's physical parameters from a FIT.json (default: the file's)")
      ->check(CLI::ExistingFile);
  closed->add_option("--out", cl.out_dir, "output directory")->capture_default_str();
  closed->add_option("--progress-every", cl.progress_every, "samples between progress lines (0: per target)")
      ->check(CLI::NonNegativeNumber)->capture_default_str();
  closed->add_flag("!--no-plot", cl.plot, "skip gnuplot")->default_str("");
  closed->add_flag("--realtime", cl.realtime, "pace the loop at Ts");
  closed->add_flag("--keep-ocp", cl.keep_ocp, "do not remove the OCP at the end");
#endif

  for (CLI::App* sub : app.get_subcommands({})) sub->set_version_flag("--version", version, "print the version and exit");
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    // "A subcommand is required" hides an unknown option before it: name that one.
    if (dynamic_cast<const CLI::RequiredError*>(&e) && app.remaining_size(true) > 0) {
      std::cerr << "The following arguments were not expected:";
      for (const std::string& r : app.remaining(true)) std::cerr << ' ' << r;
      std::cerr << "\nRun with --help for more information.\n";
      return 2;
    }
    const int rc = app.exit(e);  // prints the message (or --help)
    return rc == 0 ? 0 : 2;      // usage errors: exit code 2 (CLI11's own codes vary)
  }

  spdlog::level::level_enum level = spdlog::level::info;
  liftmpc::service::parse_log_level(log_level, &level);
  const std::shared_ptr<spdlog::logger> logger = liftmpc::service::make_logger("liftmpc-client", level);
  spdlog::logger& log = *logger;
  // Fast DDS's own log is routed only when asked for (debug/trace). Routing it
  // always made fresh CLI processes lose their shared-memory discovery of the
  // service ("no liftmpc-service matched", ClientFresh.FiftyFresh...: 3 of 7 runs
  // failed; 0 of 6 with the CLI before the routing, 0 of 8 with this rule). The
  // mechanism inside Fast DDS 2.9 is not established (docs/observability.md).
  struct FastDdsLogStop {  // flushes and stops Fast DDS's log thread on every return below
    bool on = false;
    ~FastDdsLogStop() {
      if (on) liftmpc::service::shutdown_fastdds_log();
    }
  } fastdds_log_stop;
  if (level <= spdlog::level::debug) {
    liftmpc::service::install_fastdds_consumer(logger);
    fastdds_log_stop.on = true;
  }
  using liftmpc::cli::LogLine;
  log.debug("options: domain {}, transport {}, profile '{}', timeout {} ms, {} names", domain, transport, profile,
            timeout_ms, ros2_names ? "ROS 2" : "liftmpc");
#ifdef LIFTMPC_CLIENT_CLOSED_LOOP
  cl.log = logger.get();
#endif

  lc::ClientOptions opts;
  opts.profile_file = profile;
  opts.participant_profile = participant_profile;
  opts.transport = lc::parse_transport(transport);
  opts.ros2_names = ros2_names;
  const auto timeout = lc::Milliseconds(timeout_ms);
  try {
    if (define->parsed()) {
      std::string text, err;
      liftmpc::OcpDefinition def;
#ifdef LIFTMPC_CLIENT_CLOSED_LOOP
      if (!load_with_targets(def_file, set_text, params_file, &def, &err)) {
        LogLine(log, spdlog::level::err) << "define: " << err << "\n";
        return 2;
      }
#else
      if (!liftmpc::read_text_file(def_file, &text, &err) || !liftmpc::from_json(text, def, &err)) {
        LogLine(log, spdlog::level::err) << "define: " << def_file << ": " << err << "\n";
        return 2;
      }
#endif
      lc::Client c(domain, opts);
      const liftmpc::OcpStatus st = c.define(def, timeout);
      std::cout << liftmpc::to_json(st) << std::endl;
      return st.code == liftmpc::OcpStatusCode::ACCEPTED ? 0 : 1;
    }
#ifdef LIFTMPC_CLIENT_CLOSED_LOOP
    if (target->parsed()) {
      liftmpc::OcpDefinition def;
      std::string err;
      if (target_names) {
        liftmpc::client::CostRowNames names;
        if (!load_with_targets(target_file, "", "", &def, &err) || !liftmpc::client::cost_row_names(def, &names, &err)) {
          LogLine(log, spdlog::level::err) << "target: " << err << "\n";
          return 2;
        }
        std::cout << "rows:";
        for (const auto& n : names.y) std::cout << ' ' << n;
        std::cout << "\nterminal rows:";
        for (const auto& n : names.y_N) std::cout << ' ' << n;
        std::cout << std::endl;
        return 0;
      }
      if (set_text.empty() && params_file.empty()) {
        LogLine(log, spdlog::level::err) << "target: nothing to do: give --set NAME=VALUE,... and/or --params FIT.json\n";
        return 2;
      }
      if (!load_with_targets(target_file, set_text, params_file, &def, &err)) {
        LogLine(log, spdlog::level::err) << "target: " << err << "\n";
        return 2;
      }
      const std::string out = liftmpc::to_json(def);
      if (target_out.empty()) {
        std::cout << out << std::flush;
      } else {
        std::ofstream f(target_out);
        f << out;
        if (!f.good()) {
          LogLine(log, spdlog::level::err) << "target: --out " << target_out << ": cannot write\n";
          return 2;
        }
      }
      return 0;
    }
#endif
    if (solve->parsed()) {
      std::vector<double> x0;
      std::string err;
      if (!parse_doubles(x0_text, x0, &err)) {
        LogLine(log, spdlog::level::err) << "solve: " << err << "\n";
        return 2;
      }
      liftmpc::OcpDefinition solve_with;
      if (!set_text.empty() || !solve_def.empty()) {
#ifdef LIFTMPC_CLIENT_CLOSED_LOOP
        if (set_text.empty() || solve_def.empty()) {
          LogLine(log, spdlog::level::err) << "solve: --set and --definition go together (the names come from the "
                       "definition)\n";
          return 2;
        }
        if (!load_with_targets(solve_def, set_text, "", &solve_with, &err)) {
          LogLine(log, spdlog::level::err) << "solve: " << err << "\n";
          return 2;
        }
#endif
      }
      lc::Client c(domain, opts);
      liftmpc::StateEstimate est;
      est.ocp_id = ocp_id;
      est.sequence = seq_opt->count() ? seq : c.next_sequence(ocp_id);
      est.stamp_ns = std::chrono::duration_cast<std::chrono::nanoseconds>(
                         std::chrono::system_clock::now().time_since_epoch()).count();
      est.x0 = x0;
      if (!set_text.empty()) {  // the new references (all stages) and, for the delta robot, p_ref
        liftmpc::client::copy_references(solve_with, &est);
      }
      const liftmpc::RtiSolution sol = c.solve(est, timeout);
      std::cout << liftmpc::to_json(sol) << std::endl;
      return sol.status == liftmpc::SolveStatus::SUCCESS ? 0 : 1;
    }
    if (watch->parsed()) {
      std::signal(SIGINT, on_signal);
      std::signal(SIGTERM, on_signal);
      lc::Client c(domain, opts);
      std::mutex mu;
      std::atomic<int> received{0};
      if (watch_format == "csv")
        std::cout << "ocp_id,sequence,stamp_ns,status,feedback_us,preparation_us,qp_iterations,cost,u0" << std::endl;
      if (watch_format == "table")
        std::cout << "ocp_id               sequence  status             feedback_us  preparation_us  qp_it  u0"
                  << std::endl;
      auto sub = c.subscribe(ocp_id, [&](const liftmpc::RtiSolution& s) {
        std::lock_guard<std::mutex> lk(mu);
        // --count N prints exactly N: solutions that arrive together (a burst after
        // a repair) must not overshoot before the loop below sees the count.
        if (watch_count > 0 && received.load() >= watch_count) return;
        if (watch_format == "json") {
          std::cout << liftmpc::to_json(s, -1) << std::endl;
        } else {
          std::ostringstream u0;
          u0.precision(watch_format == "csv" ? 17 : 5);
          for (std::size_t i = 0; i < s.u0.size(); ++i) u0 << (i ? (watch_format == "csv" ? ";" : " ") : "") << s.u0[i];
          char buf[256];
          if (watch_format == "csv") {
            std::cout << s.ocp_id << ',' << s.sequence << ',' << s.stamp_ns << ',' << liftmpc::to_string(s.status)
                      << ',' << s.stats.feedback_us << ',' << s.stats.preparation_us << ',' << s.stats.qp_iterations
                      << ',' << s.stats.cost << ',' << u0.str() << std::endl;
          } else {
            std::snprintf(buf, sizeof buf, "%-20s %9llu  %-17s %12.1f %15.1f %6d  ", s.ocp_id.c_str(),
                          static_cast<unsigned long long>(s.sequence), liftmpc::to_string(s.status),
                          s.stats.feedback_us, s.stats.preparation_us, s.stats.qp_iterations);
            std::cout << buf << u0.str() << (s.message.empty() ? "" : "  " + s.message) << std::endl;
          }
        }
        ++received;
      });
      LogLine(log, spdlog::level::info) << "[watch] domain " << domain << ", OCP " << (ocp_id.empty() ? "(all)" : ocp_id)
                << ": waiting for solutions (Ctrl-C stops)" << std::endl;
      // First the service (at most --timeout-ms; discovery on a loaded host can take
      // seconds), then --seconds of watching.
      bool matched = false;
      const auto wait_end = std::chrono::steady_clock::now() + timeout;
      // service_matched(): the solution reader matched (watch sends nothing, creates no writer).
      while (!(matched = c.service_matched()) && !g_stop.load() && std::chrono::steady_clock::now() < wait_end)
        std::this_thread::sleep_for(std::chrono::milliseconds(20));
      if (!matched && !g_stop.load())
        LogLine(log, spdlog::level::warn) << "[watch] no liftmpc-service matched on domain " << domain << " (transport "
                  << transport << ") within " << timeout_ms
                  << " ms: is it running, on the same domain and transport? (still watching)" << std::endl;
      const auto t0 = std::chrono::steady_clock::now();
      const auto elapsed = [&] { return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count(); };
      while (!g_stop.load()) {
        if (watch_count > 0 && received.load() >= watch_count) break;
        if (watch_seconds > 0 && elapsed() > watch_seconds) break;
        std::this_thread::sleep_for(std::chrono::milliseconds(20));
      }
      sub.cancel();
      const int n = received.load();
      LogLine(log, spdlog::level::info) << "[watch] " << n << " solutions in " << elapsed() << " s" << std::endl;
      if (n == 0 && !matched && !c.service_matched()) return 1;  // warned above
      if (n == 0) {
        LogLine(log, spdlog::level::warn) << "[watch] no solution"
                  << (ocp_id.empty() ? std::string(" of any OCP") : " for OCP '" + ocp_id + "'")
                  << " arrived. watch shows the answers to estimates that some client sends: is the OCP "
                     "defined (liftmpc-client define) and driven (solve, closed-loop, a controller)?"
                  << std::endl;
        return 1;
      }
      return 0;
    }
    if (remove->parsed()) {
      lc::Client c(domain, opts);
      const liftmpc::OcpStatus st = c.remove(ocp_id, timeout);
      std::cout << liftmpc::to_json(st) << std::endl;
      if (st.code == liftmpc::OcpStatusCode::REMOVED && !st.message.empty())
        LogLine(log, spdlog::level::warn) << "remove: " << st.message << std::endl;
      return st.code == liftmpc::OcpStatusCode::REMOVED ? 0 : 1;
    }
    if (list->parsed() || stats->parsed()) {
      lc::Client c(domain, opts);
      const std::vector<liftmpc::ServiceDiagnostics> services = c.diagnostics(timeout);
      const char* what = list->parsed() ? "list" : "stats";
      if (services.empty()) {
        LogLine(log, spdlog::level::warn) << what << ": no liftmpc-service published diagnostics on domain "
                  << domain << " (transport " << transport << ") within " << timeout_ms
                  << " ms: is one running (with --diagnostics-period > 0), on the same domain and transport?"
                  << std::endl;
        return 1;
      }
      if (stats->parsed() && !ocp_id.empty() && !liftmpc::cli::has_ocp(services, ocp_id)) {
        LogLine(log, spdlog::level::warn) << "stats: no running service has an OCP '" << ocp_id << "' ("
                  << services.size() << " service(s) seen; liftmpc-client list shows their OCPs)" << std::endl;
        return 1;
      }
      if (diag_format == "json") {
        for (const auto& s : services) std::cout << liftmpc::to_json(s, -1) << "\n";
      } else {
        std::cout << (list->parsed() ? liftmpc::cli::format_list(services)
                                     : liftmpc::cli::format_stats(services, ocp_id));
      }
      std::cout << std::flush;
      return 0;
    }
    if (top->parsed()) {
      std::signal(SIGINT, on_signal);
      std::signal(SIGTERM, on_signal);
      const bool clear = !top_no_clear && isatty(STDOUT_FILENO);
      lc::Client c(domain, opts);
      std::mutex mu;
      std::map<std::string, liftmpc::ServiceDiagnostics> latest;  // by service
      bool dirty = false;
      auto sub = c.subscribe_diagnostics([&](const liftmpc::ServiceDiagnostics& d) {
        std::lock_guard<std::mutex> lk(mu);
        latest[d.service_name] = d;
        dirty = true;
      });
      const auto t0 = std::chrono::steady_clock::now();
      const auto elapsed = [&] { return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count(); };
      int views = 0;
      bool warned = false;
      while (!g_stop.load()) {
        if (top_count > 0 && views >= top_count) break;
        if (top_seconds > 0 && elapsed() > top_seconds) break;
        std::vector<liftmpc::ServiceDiagnostics> services;
        {
          std::lock_guard<std::mutex> lk(mu);
          if (dirty) {
            for (const auto& [name, d] : latest) services.push_back(d);
            dirty = false;
          }
        }
        if (!services.empty()) {
          const std::time_t now = std::time(nullptr);
          char stamp[32];
          std::strftime(stamp, sizeof stamp, "%Y-%m-%dT%H:%M:%SZ", std::gmtime(&now));
          std::cout << (clear ? "\033[H\033[2J" : "") << "liftmpc-client top: domain " << domain << ", "
                    << services.size() << " service(s), " << stamp << "\n"
                    << liftmpc::cli::format_stats(services, ocp_id) << (clear ? "" : "\n") << std::flush;
          ++views;
        } else if (!warned && elapsed() * 1000 > timeout_ms) {
          LogLine(log, spdlog::level::warn) << "top: no diagnostics within " << timeout_ms
                    << " ms on domain " << domain << " (still waiting)" << std::endl;
          warned = true;
        }
        std::this_thread::sleep_for(std::chrono::milliseconds(50));
      }
      sub.cancel();
      return views > 0 ? 0 : 1;
    }
#ifdef LIFTMPC_CLIENT_CLOSED_LOOP
    if (closed->parsed()) {
      cl.scheme = parse_scheme(scheme);
      cl.timeout_ms = timeout_ms;
      cl.duration_given = duration_opt->count() > 0;
      lc::Client c(domain, opts);
      return liftmpc::cli::run_closed_loop(c, cl);
    }
#endif
  } catch (const lc::TimeoutError& e) {
    LogLine(log, spdlog::level::err) << "timeout: " << e.what() << "\n";
    return 1;
  } catch (const CLI::Error& e) {
    LogLine(log, spdlog::level::err) << e.what() << "\n";
    return 2;
  } catch (const std::exception& e) {
    LogLine(log, spdlog::level::err) << e.what() << "\n";
    return 1;
  }
  return 2;
}
