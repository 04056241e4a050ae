// liftmpc-service: serves liftmpc OCPs over Fast DDS (docs/dds.md).
//
//   liftmpc-service [--domain D] [--profile FILE.xml] [--participant-profile NAME]
//                   [--transport both|shm|udp|profile] [--threads N] [--stats-period S]
//                   [--depth K] [--inline-limit-us T] [--queue Q] [--definitions DIR]
//                   [--max-wait-ms W] [--admission reject|warn|off] [--memory-budget-mb M] [--worker-nice N]
//                   [--native-code on|off]
//                   [--diagnostics-period S] [--log-level L] [--ros2-names]
//                   [--name NAME] [--group-lease-ms L] [--group-settle-ms S]
//
// Stops cleanly on SIGINT / SIGTERM. Log lines go to stderr through spdlog, each with
// an ISO 8601 UTC timestamp and a level (--log-level; logging.hpp). Statistics lines every
// --stats-period seconds when something changed (an OCP's samples or errors, the set
// of OCPs), and at once on SIGUSR1.
// --definitions DIR: every DIR/*.json (sorted by name) is read and validated before
// anything starts (all errors, each "FILE: field: reason"), then defined through the
// definition topic like a client's, by a client participant that lives as long as
// the service; "ready" is logged once every one is ACCEPTED.
// Exit codes: 0 stopped by SIGINT / SIGTERM (or --help, --version), 1 could not start
// (participant, profile, endpoints, a startup definition not accepted: the message
// says why), 2 usage error (bad option, an invalid --definitions file).
#include <CLI/CLI.hpp>

#include <algorithm>
#include <chrono>
#include <csignal>
#include <cstdio>
#include <ctime>
#include <filesystem>
#include <iostream>
#include <map>
#include <malloc.h>
#include <pthread.h>
#include <sstream>

#include "liftmpc/client.hpp"
#include "liftmpc/json.hpp"
#include "liftmpc/ocp_validate.hpp"
#include "liftmpc/service/service.hpp"
#include "liftmpc/version.hpp"
#include "logging.hpp"

