#include "child_process.hpp"

#include <fcntl.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cerrno>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <sstream>
#include <stdexcept>
#include <thread>

namespace liftmpc::support {

namespace {

// In the child (between fork and exec): redirect `fd` to `path`.
void redirect(int fd, const std::string& path, bool append) {
  if (path.empty()) return;
  const int f = ::open(path.c_str(), O_WRONLY | O_CREAT | (append ? O_APPEND : O_TRUNC), 0644);
  if (f < 0) ::_exit(126);
  ::dup2(f, fd);
  ::close(f);
}

}  // namespace

ChildProcess::ChildProcess(const std::vector<std::string>& argv, const ChildOptions& options) {
  start(argv, options);
}

ChildProcess::ChildProcess(const std::vector<std::string>& argv, const std::string& log_path) {
  ChildOptions o;
  o.stdout_path = o.stderr_path = log_path;
  start(argv, o);
}

ChildProcess::~ChildProcess() { stop(); }

void ChildProcess::start(const std::vector<std::string>& argv, const ChildOptions& options) {
  if (pid_ > 0) throw std::runtime_error("ChildProcess::start: a child is already running");
  if (argv.empty()) throw std::runtime_error("ChildProcess::start: empty argv");
  // Everything the child needs is prepared before fork (no allocation after it).
  std::vector<char*> args;
  for (const auto& a : argv) args.push_back(const_cast<char*>(a.c_str()));
  args.push_back(nullptr);
  const bool same_file = !options.stdout_path.empty() && options.stdout_path == options.stderr_path;
  status_ = 0;
  exit_code_ = -1;
  killed_ = false;
  const pid_t pid = ::fork();
  if (pid < 0) throw std::runtime_error("ChildProcess::start: fork failed");
  if (pid == 0) {
    redirect(1, options.stdout_path, options.append);
    if (same_file)
      ::dup2(1, 2);
    else
      redirect(2, options.stderr_path, options.append);
    if (options.search_path)
      ::execvp(args[0], args.data());
    else
      ::execv(args[0], args.data());
    ::_exit(127);
  }
  pid_ = pid;
}

void ChildProcess::reaped(int status) {
  pid_ = -1;
  status_ = status;
  exit_code_ = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
}

bool ChildProcess::running() {
  if (pid_ <= 0) return false;
  int st = 0;
  if (::waitpid(pid_, &st, WNOHANG) == pid_) {
    reaped(st);
    return false;
  }
  return true;
}

bool ChildProcess::wait_for(std::chrono::milliseconds timeout) {
  const auto deadline = std::chrono::steady_clock::now() + timeout;
  for (;;) {
    if (!running()) return true;
    if (std::chrono::steady_clock::now() >= deadline) return false;
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
}

int ChildProcess::wait() {
  if (pid_ <= 0) return exit_code_;
  int st = 0;
  while (::waitpid(pid_, &st, 0) < 0) {
    if (errno != EINTR) {
      pid_ = -1;
      return exit_code_;
    }
  }
  reaped(st);
  return exit_code_;
}

void ChildProcess::kill() {
  if (pid_ <= 0) return;
  ::kill(pid_, SIGKILL);
  int st = 0;
  ::waitpid(pid_, &st, 0);
  reaped(st);
}

int ChildProcess::stop(std::chrono::milliseconds timeout, int sig) {
  if (pid_ <= 0) return exit_code_;
  ::kill(pid_, sig);
  if (wait_for(timeout)) return exit_code_;
  killed_ = true;
  kill();
  return -1;
}

std::string temp_file(const std::string& prefix) {
  std::string tmpl = "/tmp/" + prefix + "XXXXXX";
  const int fd = ::mkstemp(tmpl.data());
  if (fd < 0) throw std::runtime_error("mkstemp failed for " + tmpl);
  ::close(fd);
  return tmpl;
}

std::string read_file(const std::string& path) {
  std::ifstream f(path);
  std::stringstream s;
  s << f.rdbuf();
  return s.str();
}

CommandResult run_command(const std::string& command_line) {
  CommandResult r;
  FILE* p = ::popen(command_line.c_str(), "r");
  if (!p) return r;
  char buf[4096];
  std::size_t n;
  while ((n = std::fread(buf, 1, sizeof buf, p)) > 0) r.out.append(buf, n);
  const int st = ::pclose(p);
  r.exit_code = WIFEXITED(st) ? WEXITSTATUS(st) : -1;
  return r;
}

}  // namespace liftmpc::support
