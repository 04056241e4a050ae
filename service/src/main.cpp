// liftmpc-service: serves liftmpc OCPs over Fast DDS (docs/dds.md).
//
//   liftmpc-service [--domain D] [--profile FILE.xml] [--participant-profile NAME]
//                   [--transport both|shm|udp|profile] [--threads N] [--stats-period S]
//                   [--depth K] [--inline-limit-us T] [--queue Q]
//
// Stops cleanly on SIGINT / SIGTERM. Log lines go to stderr.
// Exit codes: 0 stopped by SIGINT / SIGTERM (or --help, --version), 1 could not start
// (participant, profile, endpoints: the message says why), 2 usage error (bad option).
#include <CLI/CLI.hpp>

#include <csignal>
#include <cstdio>
#include <ctime>
#include <iostream>
#include <pthread.h>

#include "liftmpc/service/service.hpp"
#include "liftmpc/version.hpp"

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
  app.add_option("--stats-period", stats_period, "seconds between statistics lines (0 = none)")
      ->check(CLI::Range(0.0, 86400.0));
  app.add_option("--depth", opts.participant.history_depth, "KEEP_LAST depth per OCP of estimates/solutions")
      ->check(CLI::Range(1, 10000));
  app.add_option("--inline-limit-us", opts.inline_feedback_limit_us,
                 "run feedback in the DDS listener thread when the last one took less (0 = never)")
      ->check(CLI::Range(0.0, 1e9));
  app.add_option("--queue", opts.queue_capacity, "pending estimates per OCP before NOT_READY answers")
      ->check(CLI::Range(1, 100000));
  app.add_option("--worker-nice", opts.worker_nice,
                 "nice value of the worker threads (preparation yields to the DDS threads; 0 = unchanged)")
      ->check(CLI::Range(0, 19));
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    const int rc = app.exit(e);  // prints --help / --version, or the error and a hint
    return rc == 0 ? 0 : 2;      // usage errors: exit code 2 (CLI11's own codes vary)
  }
  liftmpc::dds::parse_transport(transport, &opts.participant.transport);

  // Block the stop signals in every thread (the workers and Fast DDS's threads
  // inherit the mask); the main thread waits for them with sigtimedwait.
  sigset_t stop_signals;
  sigemptyset(&stop_signals);
  sigaddset(&stop_signals, SIGINT);
  sigaddset(&stop_signals, SIGTERM);
  pthread_sigmask(SIG_BLOCK, &stop_signals, nullptr);

  std::string error;
  std::unique_ptr<liftmpc::service::Service> service;
  try {
    service = liftmpc::service::Service::create(opts, &error);
  } catch (const std::exception& e) {
    error = e.what();
  }
  if (!service) {
    std::cerr << "[liftmpc-service] error: " << error << std::endl;
    return 1;
  }
  std::cerr << "[liftmpc-service] ready: " << service->describe() << std::endl;

  std::vector<liftmpc::service::OcpStatistics> previous;
  for (;;) {
    timespec timeout{};
    const double period = stats_period > 0 ? stats_period : 3600.0;
    timeout.tv_sec = static_cast<time_t>(period);
    timeout.tv_nsec = static_cast<long>((period - static_cast<double>(timeout.tv_sec)) * 1e9);
    siginfo_t info;
    const int sig = sigtimedwait(&stop_signals, &info, &timeout);
    if (sig == SIGINT || sig == SIGTERM) {
      std::cerr << "[liftmpc-service] " << (sig == SIGINT ? "SIGINT" : "SIGTERM") << ": shutting down" << std::endl;
      break;
    }
    if (stats_period > 0) {
      try {
        std::cerr << service->statistics_report(&previous) << std::endl;
        previous = service->statistics();
      } catch (...) {
      }
    }
  }
  service.reset();
  std::cerr << "[liftmpc-service] stopped" << std::endl;
  return 0;
}
