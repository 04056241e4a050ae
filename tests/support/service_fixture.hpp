// GoogleTest fixtures for tests against a real liftmpc-service process (tests/client,
// tests/security): the test's own fresh directory, and the service as a child
// process (the shared launcher, child_process.hpp) that must stop cleanly.
// Header-only; include it from test sources only (it uses gtest).
#pragma once

#include <gtest/gtest.h>

#include <filesystem>
#include <string>
#include <vector>

#include "child_process.hpp"

namespace liftmpc::test {

/// A fresh, empty directory root/<suite>.<test> for the running test.
inline std::string fresh_test_dir(const std::string& root) {
  const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
  const std::filesystem::path d =
      std::filesystem::path(root) / (std::string(info->test_suite_name()) + "." + info->name());
  std::filesystem::remove_all(d);
  std::filesystem::create_directories(d);
  return d.string();
}

/// `binary --domain D --transport T --stats-period 0 <extra...>`, stdout and stderr
/// to `log` (truncated). stop() (or the destructor) sends SIGINT and expects the
/// service to exit 0 by itself within 10 s (a test failure naming the log
/// otherwise; SIGKILL after the 10 s).
class ServiceUnderTest {
 public:
  ServiceUnderTest(const std::string& binary, int domain, const std::string& transport, std::string log_path,
                   const std::vector<std::string>& extra = {})
      : log(std::move(log_path)) {
    std::vector<std::string> argv = {binary, "--domain", std::to_string(domain), "--transport", transport,
                                     "--stats-period", "0"};
    argv.insert(argv.end(), extra.begin(), extra.end());
    proc.start(argv, log_options(log));
  }
  ~ServiceUnderTest() { stop(); }
  ServiceUnderTest(const ServiceUnderTest&) = delete;
  ServiceUnderTest& operator=(const ServiceUnderTest&) = delete;

  /// Once: SIGINT, then the clean-exit expectation.
  void stop() {
    if (stopped_) return;
    stopped_ = true;
    const int rc = proc.stop();
    EXPECT_EQ(rc, 0) << "liftmpc-service did not stop cleanly on SIGINT"
                     << (proc.killed() ? " (killed after 10 s)" : "") << "; log:\n"
                     << support::read_file(log);
    EXPECT_FALSE(proc.killed());
  }
  /// The log so far.
  std::string text() const { return support::read_file(log); }

  const std::string log;
  support::ChildProcess proc;

 private:
  static support::ChildOptions log_options(const std::string& path) {
    support::ChildOptions o;
    o.stdout_path = o.stderr_path = path;
    return o;
  }
  bool stopped_ = false;
};

}  // namespace liftmpc::test
