// The shared child-process launcher (tests/support/child_process.hpp) on /bin/sh.
#include <gtest/gtest.h>

#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <stdexcept>
#include <string>
#include <thread>

#include "child_process.hpp"

namespace ls = liftmpc::support;
using namespace std::chrono_literals;

namespace {
bool wait_for_file(const std::string& path, std::chrono::milliseconds timeout) {
  const auto end = std::chrono::steady_clock::now() + timeout;
  while (access(path.c_str(), F_OK) != 0) {
    if (std::chrono::steady_clock::now() > end) return false;
    std::this_thread::sleep_for(5ms);
  }
  return true;
}
}  // namespace

TEST(ChildProcess, WaitsAndCapturesBothStreams) {
  const std::string log = ls::temp_file("liftmpc-launcher-test-");
  ls::ChildProcess p({"/bin/sh", "-c", "echo to-stdout; echo to-stderr >&2; exit 3"}, log);
  EXPECT_EQ(p.wait(), 3);
  EXPECT_FALSE(p.running());
  EXPECT_EQ(p.exit_code(), 3);
  const std::string text = ls::read_file(log);
  EXPECT_NE(text.find("to-stdout"), std::string::npos) << text;
  EXPECT_NE(text.find("to-stderr"), std::string::npos) << text;
  unlink(log.c_str());
}

TEST(ChildProcess, SeparateStreamsAndAppend) {
  const std::string out = ls::temp_file("liftmpc-launcher-out-"), err = ls::temp_file("liftmpc-launcher-err-");
  ls::ChildOptions o;
  o.stdout_path = out;
  o.stderr_path = err;
  o.append = true;
  for (int i = 0; i < 2; ++i) {
    ls::ChildProcess p({"/bin/sh", "-c", "echo o; echo e >&2"}, o);
    EXPECT_EQ(p.wait(), 0);
  }
  EXPECT_EQ(ls::read_file(out), "o\no\n");
  EXPECT_EQ(ls::read_file(err), "e\ne\n");
  unlink(out.c_str());
  unlink(err.c_str());
}

TEST(ChildProcess, StopSendsTheSignalThenKillsAfterTheTimeout) {
  ls::ChildOptions quiet;
  quiet.stdout_path = quiet.stderr_path = "/dev/null";
  // Exits on SIGINT (default action): stopped by the signal, not killed.
  ls::ChildProcess a({"/bin/sleep", "30"}, quiet);
  EXPECT_TRUE(a.running());
  const auto t0 = std::chrono::steady_clock::now();
  EXPECT_EQ(a.stop(10s), -1);  // died from SIGINT: no exit code
  EXPECT_LT(std::chrono::steady_clock::now() - t0, 5s);
  EXPECT_FALSE(a.killed());
  EXPECT_TRUE(WIFSIGNALED(a.wait_status()));
  EXPECT_EQ(WTERMSIG(a.wait_status()), SIGINT);
  // Handles SIGTERM and exits 0: stop(SIGTERM) returns its exit code.
  // The shells create a file once their trap is installed: a fixed sleep for that was a race
  // (under load the shell had not run `trap` yet, and the signal's default action killed it).
  const std::string ready_b = ls::temp_file("liftmpc-launcher-ready-");
  unlink(ready_b.c_str());
  ls::ChildProcess b({"/bin/sh", "-c", "trap 'exit 0' TERM; : > " + ready_b + "; while :; do sleep 0.05; done"}, quiet);
  ASSERT_TRUE(wait_for_file(ready_b, 30s)) << "the shell never installed its trap";
  EXPECT_EQ(b.stop(10s, SIGTERM), 0);
  EXPECT_FALSE(b.killed());
  // Ignores SIGINT: SIGKILL after the timeout.
  const std::string ready_c = ls::temp_file("liftmpc-launcher-ready-");
  unlink(ready_c.c_str());
  ls::ChildProcess c({"/bin/sh", "-c", "trap '' INT; : > " + ready_c + "; while :; do sleep 0.05; done"}, quiet);
  ASSERT_TRUE(wait_for_file(ready_c, 30s)) << "the shell never installed its trap";
  EXPECT_EQ(c.stop(300ms), -1);
  EXPECT_TRUE(c.killed());
  EXPECT_FALSE(c.running());
  unlink(ready_b.c_str());
  unlink(ready_c.c_str());
}

TEST(ChildProcess, ExecFailureIs127AndPathSearch) {
  ls::ChildProcess missing({"/nonexistent/liftmpc-no-such-binary"}, ls::ChildOptions{});
  EXPECT_EQ(missing.wait(), 127);
  ls::ChildOptions o;
  o.search_path = true;
  ls::ChildProcess found({"true"}, o);
  EXPECT_EQ(found.wait(), 0);
  ls::ChildProcess not_searched({"true"}, ls::ChildOptions{});
  EXPECT_EQ(not_searched.wait(), 127);
}

TEST(ChildProcess, WaitForTimesOutOnARunningChild) {
  ls::ChildProcess p({"/bin/sleep", "30"}, ls::ChildOptions{});
  EXPECT_FALSE(p.wait_for(50ms));
  EXPECT_TRUE(p.running());
  EXPECT_THROW(p.start({"/bin/true"}, ls::ChildOptions{}), std::runtime_error);  // one child at a time
  p.kill();
  EXPECT_FALSE(p.running());
  EXPECT_TRUE(WIFSIGNALED(p.wait_status()));
  EXPECT_EQ(p.exit_code(), -1);
  EXPECT_THROW(p.start({}, ls::ChildOptions{}), std::runtime_error);  // empty argv
  p.start({"/bin/true"}, ls::ChildOptions{});  // reusable after the child is gone
  EXPECT_EQ(p.wait(), 0);
}

TEST(ChildProcess, RunCommandCapturesStdoutAndExitCode) {
  const auto r = ls::run_command("echo hello; exit 4");
  EXPECT_EQ(r.exit_code, 4);
  EXPECT_EQ(r.out, "hello\n");
}
