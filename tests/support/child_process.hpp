// The one launcher of child processes for tests and benchmarks (fork + exec of a
// real binary): start, stop (a signal, then SIGKILL after a timeout), wait, and
// stdout/stderr capture into a log file. Used by tests/client, tests/dds and
// `liftmpc-bench dds`.
//
// Thread safety: a ChildProcess is used by one thread at a time (it owns the pid
// and reaps it); different objects are independent.
#pragma once

#include <sys/types.h>

#include <chrono>
#include <csignal>
#include <string>
#include <vector>

namespace liftmpc::support {

struct ChildOptions {
  /// Where the child's stdout / stderr go: "" = inherited from this process,
  /// otherwise a file (created; truncated unless `append`), e.g. "/dev/null".
  std::string stdout_path;
  std::string stderr_path;
  bool append = false;
  /// Look argv[0] up in PATH (execvp) instead of using it as a path (execv).
  bool search_path = false;
};

class ChildProcess {
 public:
  ChildProcess() = default;
  /// Starts argv (see start()).
  ChildProcess(const std::vector<std::string>& argv, const ChildOptions& options);
  /// Starts argv with stdout and stderr both to `log_path` (truncated).
  ChildProcess(const std::vector<std::string>& argv, const std::string& log_path);
  /// A child still running is stopped with stop() (SIGINT, SIGKILL after 10 s).
  ~ChildProcess();
  ChildProcess(const ChildProcess&) = delete;
  ChildProcess& operator=(const ChildProcess&) = delete;

  /// fork + exec. Throws std::runtime_error when fork fails or a child is
  /// already running; an exec failure shows as exit code 127.
  void start(const std::vector<std::string>& argv, const ChildOptions& options = {});

  /// Sends `sig`, waits up to `timeout` for the exit, then SIGKILL. Returns the
  /// exit code, or -1 when it had to be killed or died from a signal; after the
  /// child is gone (or was never started) returns the last exit code.
  int stop(std::chrono::milliseconds timeout = std::chrono::seconds(10), int sig = SIGINT);
  /// SIGKILL and reap.
  void kill();
  /// Blocks until the child exits; returns its exit code (-1 for a signal).
  int wait();
  /// Waits up to `timeout`; true when the child has exited (exit_code() is set).
  bool wait_for(std::chrono::milliseconds timeout);

  /// Started and not yet reaped (reaps the child if it exited meanwhile).
  bool running();
  pid_t pid() const { return pid_; }
  /// Exit code of the reaped child: 0..255, or -1 (signal, or not exited yet).
  int exit_code() const { return exit_code_; }
  /// Raw waitpid() status of the reaped child (0 before).
  int wait_status() const { return status_; }
  /// stop() had to send SIGKILL.
  bool killed() const { return killed_; }

 private:
  void reaped(int status);
  pid_t pid_ = -1;
  int status_ = 0;
  int exit_code_ = -1;
  bool killed_ = false;
};

/// A fresh empty file /tmp/<prefix>XXXXXX (mkstemp); throws on failure.
std::string temp_file(const std::string& prefix);
/// The whole file ("" if it cannot be read).
std::string read_file(const std::string& path);

struct CommandResult {
  int exit_code = -1;
  std::string out;  ///< stdout
};
/// Runs a shell command line (popen); captures stdout (stderr is inherited).
CommandResult run_command(const std::string& command_line);

}  // namespace liftmpc::support
