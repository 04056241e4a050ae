// DDS Security (profiles/secure.xml + scripts/make_test_pki.sh) against a real
// liftmpc-service process: authenticated clients define and solve; a participant
// permitted only estimates and solutions solves and subscribes through the client
// library but cannot define; an unauthenticated participant (no security, or a
// certificate from another CA) discovers no endpoint, defines nothing, gets no
// answer to its estimates and reads no solution; with ROS 2 names (rt/liftmpc/...)
// the same, and an identity whose grants name only the liftmpc topics is refused
// the rt/ endpoints. Domain ids 40..46.
#include <gtest/gtest.h>

#include <atomic>
#include <chrono>
#include <cstdlib>
#include <filesystem>
#include <map>
#include <mutex>
#include <sstream>
#include <set>
#include <string>
#include <thread>

#include <fastdds/dds/domain/DomainParticipantListener.hpp>

#include "liftmpc/client.hpp"
#include "liftmpc/dds/convert.hpp"
#include "liftmpc/dds/participant.hpp"
#include "liftmpc/msg/liftmpc.h"
#include "liftmpc/problems.hpp"
#include "discovery_spy.hpp"
#include "process.hpp"
#include "service_fixture.hpp"

namespace lc = liftmpc::client;
namespace fs = std::filesystem;
namespace fdds = eprosima::fastdds::dds;
using liftmpc::OcpStatusCode;
using liftmpc::SolveStatus;
using namespace std::chrono_literals;

namespace {

const std::string kProfile = std::string(LIFTMPC_PROFILES_DIR) + "/secure.xml";

std::string test_dir() { return liftmpc::test::fresh_test_dir(LIFTMPC_TEST_TMP); }

/// A test PKI in dir/pki made by scripts/make_test_pki.sh; LIFTMPC_PKI_DIR points at
/// it (this process and the service it starts).
std::string make_pki(const std::string& dir, const std::string& name = "pki") {
  const std::string pki = dir + "/" + name;
  const std::string cmd = std::string(LIFTMPC_MAKE_PKI) + " " + pki + " 40 49 > " + dir + "/" + name + ".log 2>&1";
  EXPECT_EQ(std::system(cmd.c_str()), 0) << liftmpc::test::read_file(dir + "/" + name + ".log");
  return pki;
}

struct SecureService : liftmpc::test::ServiceUnderTest {
  SecureService(int domain, const std::string& dir, bool ros2_names = false)
      : ServiceUnderTest(LIFTMPC_SERVICE_PATH, domain, "udp", dir + "/service.log",
                         ros2_names ? std::vector<std::string>{"--profile", kProfile, "--participant-profile",
                                                               "liftmpc_service", "--ros2-names"}
                                    : std::vector<std::string>{"--profile", kProfile, "--participant-profile",
                                                               "liftmpc_service"}) {}
};

lc::ClientOptions secure(const std::string& participant_profile, bool ros2_names = false) {
  lc::ClientOptions o;
  o.transport = lc::Transport::UDP;
  o.profile_file = kProfile;
  o.participant_profile = participant_profile;
  o.ros2_names = ros2_names;
  return o;
}

/// Runs `request` and expects an lc::Error (not a timeout) naming `topic` and the permissions.
template <class F>
void expect_refused(F&& request, const std::string& topic, const std::string& what) {
  try {
    request();
    ADD_FAILURE() << what << ": not refused";
  } catch (const lc::TimeoutError& e) {
    ADD_FAILURE() << what << ": expected a permission error, got a timeout: " << e.what();
  } catch (const lc::Error& e) {
    const std::string m = e.what();
    EXPECT_NE(m.find(topic), std::string::npos) << what << ": " << m;
    EXPECT_NE(m.find("permissions"), std::string::npos) << what << ": " << m;
  }
}

liftmpc::OcpDefinition delta_robot(const std::string& id) {
  auto def = liftmpc::problems::delta_robot(liftmpc::IntegratorScheme::SINGLE_NEWTON, 4, 1);
  def.id = id;
  return def;
}

}  // namespace

