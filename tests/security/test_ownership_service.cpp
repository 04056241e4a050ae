// Ownership of an OCP (docs/security.md, "Ownership") against a real
// liftmpc-service process: two liftmpc::client participants (each its own
// DomainParticipant, so its own GUID prefix) and a raw Fast DDS participant.
// Domain ids 36..39.
#include <gtest/gtest.h>

#include <chrono>
#include <filesystem>
#include <string>
#include <thread>

#include "liftmpc/client.hpp"
#include "liftmpc/dds/convert.hpp"
#include "liftmpc/dds/participant.hpp"
#include "liftmpc/msg/liftmpc.h"
#include "liftmpc/problems.hpp"
#include "process.hpp"
#include "service_fixture.hpp"

namespace lc = liftmpc::client;
namespace fs = std::filesystem;
namespace fdds = eprosima::fastdds::dds;
using liftmpc::OcpStatusCode;
using liftmpc::SolveStatus;
using namespace std::chrono_literals;

namespace {

std::string test_dir() { return liftmpc::test::fresh_test_dir(LIFTMPC_TEST_TMP); }

struct Service : liftmpc::test::ServiceUnderTest {
  Service(int domain, const std::string& log_path)
      : ServiceUnderTest(LIFTMPC_SERVICE_PATH, domain, "udp", log_path) {}
};

lc::ClientOptions udp(const std::string& name) {
  lc::ClientOptions o;
  o.transport = lc::Transport::UDP;
  o.participant_name = name;
  return o;
}

liftmpc::OcpDefinition robot(int N = 10) {
  auto def = liftmpc::problems::delta_robot(liftmpc::IntegratorScheme::SINGLE_NEWTON, 4, 1);
  def.id = "robot";
  def.N = N;
  return def;
}

liftmpc::RtiSolution solve(lc::Client& c, uint64_t seq) {
  liftmpc::StateEstimate e;
  e.ocp_id = "robot";
  e.sequence = seq;
  e.x0 = liftmpc::problems::delta_robot_equilibrium_state();
  return c.solve(e, 20s);
}

std::size_t count(const std::string& text, const std::string& what) {
  std::size_t n = 0;
  for (auto p = text.find(what); p != std::string::npos; p = text.find(what, p + 1)) ++n;
  return n;
}

bool wait_for_log(const Service& svc, const std::string& what, std::chrono::seconds timeout) {
  const auto deadline = std::chrono::steady_clock::now() + timeout;
  while (std::chrono::steady_clock::now() < deadline) {
    if (svc.text().find(what) != std::string::npos) return true;
    std::this_thread::sleep_for(50ms);
  }
  return false;
}

}  // namespace

