// A deleted participant's shared-memory segment stays readable (shm_linger.hpp):
// a listener that had not yet read the last messages of an exited process no
// longer stalls forever (the Fast DDS 2.9 bug behind the ClientFresh flake).
//
// The sequence is deterministic: B (a real liftmpc-client process, listening)
// is stopped with SIGSTOP; A (another liftmpc-client process) starts, announces
// itself on the shared-memory discovery port that B listens on, and exits
// cleanly; then B continues and reads A's announcement. Fast DDS prints every
// failed read as "Error receiving data: ..." at B's --log-level debug.
// Domain ids 190, 191 (lead).
#include <gtest/gtest.h>
#include <signal.h>
#include <sys/stat.h>

#include <algorithm>
#include <chrono>
#include <set>
#include <string>
#include <thread>
#include <vector>

#include "child_process.hpp"
#include "liftmpc/dds/participant.hpp"
#include "liftmpc/dds/shm_linger.hpp"

namespace ls = liftmpc::dds::shm_linger;
using liftmpc::support::ChildOptions;
using liftmpc::support::ChildProcess;
using namespace std::chrono_literals;

namespace {

size_t count_of(const std::string& text, const std::string& what) {
  size_t n = 0;
  for (size_t pos = text.find(what); pos != std::string::npos; pos = text.find(what, pos + what.size())) ++n;
  return n;
}

std::set<std::string> lingering() {
  const auto v = ls::lingering_segments();
  return {v.begin(), v.end()};
}

struct StallRun {
  size_t stall_errors = 0;         // "Error receiving data" lines of B
  std::set<std::string> new_lingering;  // segments lingering after A exited that were not before
  int a_exit = -1;
};

// B listens; stopped; A runs with LIFTMPC_SHM_LINGER_MS=a_linger_ms and exits; B continues.
StallRun run_stopped_listener_sequence(int domain, const std::string& a_linger_ms) {
  const std::string domain_s = std::to_string(domain);
  StallRun r;
  const std::string b_log = liftmpc::support::temp_file("liftmpc_linger_b_");
  ChildOptions bo;
  bo.stdout_path = "/dev/null";
  bo.stderr_path = b_log;
  ChildProcess b({LIFTMPC_CLIENT_PATH, "--domain", domain_s, "--transport", "shm", "--log-level", "debug", "watch",
                  "--ocp", "nosuch", "--seconds", "4"},
                 bo);
  std::this_thread::sleep_for(1500ms);  // B's participant is up and listening
  EXPECT_EQ(::kill(b.pid(), SIGSTOP), 0);
  const auto before = lingering();
  ChildOptions ao;
  ao.stdout_path = "/dev/null";
  ao.stderr_path = "/dev/null";
  ao.search_path = true;
  ChildProcess a({"env", "LIFTMPC_SHM_LINGER_MS=" + a_linger_ms, LIFTMPC_CLIENT_PATH, "--domain", domain_s,
                  "--transport", "shm", "--timeout-ms", "300", "list"},
                 ao);
  r.a_exit = a.wait();  // 1: no diagnostics within 300 ms (no service runs); a clean exit either way
  for (const auto& s : lingering())
    if (!before.count(s)) r.new_lingering.insert(s);
  EXPECT_EQ(::kill(b.pid(), SIGCONT), 0);
  EXPECT_TRUE(b.wait_for(20s)) << "liftmpc-client watch did not exit";
  r.stall_errors = count_of(liftmpc::support::read_file(b_log), "Error receiving data");
  std::remove(b_log.c_str());
  return r;
}

}  // namespace

// With the linger (the default), B reads A's announcement after A exited.
TEST(ShmLinger, ListenerThatReadsAnExitedProcessesMessageLaterDoesNotStall) {
  const StallRun r = run_stopped_listener_sequence(190, "10000");
  EXPECT_EQ(r.a_exit, 1);
  EXPECT_EQ(r.new_lingering.size(), 1u) << "A's segment should linger after A exited";
  EXPECT_EQ(r.stall_errors, 0u) << "B's shared-memory listener stalled on the exited process's message";
}