TEST(SecureProfile, PkiScriptMakesSignedDocumentsAndIdentities) {
  const std::string dir = test_dir();
  const std::string pki = make_pki(dir);
  for (const char* f : {"ca.pem", "service.pem", "service.key", "client.pem", "client.key", "estimator.pem",
                        "estimator.key", "legacy.pem", "legacy.key", "governance.p7s", "permissions.p7s"})
    EXPECT_TRUE(fs::exists(pki + "/" + f)) << f;
  // The signatures verify against the CA, the certificates chain to it.
  for (const char* doc : {"governance", "permissions"}) {
    const std::string cmd = "openssl smime -verify -in " + pki + "/" + doc + ".p7s -CAfile " + pki +
                            "/ca.pem -out /dev/null 2>/dev/null";
    EXPECT_EQ(std::system(cmd.c_str()), 0) << doc;
  }
  for (const char* who : {"service", "client", "estimator", "legacy"}) {
    const std::string cmd = "openssl verify -CAfile " + pki + "/ca.pem " + pki + "/" + who + ".pem >/dev/null";
    EXPECT_EQ(std::system(cmd.c_str()), 0) << who;
  }
}

TEST(SecureProfile, MissingPkiVariableIsNamed) {
  unsetenv("LIFTMPC_PKI_DIR");
  try {
    lc::Client c(40, secure("liftmpc_client"));
    FAIL() << "a secure client without LIFTMPC_PKI_DIR was created";
  } catch (const lc::Error& e) {
    const std::string m = e.what();
    EXPECT_NE(m.find("LIFTMPC_PKI_DIR is not set"), std::string::npos) << m;
  }
}

// Authenticated client: define, solve; the estimator identity: solve and subscribe
// through the client library, define refused by the permissions.
TEST(SecureProfile, AuthenticatedClientsAndEstimateOnlyIdentity) {
  const std::string dir = test_dir();
  const std::string pki = make_pki(dir);
  setenv("LIFTMPC_PKI_DIR", pki.c_str(), 1);
  SecureService svc(41, dir);

  lc::Client client(41, secure("liftmpc_client"));
  const auto st = client.define(delta_robot("robot"), 60s);
  ASSERT_EQ(st.code, OcpStatusCode::ACCEPTED) << st.message << "\n" << liftmpc::test::read_file(svc.log);
  const auto sol = client.solve("robot", liftmpc::problems::delta_robot_equilibrium_state(), 30s);
  EXPECT_EQ(sol.status, SolveStatus::SUCCESS) << sol.message;
  EXPECT_EQ(sol.u0.size(), 3u);

  lc::Client estimator(41, secure("liftmpc_estimator"));
  std::atomic<int> seen{0};
  auto sub = estimator.subscribe("robot", [&](const liftmpc::RtiSolution&) { ++seen; });
  liftmpc::StateEstimate est;
  est.ocp_id = "robot";
  est.sequence = 1000;
  est.x0 = liftmpc::problems::delta_robot_equilibrium_state();
  const auto es = estimator.solve(est, 30s);
  EXPECT_EQ(es.status, SolveStatus::SUCCESS) << es.message;
  EXPECT_EQ(es.sequence, 1000u);
  const auto deadline = std::chrono::steady_clock::now() + 10s;
  while (seen.load() == 0 && std::chrono::steady_clock::now() < deadline) std::this_thread::sleep_for(10ms);
  EXPECT_GT(seen.load(), 0) << "the estimator's subscription saw no solution";

  // Not permitted: the definition writer cannot be created; the error names the topic.
  try {
    estimator.define(delta_robot("intruder"), 5s);
    ADD_FAILURE() << "the estimator identity defined an OCP";
  } catch (const lc::TimeoutError& e) {
    ADD_FAILURE() << "expected a permission error, got a timeout: " << e.what();
  } catch (const lc::Error& e) {
    const std::string m = e.what();
    EXPECT_NE(m.find("liftmpc/ocp/definition"), std::string::npos) << m;
    EXPECT_NE(m.find("permissions"), std::string::npos) << m;
  }
  EXPECT_THROW(estimator.remove("robot", 5s), lc::Error);
  // The OCP is untouched: the client still solves it.
  EXPECT_EQ(client.solve("robot", liftmpc::problems::delta_robot_equilibrium_state(), 30s).status,
            SolveStatus::SUCCESS);
}