// A stranger's redefinition and removal are REJECTED naming both participants;
// the owner's OCP keeps its definition and answers; the owner may replace and
// remove it; then the id is free for anyone.
TEST(ServiceOwnership, StrangerCannotRedefineOrRemoveTheOwnersOcp) {
  const std::string dir = test_dir();
  Service svc(36, dir + "/service.log");
  lc::Client owner(36, udp("owner"));
  lc::Client stranger(36, udp("stranger"));

  ASSERT_EQ(owner.define(robot(10), 30s).code, OcpStatusCode::ACCEPTED) << svc.text();
  const auto s1 = solve(owner, 1);
  ASSERT_EQ(s1.status, SolveStatus::SUCCESS) << s1.message;
  const std::size_t nu = s1.u0.size();
  ASSERT_EQ(s1.U.size(), 10 * nu);

  // Redefinition (N = 20) by the stranger: rejected, by name.
  const auto d = stranger.define(robot(20), 30s);
  EXPECT_EQ(d.code, OcpStatusCode::REJECTED) << d.message;
  EXPECT_NE(d.message.find("ocp_id: 'robot' belongs to participant "), std::string::npos) << d.message;
  EXPECT_NE(d.message.find("a definition from participant "), std::string::npos) << d.message;
  EXPECT_NE(d.message.find("(the owner's accepted definition stays active)"), std::string::npos) << d.message;

  // Removal by the stranger: rejected, by name.
  const auto r = stranger.remove("robot", 30s);
  EXPECT_EQ(r.code, OcpStatusCode::REJECTED) << r.message;
  EXPECT_NE(r.message.find("a removal from participant "), std::string::npos) << r.message;
  EXPECT_NE(r.message.find("(the OCP stays active)"), std::string::npos) << r.message;

  // The two named participants differ, and the owner's OCP is untouched: N = 10,
  // answering both clients (estimates are not owned).
  const auto s2 = solve(owner, 2);
  EXPECT_EQ(s2.status, SolveStatus::SUCCESS) << s2.message;
  EXPECT_EQ(s2.U.size(), 10 * nu);
  const auto s3 = solve(stranger, 3);
  EXPECT_EQ(s3.status, SolveStatus::SUCCESS) << s3.message;
  EXPECT_EQ(s3.U.size(), 10 * nu);
  {
    // (the service logs an acceptance just after publishing the status)
    ASSERT_TRUE(wait_for_log(svc, "accepted ocp 'robot'", 20s)) << svc.text();
    const std::string t = svc.text();
    EXPECT_EQ(count(t, "accepted ocp 'robot'"), 1u) << t;
    EXPECT_EQ(count(t, "replaced ocp 'robot'"), 0u) << t;
    EXPECT_EQ(count(t, "removed ocp 'robot'"), 0u) << t;
    EXPECT_EQ(count(t, "rejected ocp 'robot': ocp_id: 'robot' belongs to participant"), 1u) << t;
    EXPECT_EQ(count(t, "rejected the removal of ocp 'robot' (removal requested)"), 1u) << t;
    const auto p0 = d.message.find("belongs to participant ") + 23;
    const auto p1 = d.message.find("from participant ") + 17;
    EXPECT_NE(d.message.substr(p0, 35), d.message.substr(p1, 35)) << d.message;
  }

  // The owner replaces (N = 20) and removes it.
  ASSERT_EQ(owner.define(robot(20), 30s).code, OcpStatusCode::ACCEPTED) << svc.text();
  const auto s4 = solve(owner, 4);
  EXPECT_EQ(s4.status, SolveStatus::SUCCESS) << s4.message;
  EXPECT_EQ(s4.U.size(), 20 * nu);
  EXPECT_EQ(owner.remove("robot", 30s).code, OcpStatusCode::REMOVED);

  // The id is free: the stranger defines it and owns it.
  ASSERT_EQ(stranger.define(robot(10), 30s).code, OcpStatusCode::ACCEPTED) << svc.text();
  const auto o = owner.remove("robot", 30s);
  EXPECT_EQ(o.code, OcpStatusCode::REJECTED) << o.message;
  EXPECT_EQ(stranger.remove("robot", 30s).code, OcpStatusCode::REMOVED);
}

// When the owner's participant leaves, its OCP keeps running without an owner:
// another participant may solve, then take it over (redefine) or remove it.
TEST(ServiceOwnership, OwnerGoneLeavesTheOcpRunningAndAdoptable) {
  const std::string dir = test_dir();
  Service svc(37, dir + "/service.log");
  lc::Client other(37, udp("other"));
  {
    lc::Client owner(37, udp("owner"));
    ASSERT_EQ(owner.define(robot(10), 30s).code, OcpStatusCode::ACCEPTED) << svc.text();
    const auto r = other.remove("robot", 30s);
    ASSERT_EQ(r.code, OcpStatusCode::REJECTED) << r.message;
  }  // the owner's participant is deleted (clean shutdown)
  ASSERT_TRUE(wait_for_log(svc, "left: its OCPs 'robot' keep running, now without an owner", 25s)) << svc.text();
  const auto s = solve(other, 1);
  EXPECT_EQ(s.status, SolveStatus::SUCCESS) << s.message;
  ASSERT_EQ(other.define(robot(20), 30s).code, OcpStatusCode::ACCEPTED) << svc.text();
  EXPECT_TRUE(wait_for_log(svc, "replaced ocp 'robot'", 20s)) << svc.text();
  EXPECT_EQ(other.remove("robot", 30s).code, OcpStatusCode::REMOVED);
}