namespace {

/// True when the OCPs, or the samples / errors of one, differ.
bool statistics_changed(const std::vector<liftmpc::service::OcpStatistics>& now,
                        const std::vector<liftmpc::service::OcpStatistics>& before) {
  if (now.size() != before.size()) return true;
  for (const auto& o : now) {
    const auto it = std::find_if(before.begin(), before.end(), [&](const auto& b) { return b.ocp_id == o.ocp_id; });
    if (it == before.end() || it->samples != o.samples || it->errors != o.errors) return true;
  }
  return false;
}

struct StartupDefinition {
  std::string file;
  liftmpc::OcpDefinition def;
};

/// Reads and validates every *.json file of `dir` (sorted by name) with the service's
/// validation (check_ocp). Appends every error as "FILE: field: reason".
std::vector<StartupDefinition> load_definitions(const std::string& dir, std::vector<std::string>* errors) {
  namespace fs = std::filesystem;
  std::vector<fs::path> files;
  std::error_code ec;
  for (fs::directory_iterator it(dir, ec), end; !ec && it != end; it.increment(ec))
    if (it->path().extension() == ".json" && it->is_regular_file()) files.push_back(it->path());
  if (ec) {
    errors->push_back("--definitions: " + dir + ": " + ec.message());
    return {};
  }
  std::sort(files.begin(), files.end());
  std::vector<StartupDefinition> out;
  std::map<std::string, std::string> first_file_of_id;
  for (const fs::path& f : files) {
    const std::string name = f.string();
    std::string text, err;
    liftmpc::OcpDefinition def;
    if (!liftmpc::read_text_file(name, &text, &err) || !liftmpc::from_json(text, def, &err)) {
      errors->push_back(name + ": " + err);
      continue;
    }
    const liftmpc::OcpCheck check = liftmpc::check_ocp(def);
    for (const auto& e : check.errors) errors->push_back(name + ": " + e.field + ": " + e.reason);
    if (!check.errors.empty()) continue;
    if (!check.ok()) {
      errors->push_back(name + ": model: '" + def.model + "' could not be created");
      continue;
    }
    auto [it, inserted] = first_file_of_id.emplace(def.id, name);
    if (!inserted) {
      errors->push_back(name + ": id: '" + def.id + "' is also defined by " + it->second);
      continue;
    }
    out.push_back({name, std::move(def)});
  }
  return out;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"liftmpc-service: fast NMPC (RTI with lifted collocation integrators) over Fast DDS",
               "liftmpc-service"};
  app.set_version_flag("--version", liftmpc::version_line("liftmpc-service"), "print the version and exit");
  app.option_defaults()->always_capture_default();
  app.footer("Stops cleanly on SIGINT / SIGTERM. Exit codes: 0 stopped (or --help / --version), "
             "1 could not start (the message says why), 2 usage error. Options: docs/dds.md.");
  liftmpc::service::ServiceOptions opts;
  std::string transport = "both";
  double stats_period = 10.0;
  app.add_option("--domain", opts.participant.domain_id, "DDS domain id (0..232)")->check(CLI::Range(0, 232));
  app.add_option("--profile", opts.participant.profile_file, "Fast DDS XML profile file (default: none)")->check(CLI::ExistingFile);
  app.add_option("--participant-profile", opts.participant.participant_profile,
                 "participant profile name in --profile (default: the file's default profile)");
  app.add_option("--transport", transport,
                 "both | shm | udp (loopback only) | profile (as the XML profile / Fast DDS defaults say)")
      ->check(CLI::IsMember({"both", "shm", "udp", "profile"}));
  app.add_option("--threads", opts.threads, "worker threads (0 = max(2, hardware threads))")->check(CLI::Range(0, 256));
  app.add_option("--stats-period", stats_period,
                 "seconds between statistics lines, printed only when something changed (0 = none; "
                 "SIGUSR1 prints them at once)")
      ->check(CLI::Range(0.0, 86400.0));
  app.add_option("--diagnostics-period", opts.diagnostics_period_s,
                 "seconds between samples on the liftmpc/diagnostics topic (per OCP rates and latencies, CPU, "
                 "memory; liftmpc-client list / stats / top; 0 = none)")
      ->check(CLI::Range(0.0, 86400.0));
  app.add_option("--depth", opts.participant.history_depth, "KEEP_LAST depth per OCP of estimates/solutions")
      ->check(CLI::Range(1, 10000));
  app.add_option("--inline-limit-us", opts.inline_feedback_limit_us,
                 "run feedback in the DDS listener thread when the last one took less (0 = never)")
      ->check(CLI::Range(0.0, 1e9));
  app.add_option("--queue", opts.queue_capacity, "pending estimates per OCP before OVERLOADED answers")
      ->check(CLI::Range(1, 100000));
  app.add_option("--worker-nice", opts.worker_nice,
                 "added to the nice value of the worker threads (preparation yields to the DDS threads; 0 = unchanged)")
      ->check(CLI::Range(0, 19));
  bool ros2_names = false;
  app.add_flag("--ros2-names", ros2_names,
               "ROS 2 topic and type names (rt/liftmpc/..., liftmpc::msg::dds_::X_; docs/dds.md, \"Naming\"): only "
               "clients with the same option match");
  std::string definitions_dir;
  app.add_option("--definitions", definitions_dir,
                 "define the OCPs of every DIR/*.json at start, validated first (default: none)")
      ->type_name("DIR")
      ->check(CLI::ExistingDirectory);
  app.add_option("--max-wait-ms", opts.max_wait_ms,
                 "queued estimates older than this are answered OVERLOADED (0 = no limit)")
      ->check(CLI::Range(0.0, 1e7));
  std::string admission = "reject";
  app.add_option("--admission", admission,
                 "a definition of a new id while the measured load (rate x solver time of the OCPs) exceeds the "
                 "workers that can run at once, or estimates were answered OVERLOADED in the last second, or whose "
                 "own step (measured at set-up) does not fit its declared sample_period next to the others: reject "
                 "(REJECTED naming the load), warn (accepted, the status and the log say so), off (accepted); "
                 "docs/dds.md, \"Admission\"")
      ->check(CLI::IsMember({"reject", "warn", "off"}));
  std::string native_code = "on";
  app.add_option("--native-code", native_code,
                 "on: the tapes of models carried in definitions are translated into x86-64 machine code at "
                 "definition time (where the system allows it); off: they run in the interpreter (bit for bit the "
                 "same results, slower; for systems that forbid generated code); docs/models.md")
      ->check(CLI::IsMember({"on", "off"}));
  app.add_option("--retire-ms", opts.retire_after_ms,
                 "the DDS writer instances of an id without an OCP are unregistered this long after its "
                 "REMOVED status, final REJECTED status or UNKNOWN_OCP answer (Fast DDS keeps per-instance memory until then; "
                 ">= 1000: four heartbeats of the service's writers)")
      ->check(CLI::Range(1000.0, 1e8));
  app.add_option("--max-ids", opts.max_ids,
                 "ids each of the service's readers (estimate, definition, removal) keeps for live writers at "
                 "once (Fast DDS holds ~0.3 KB per id and reader until the writer unregisters it); beyond, "
                 "samples of new ids are dropped and logged; 0 = unlimited")
      ->check(CLI::Range(0, 100000000));
  app.add_option("--name", opts.name,
                 "this service's name in the group of services of the domain (unique; default: <host>-<pid>; "
                 "docs/scale-out.md)");
  app.add_option("--group-lease-ms", opts.group_lease_ms,
                 "liveliness lease of the group announcement: a killed service's OCPs are taken over this long "
                 "after its last assertion")
      ->check(CLI::Range(10.0, 3.6e6));
  app.add_option("--capacity", opts.capacity,
                 "the most OCPs this service serves as primary (0: no limit); announced to the group, which places "
                 "a definition on the best-scoring service with capacity left (docs/scale-out.md)")
      ->check(CLI::Range(0, 1000000));
  app.add_option("--solution-lease-ms", opts.solution_lease_ms,
                 "liveliness lease (MANUAL_BY_TOPIC) offered by the EXCLUSIVE solution writers: clients switch "
                 "to a hot standby's answers this long after the primary's last assertion; readers must request "
                 "at least this lease (liftmpc::client: 25 ms)")
      ->check(CLI::Range(1.0, 3.6e6));
  app.add_option("--group-settle-ms", opts.group_settle_ms,
                 "listen this long after start before serving (learn the group first)")
      ->check(CLI::Range(0.0, 600000.0));
  double budget_mb = -1;
  app.add_option("--memory-budget-mb", budget_mb,
                 "total estimated solver memory of all OCPs in MB; definitions beyond it are REJECTED "
                 "(default: half of the machine's or cgroup's memory; 0 = unlimited)")
      ->check(CLI::Range(-1.0, 1e9));
  std::string log_level = "info";
  app.add_option("--log-level", log_level,
                 std::string("least severe level logged: ") + liftmpc::service::kLogLevelNames +
                     " (info: definitions, removals, statistics; debug: also the options and Fast DDS warnings "
                     "and infos)")
      ->check([](const std::string& v) {
        spdlog::level::level_enum l;
        return liftmpc::service::parse_log_level(v, &l)
                   ? std::string()
                   : "unknown level '" + v + "' (expected " + liftmpc::service::kLogLevelNames + ")";
      });
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    const int rc = app.exit(e);  // prints --help / --version, or the error and a hint
    return rc == 0 ? 0 : 2;      // usage errors: exit code 2 (CLI11's own codes vary)
  }
  spdlog::level::level_enum level = spdlog::level::info;
  liftmpc::service::parse_log_level(log_level, &level);
  const std::shared_ptr<spdlog::logger> log = liftmpc::service::make_logger("liftmpc-service", level);
  liftmpc::service::install_fastdds_consumer(log);
  opts.log = [log](const std::string& line) { liftmpc::service::log_line(*log, line); };
  // Shuts Fast DDS's log thread down on every return below.
  struct FastDdsLogStop {
    ~FastDdsLogStop() { liftmpc::service::shutdown_fastdds_log(); }
  } fastdds_log_stop;
  log->debug("options: domain {}, transport {}, profile '{}', threads {}, queue {}, depth {}, inline limit {} us, "
             "max wait {} ms, admission {}, memory budget {} MB (-1: default), worker nice {}, stats period {} s, diagnostics period {} s, "
             "definitions '{}'",
             opts.participant.domain_id, transport, opts.participant.profile_file, opts.threads, opts.queue_capacity,
             opts.participant.history_depth, opts.inline_feedback_limit_us, opts.max_wait_ms, admission, budget_mb,
             opts.worker_nice, stats_period, opts.diagnostics_period_s, definitions_dir);
  if (budget_mb >= 0) opts.memory_budget_bytes = budget_mb * 1048576.0;
  liftmpc::service::parse_admission(admission, &opts.admission);
  opts.native_code = native_code == "on";
  // Large blocks (an oversized sample, a removed OCP's solver) always come from
  // their own mappings and go back to the kernel when freed (glibc would
  // otherwise raise the threshold after the first such free and keep them).
  mallopt(M_MMAP_THRESHOLD, 256 * 1024);
  mallopt(M_TRIM_THRESHOLD, 1024 * 1024);
  liftmpc::dds::parse_transport(transport, &opts.participant.transport);
  if (ros2_names) opts.participant.naming = liftmpc::dds::Naming::ROS2;

  // Block the stop signals in every thread (the workers and Fast DDS's threads
  // inherit the mask); the main thread waits for them with sigtimedwait.
  sigset_t stop_signals;
  sigemptyset(&stop_signals);
  sigaddset(&stop_signals, SIGINT);
  sigaddset(&stop_signals, SIGTERM);
  sigaddset(&stop_signals, SIGUSR1);  // statistics on request
  pthread_sigmask(SIG_BLOCK, &stop_signals, nullptr);

  std::vector<StartupDefinition> startup;
  if (!definitions_dir.empty()) {
    std::vector<std::string> errors;
    startup = load_definitions(definitions_dir, &errors);
    if (!errors.empty()) {
      for (const std::string& e : errors) log->error("{}", e);
      log->error("--definitions {}: {} error(s); nothing started", definitions_dir, errors.size());
      return 2;
    }
    if (startup.empty())
      log->warn("--definitions {}: no *.json files", definitions_dir);
  }

  std::string error;
  std::unique_ptr<liftmpc::service::Service> service;
  try {
    service = liftmpc::service::Service::create(opts, &error);
  } catch (const std::exception& e) {
    error = e.what();
  }
  if (!service) {
    log->error("{}", error);
    return 1;
  }
  // Startup definitions go through the definition topic like any client's; the
  // definer outlives the service (its writer going away would dispose them).
  std::unique_ptr<liftmpc::client::Client> definer;
  if (!startup.empty()) {
    bool failed = false;
    try {
      liftmpc::client::ClientOptions co;
      co.profile_file = opts.participant.profile_file;
      co.transport = liftmpc::client::parse_transport(transport);
      co.participant_name = "liftmpc-service-definitions";
      co.ros2_names = ros2_names;
      definer = std::make_unique<liftmpc::client::Client>(opts.participant.domain_id, co);
      for (const StartupDefinition& sd : startup) {
        const liftmpc::OcpStatus st = definer->define(sd.def, std::chrono::seconds(30));
        log->log(st.code == liftmpc::OcpStatusCode::ACCEPTED ? spdlog::level::info : spdlog::level::err,
                 "definitions: {}: ocp '{}' {}{}", sd.file, sd.def.id, liftmpc::to_string(st.code),
                 st.message.empty() ? "" : ": " + st.message);
        failed = failed || st.code != liftmpc::OcpStatusCode::ACCEPTED;
      }
    } catch (const std::exception& e) {
      log->error("--definitions: {}", e.what());
      failed = true;
    }
    if (failed) {
      log->error("a startup definition was not accepted; stopping");
      service.reset();
      definer.reset();
      return 1;
    }
  }
  log->info("ready: {}{}", service->describe(),
            startup.empty() ? "" : ", " + std::to_string(startup.size()) + " startup definition(s)");

  std::vector<liftmpc::service::OcpStatistics> previous;
  auto last_report = std::chrono::steady_clock::now();  // the time `previous` describes
  for (;;) {
    timespec timeout{};
    const double period = stats_period > 0 ? stats_period : 3600.0;
    timeout.tv_sec = static_cast<time_t>(period);
    timeout.tv_nsec = static_cast<long>((period - static_cast<double>(timeout.tv_sec)) * 1e9);
    siginfo_t info;
    const int sig = sigtimedwait(&stop_signals, &info, &timeout);
    if (sig == SIGINT || sig == SIGTERM) {
      log->info("{}: shutting down", sig == SIGINT ? "SIGINT" : "SIGTERM");
      break;
    }
    const bool requested = sig == SIGUSR1;
    if (requested || stats_period > 0) {
      try {
        std::vector<liftmpc::service::OcpStatistics> now = service->statistics();
        if (requested || statistics_changed(now, previous)) {
          const auto t = std::chrono::steady_clock::now();
          const double interval_s = std::chrono::duration<double>(t - last_report).count();
          // One log line per report line (each with its timestamp and level).
          std::istringstream report(service->statistics_report(&previous, interval_s) +
                                    (requested ? " (SIGUSR1)" : ""));
          for (std::string line; std::getline(report, line);) log->info("{}", line);
          previous = std::move(now);
          last_report = t;
        }
      } catch (...) {
      }
    }
  }
  service.reset();
  definer.reset();
  log->info("stopped");
  return 0;
}