// Unauthenticated participants: one without DDS Security at all, one with a valid
// certificate from another CA. Neither discovers the service's endpoints, defines,
// gets an answer or reads the solutions the authenticated client receives.
TEST(SecureProfile, UnauthenticatedParticipantsAreShutOut) {
  const std::string dir = test_dir();
  const std::string pki = make_pki(dir);
  const std::string other = make_pki(dir, "other-ca");
  setenv("LIFTMPC_PKI_DIR", pki.c_str(), 1);
  SecureService svc(42, dir);
  lc::Client client(42, secure("liftmpc_client"));
  ASSERT_EQ(client.define(delta_robot("robot"), 60s).code, OcpStatusCode::ACCEPTED)
      << liftmpc::test::read_file(svc.log);

  // A raw participant without security, reading solutions and counting what it discovers.
  liftmpc::test::DiscoverySpy spy;
  liftmpc::dds::ParticipantOptions po;
  po.domain_id = 42;
  po.transport = liftmpc::dds::Transport::UDP;
  po.name = "eavesdropper";
  std::string err;
  auto raw = liftmpc::dds::Participant::create(po, &err);
  ASSERT_TRUE(raw) << err;
  raw->participant()->set_listener(&spy, fdds::StatusMask::none());
  auto* sol_r = raw->create_reader(liftmpc::dds::TopicId::SOLUTION, &spy);
  ASSERT_NE(sol_r, nullptr);

  // The plain client library without security: every request times out, unanswered.
  lc::ClientOptions plain;
  plain.transport = lc::Transport::UDP;
  plain.participant_name = "intruder";
  lc::Client intruder(42, plain);
  EXPECT_THROW(intruder.define(delta_robot("robot"), 2s), lc::TimeoutError);
  EXPECT_THROW(intruder.solve("robot", liftmpc::problems::delta_robot_equilibrium_state(), 2s), lc::TimeoutError);
  EXPECT_THROW(intruder.remove("robot", 2s), lc::TimeoutError);

  // A certificate from another CA (with a grant signed by that CA): not authenticated.
  setenv("LIFTMPC_PKI_DIR", other.c_str(), 1);
  {
    lc::Client foreign(42, secure("liftmpc_client"));
    EXPECT_THROW(foreign.define(delta_robot("robot"), 2s), lc::TimeoutError);
    EXPECT_THROW(foreign.solve("robot", liftmpc::problems::delta_robot_equilibrium_state(), 2s), lc::TimeoutError);
  }
  setenv("LIFTMPC_PKI_DIR", pki.c_str(), 1);

  // Meanwhile the authenticated client is served, and its OCP is still the delta robot.
  for (int i = 0; i < 10; ++i) {
    const auto sol = client.solve("robot", liftmpc::problems::delta_robot_equilibrium_state(), 30s);
    ASSERT_EQ(sol.status, SolveStatus::SUCCESS) << sol.message;
    EXPECT_EQ(sol.u0.size(), 3u);
  }
  std::this_thread::sleep_for(300ms);
  EXPECT_EQ(spy.solutions.load(), 0) << "an unauthenticated reader received solutions";
  // The eavesdropper sees that the secure participants exist (their SPDP announcement
  // is in clear, as the DDS Security specification has it) but discovers the endpoints
  // of the unsecured intruder at most, never the service's or the authenticated
  // clients' (their endpoint discovery is protected).
  const std::string own = liftmpc::test::DiscoverySpy::prefix(raw->participant()->guid().guidPrefix);
  for (const auto& name : spy.endpoint_owner_names(own))
    EXPECT_EQ(name, "intruder") << "the eavesdropper discovered endpoints of a secure participant: "
                                << spy.dump();
  const std::string log = liftmpc::test::read_file(svc.log);
  EXPECT_EQ(log.find("accepted ocp 'robot'"), log.rfind("accepted ocp 'robot'")) << "redefined by an intruder:\n"
                                                                                  << log;
  raw->participant()->set_listener(nullptr);
}

