// GoogleTest fixture for the tests that run one real liftmpc-service process
// (LIFTMPC_SERVICE_BIN, set by tests/dds/CMakeLists.txt) and talk to it over
// loopback: start it on the test's domain, print its log when the test failed,
// stop it with SIGTERM (a crash or an unclean exit fails the test) and remove
// the shared-memory files the test left (cleanup_shm).
#pragma once

#include <gtest/gtest.h>

#include <ctime>
#include <iostream>
#include <string>
#include <vector>

#include "dds_harness.hpp"

namespace liftmpc::ddstest {

class ServiceFixture : public ::testing::Test {
 protected:
  void start_service(int domain, std::vector<std::string> extra = {}) {
    domain_ = domain;
    service_.start(LIFTMPC_SERVICE_BIN, domain, extra);
  }
  void TearDown() override {
    if (service_.running()) {
      EXPECT_TRUE(service_.alive()) << "liftmpc-service died";
      EXPECT_EQ(service_.stop(), 0) << "liftmpc-service did not stop cleanly on SIGTERM";
    }
    if (HasFailure()) {
      std::cerr << "---- service log (" << service_.log_path() << ") ----\n" << service_.log() << "----\n";
      service_.keep_log();
    }
    if (domain_ >= 0) cleanup_shm(domain_, start_time_);
  }
  /// Publishes `d` and returns the next status the service gives it (code
  /// UNKNOWN-initialized and a failed expectation when none comes within 30 s).
  OcpStatus define_and_wait(TestClient& c, const OcpDefinition& d) {
    const std::size_t before = c.status_count(d.id);
    c.define(d);
    OcpStatus st;
    EXPECT_TRUE(c.wait_status(d.id, &st, std::chrono::seconds(30), before)) << "no status for " << d.id;
    return st;
  }
  /// define_and_wait, expecting ACCEPTED.
  OcpStatus define_ok(TestClient& c, const OcpDefinition& d) {
    OcpStatus st = define_and_wait(c, d);
    EXPECT_EQ(st.code, OcpStatusCode::ACCEPTED) << d.id << ": " << st.message;
    return st;
  }

  std::time_t start_time_ = std::time(nullptr);
  int domain_ = -1;
  ServiceProcess service_;
};

}  // namespace liftmpc::ddstest