// A raw Fast DDS participant (not liftmpc::client): its definition and its
// disposal of the definition instance are rejected; the OCP keeps answering.
TEST(ServiceOwnership, RawDefinitionAndDisposalFromAnotherParticipantAreRejected) {
  const std::string dir = test_dir();
  Service svc(38, dir + "/service.log");
  lc::Client owner(38, udp("owner"));
  ASSERT_EQ(owner.define(robot(10), 30s).code, OcpStatusCode::ACCEPTED) << svc.text();

  liftmpc::dds::ParticipantOptions po;
  po.domain_id = 38;
  po.transport = liftmpc::dds::Transport::UDP;
  po.name = "raw";
  std::string err;
  auto raw = liftmpc::dds::Participant::create(po, &err);
  ASSERT_TRUE(raw) << err;
  fdds::DataWriter* w = raw->create_writer(liftmpc::dds::TopicId::DEFINITION, nullptr, fdds::StatusMask::none(), &err);
  ASSERT_NE(w, nullptr) << err;
  const auto deadline = std::chrono::steady_clock::now() + 20s;
  fdds::PublicationMatchedStatus pm;
  while ((w->get_publication_matched_status(pm), pm.current_count) < 1 && std::chrono::steady_clock::now() < deadline)
    std::this_thread::sleep_for(20ms);
  ASSERT_GE(pm.current_count, 1) << "the raw definition writer matched no service";

  liftmpc::msg::OcpDefinition m;
  liftmpc::dds::to_msg(robot(20), m);
  ASSERT_TRUE(raw->write(w, m));
  ASSERT_TRUE(wait_for_log(svc, "rejected ocp 'robot': ocp_id: 'robot' belongs to participant", 20s)) << svc.text();
  ASSERT_TRUE(liftmpc::dds::ok(w->dispose(&m, eprosima::fastrtps::rtps::c_InstanceHandle_Unknown)));
  ASSERT_TRUE(wait_for_log(svc, "rejected the removal of ocp 'robot' (definition disposed)", 20s)) << svc.text();

  const auto s = solve(owner, 1);
  EXPECT_EQ(s.status, SolveStatus::SUCCESS) << s.message;
  EXPECT_EQ(s.U.size(), 10 * s.u0.size());
  EXPECT_EQ(count(svc.text(), "removed ocp 'robot'"), 0u) << svc.text();
  raw.reset();
}

// A restarted service re-learns the owner from its TRANSIENT_LOCAL definition;
// the stranger's rejected definition is not replayed (the client unregistered
// it), so the stranger cannot win the id by arriving first.
TEST(ServiceOwnership, RestartedServiceRelearnsTheOwner) {
  const std::string dir = test_dir();
  lc::Client owner(39, udp("owner"));
  lc::Client stranger(39, udp("stranger"));
  {
    Service svc(39, dir + "/service1.log");
    ASSERT_EQ(owner.define(robot(10), 30s).code, OcpStatusCode::ACCEPTED) << svc.text();
    ASSERT_EQ(stranger.define(robot(20), 30s).code, OcpStatusCode::REJECTED) << svc.text();
  }
  Service svc(39, dir + "/service2.log");
  ASSERT_TRUE(wait_for_log(svc, "accepted ocp 'robot'", 30s)) << svc.text();
  const auto s = solve(owner, 1);
  EXPECT_EQ(s.status, SolveStatus::SUCCESS) << s.message;
  EXPECT_EQ(s.U.size(), 10 * s.u0.size()) << "the restarted service runs the stranger's definition";
  const auto r = stranger.remove("robot", 30s);
  EXPECT_EQ(r.code, OcpStatusCode::REJECTED) << r.message;
  EXPECT_EQ(count(svc.text(), "rejected ocp 'robot'"), 0u) << "the stranger's definition was replayed:\n" << svc.text();
  EXPECT_EQ(owner.remove("robot", 30s).code, OcpStatusCode::REMOVED);
}