// ROS 2 names (--ros2-names: topics rt/liftmpc/..., docs/dds.md "Naming") under DDS
// Security: the script grants service, client and estimator both namings and the
// governance protects rt/liftmpc/*. A secured service and client with ROS 2 names
// define and solve; the estimator identity solves but cannot define; the legacy
// identity, whose grants name only the liftmpc topics, cannot create a single
// rt/ endpoint (refused by the permissions, named in the error) although it can with
// the liftmpc names; an unauthenticated participant with ROS 2 names is not answered.
TEST(SecureProfile, Ros2NamesNeedTheirGrants) {
  const std::string dir = test_dir();
  const std::string pki = make_pki(dir);
  setenv("LIFTMPC_PKI_DIR", pki.c_str(), 1);
  SecureService svc(46, dir, /*ros2_names=*/true);

  lc::Client client(46, secure("liftmpc_client", true));
  const auto st = client.define(delta_robot("robot"), 60s);
  ASSERT_EQ(st.code, OcpStatusCode::ACCEPTED) << st.message << "\n" << liftmpc::test::read_file(svc.log);
  const auto sol = client.solve("robot", liftmpc::problems::delta_robot_equilibrium_state(), 30s);
  EXPECT_EQ(sol.status, SolveStatus::SUCCESS) << sol.message;
  EXPECT_EQ(sol.u0.size(), 3u);
  const std::string log = liftmpc::test::read_file(svc.log);
  EXPECT_NE(log.find("ROS 2 names"), std::string::npos) << log;

  lc::Client estimator(46, secure("liftmpc_estimator", true));
  EXPECT_EQ(estimator.solve("robot", liftmpc::problems::delta_robot_equilibrium_state(), 30s).status,
            SolveStatus::SUCCESS);
  expect_refused([&] { estimator.define(delta_robot("intruder"), 5s); }, "rt/liftmpc/ocp/definition",
                 "the estimator's define under ROS 2 names");

  // Without the rt/ grants: every endpoint under the ROS 2 names is refused.
  {
    lc::Client legacy(46, secure("liftmpc_legacy", true));
    expect_refused([&] { legacy.define(delta_robot("legacy"), 5s); }, "rt/liftmpc/ocp/definition",
                   "the legacy identity's define under ROS 2 names");
    expect_refused([&] { legacy.solve("robot", liftmpc::problems::delta_robot_equilibrium_state(), 5s); },
                   "rt/liftmpc/", "the legacy identity's solve under ROS 2 names");
    expect_refused([&] { legacy.remove("robot", 5s); }, "rt/liftmpc/", "the legacy identity's remove under ROS 2 names");
  }
  // ... while its liftmpc-named endpoints are allowed (they just find no liftmpc-named service).
  {
    lc::Client legacy(46, secure("liftmpc_legacy", false));
    EXPECT_THROW(legacy.solve("robot", liftmpc::problems::delta_robot_equilibrium_state(), 2s), lc::TimeoutError);
  }
  // Unauthenticated, with ROS 2 names: never answered.
  {
    lc::ClientOptions plain;
    plain.transport = lc::Transport::UDP;
    plain.ros2_names = true;
    plain.participant_name = "intruder";
    lc::Client intruder(46, plain);
    EXPECT_THROW(intruder.define(delta_robot("robot"), 2s), lc::TimeoutError);
    EXPECT_THROW(intruder.solve("robot", liftmpc::problems::delta_robot_equilibrium_state(), 2s), lc::TimeoutError);
  }
  // The OCP is untouched and still served.
  EXPECT_EQ(client.solve("robot", liftmpc::problems::delta_robot_equilibrium_state(), 30s).status,
            SolveStatus::SUCCESS);
  const std::string log2 = liftmpc::test::read_file(svc.log);
  EXPECT_EQ(log2.find("accepted ocp 'robot'"), log2.rfind("accepted ocp 'robot'")) << log2;
}
