// Child processes of the benchmarks (liftmpc-service, the echo process of `dds`):
// where the binaries are, and starting them with the one launcher of tests and
// benchmarks (tests/support/child_process.hpp).
#pragma once

#include <unistd.h>

#include <string>
#include <vector>

#include "child_process.hpp"

namespace liftmpc::bench {

/// This executable's path (/proc/self/exe), "" when unknown.
inline std::string self_exe() {
  char buf[4096];
  const ssize_t n = readlink("/proc/self/exe", buf, sizeof buf - 1);
  if (n <= 0) return {};
  buf[n] = 0;
  return buf;
}

/// The liftmpc-service to start: `given` when not empty, else the one of this build
/// tree (../service/) or next to liftmpc-bench (an install), else "liftmpc-service"
/// (looked up in PATH by start_child).
inline std::string find_service(const std::string& given) {
  if (!given.empty()) return given;
  const std::string exe = self_exe();
  const std::string dir = exe.empty() ? "." : exe.substr(0, exe.rfind('/'));
  for (const std::string& c : {dir + "/../service/liftmpc-service", dir + "/liftmpc-service"})
    if (access(c.c_str(), X_OK) == 0) return c;
  return "liftmpc-service";
}

/// Starts argv (argv[0] looked up in PATH when it is not a path). `log`: stdout and
/// stderr to this file (truncated); "" = stdout inherited, stderr to /dev/null
/// (a quiet child).
inline void start_child(support::ChildProcess& child, const std::vector<std::string>& argv,
                        const std::string& log = "") {
  support::ChildOptions o;
  if (log.empty()) {
    o.stderr_path = "/dev/null";
  } else {
    o.stdout_path = o.stderr_path = log;
  }
  o.search_path = true;
  child.start(argv, o);
}

}  // namespace liftmpc::bench