// The control: without the linger the same sequence stalls B's listener (the
// Fast DDS 2.9 bug). If this ever fails, the installed Fast DDS ignores missing
// segments (eProsima/Fast-DDS PR #3992) and shm_linger can be retired.
TEST(ShmLinger, WithoutTheLingerTheListenerStalls) {
  const StallRun r = run_stopped_listener_sequence(191, "0");
  EXPECT_EQ(r.a_exit, 1);
  EXPECT_TRUE(r.new_lingering.empty());
  EXPECT_GT(r.stall_errors, 1000u) << "expected Fast DDS 2.9's endless 'Error receiving data' loop";
}

// In-process: a deleted Participant's segment lingers with a lock link that
// Fast DDS reads as held; the sweep removes it only after its deadline.
TEST(ShmLinger, DeletedParticipantsSegmentLingersUntilItsDeadline) {
  liftmpc::dds::ParticipantOptions po;
  po.domain_id = 191;
  po.transport = liftmpc::dds::Transport::SHM;
  po.name = "shm-linger-test";
  const auto before_own = ls::own_segments();
  std::string err;
  auto p = liftmpc::dds::Participant::create(po, &err);
  ASSERT_TRUE(p) << err;
  std::vector<std::string> mine;
  for (const auto& s : ls::own_segments())
    if (std::find(before_own.begin(), before_own.end(), s) == before_own.end()) mine.push_back(s);
  ASSERT_EQ(mine.size(), 1u) << "one new shared-memory segment per participant";
  const std::string seg = "/dev/shm/" + mine[0];
  p.reset();
  struct stat st {};
  ASSERT_EQ(::lstat(seg.c_str(), &st), 0) << seg << " should linger";
  ASSERT_EQ(::lstat((seg + "_el").c_str(), &st), 0);
  EXPECT_TRUE(S_ISLNK(st.st_mode));
  EXPECT_EQ(lingering().count(mine[0]), 1u);
  (void)ls::sweep_expired();  // the default deadline (10 s) has not passed
  EXPECT_EQ(::lstat(seg.c_str(), &st), 0) << "swept before its deadline";
  // No hold link of this process is left behind.
  const std::string hold = "/dev/shm/liftmpc_hold_" + std::to_string(::getpid()) + "_" + mine[0];
  EXPECT_NE(::lstat(hold.c_str(), &st), 0);
}

// A process with a short linger: its segment is gone after the deadline and a sweep.
TEST(ShmLinger, ExpiredLingerIsSwept) {
  const auto before = lingering();
  ChildOptions ao;
  ao.stdout_path = "/dev/null";
  ao.stderr_path = "/dev/null";
  ao.search_path = true;
  ChildProcess a({"env", "LIFTMPC_SHM_LINGER_MS=300", LIFTMPC_CLIENT_PATH, "--domain", "191", "--transport", "shm",
                  "--timeout-ms", "200", "list"},
                 ao);
  EXPECT_EQ(a.wait(), 1);
  std::vector<std::string> fresh;
  for (const auto& s : lingering())
    if (!before.count(s)) fresh.push_back(s);
  ASSERT_EQ(fresh.size(), 1u);
  std::this_thread::sleep_for(500ms);
  EXPECT_GE(ls::sweep_expired(), 2);  // the name and its lock link
  struct stat st {};
  EXPECT_NE(::lstat(("/dev/shm/" + fresh[0]).c_str(), &st), 0);
  EXPECT_NE(::lstat(("/dev/shm/" + fresh[0] + "_el").c_str(), &st), 0);
}

TEST(ShmLinger, LingerTimeComesFromTheEnvironmentWithinBounds) {
  // Only this process's reading of the variable; the value used by the other tests is the child's.
  ::unsetenv("LIFTMPC_SHM_LINGER_MS");
  EXPECT_EQ(ls::linger_time(), 10000ms);
  ::setenv("LIFTMPC_SHM_LINGER_MS", "0", 1);
  EXPECT_EQ(ls::linger_time(), 0ms);
  ::setenv("LIFTMPC_SHM_LINGER_MS", "99999999", 1);
  EXPECT_EQ(ls::linger_time(), 600000ms);
  ::setenv("LIFTMPC_SHM_LINGER_MS", "abc", 1);
  EXPECT_EQ(ls::linger_time(), 10000ms);
  ::setenv("LIFTMPC_SHM_LINGER_MS", "-5", 1);
  EXPECT_EQ(ls::linger_time(), 10000ms);
  ::unsetenv("LIFTMPC_SHM_LINGER_MS");
}
