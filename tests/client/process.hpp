// Child processes for the client tests: the shared launcher (tests/support/child_process.hpp)
// under the names these tests use.
#pragma once

#include <string>

#include "child_process.hpp"

namespace liftmpc::test {

/// A background process (stdout and stderr to a log file), stopped with SIGINT
/// (then SIGKILL after 10 s) by stop() or when destroyed.
using Process = support::ChildProcess;
using CommandResult = support::CommandResult;

/// Runs a shell command line; captures stdout (stderr goes to the test log).
inline CommandResult run(const std::string& cmd) { return support::run_command(cmd); }
using support::read_file;

}  // namespace liftmpc::test
