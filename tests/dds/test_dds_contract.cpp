// The wire contract without a service: conversion round trips, names, QoS,
// loopback-only sockets, the shipped XML profiles, a raw echo through the transport.
#include <gtest/gtest.h>

#include <cmath>
#include <fstream>
#include <limits>
#include <sstream>

#include "alloc_counter.hpp"
#include "dds_harness.hpp"
#include "liftmpc/msg/liftmpcPubSubTypes.h"
#include "liftmpc/problems.hpp"

using namespace liftmpc;
namespace fdds = eprosima::fastdds::dds;
using namespace std::chrono_literals;

namespace {

void expect_matrix_eq(const Matrix& a, const Matrix& b) {
  EXPECT_EQ(a.rows, b.rows);
  EXPECT_EQ(a.cols, b.cols);
  EXPECT_EQ(a.data, b.data);
}

void expect_bounds_eq(const Bounds& a, const Bounds& b) {
  EXPECT_EQ(a.idx, b.idx);
  EXPECT_EQ(a.lower, b.lower);
  EXPECT_EQ(a.upper, b.upper);
}

// A definition with every field set to something distinctive.
OcpDefinition full_definition() {
  OcpDefinition d = problems::delta_robot(IntegratorScheme::SINGLE_NEWTON, 3, 2);
  d.id = "contract";
  d.model_parameters = {1.5, 2.5};
  d.integrator.newton_iterations = 7;
  d.cost.outputs = {"p_x", "p_y"};
  d.cost.outputs_N = {"p_z"};
  d.cost.yref = {1, 2, 3};
  d.cost.yref_N = {4, 5};
  d.constraints.D = Matrix(2, 3, 0.25);
  d.constraints.lower_D = {-1, -2};
  d.constraints.upper_D = {1, std::numeric_limits<double>::infinity()};
  d.constraints.x_N = Bounds{{0, 2}, {-3, -4}, {3, 4}};
  d.options.mode = SolverMode::SQP;
  d.options.max_sqp_iterations = 17;
  d.options.sqp_tolerance = 1e-7;
  d.options.max_qp_iterations = 123;
  d.options.hessian_regularization = 1e-6;
  d.x_init = {0.5, 0.25};
  d.u_init = {0.125};
  return d;
}

}  // namespace

TEST(DdsContract, DefinitionRoundTripKeepsEveryField) {
  const OcpDefinition a = full_definition();
  msg::OcpDefinition m;
  liftmpc::dds::to_msg(a, m);
  OcpDefinition b;
  std::string err;
  ASSERT_TRUE(liftmpc::dds::from_msg(m, b, &err)) << err;
  EXPECT_EQ(a.id, b.id);
  EXPECT_EQ(a.model, b.model);
  EXPECT_EQ(a.model_parameters, b.model_parameters);
  EXPECT_EQ(a.N, b.N);
  EXPECT_EQ(a.Ts, b.Ts);
  EXPECT_EQ(a.integrator.scheme, b.integrator.scheme);
  EXPECT_EQ(a.integrator.stages, b.integrator.stages);
  EXPECT_EQ(a.integrator.steps, b.integrator.steps);
  EXPECT_EQ(a.integrator.newton_iterations, b.integrator.newton_iterations);
  expect_matrix_eq(a.cost.Vx, b.cost.Vx);
  expect_matrix_eq(a.cost.Vu, b.cost.Vu);
  EXPECT_EQ(a.cost.outputs, b.cost.outputs);
  expect_matrix_eq(a.cost.W, b.cost.W);
  EXPECT_EQ(a.cost.yref, b.cost.yref);
  expect_matrix_eq(a.cost.Vx_N, b.cost.Vx_N);
  EXPECT_EQ(a.cost.outputs_N, b.cost.outputs_N);
  expect_matrix_eq(a.cost.W_N, b.cost.W_N);
  EXPECT_EQ(a.cost.yref_N, b.cost.yref_N);
  expect_bounds_eq(a.constraints.x, b.constraints.x);
  expect_bounds_eq(a.constraints.u, b.constraints.u);
  expect_matrix_eq(a.constraints.D, b.constraints.D);
  EXPECT_EQ(a.constraints.lower_D, b.constraints.lower_D);
  EXPECT_EQ(a.constraints.upper_D, b.constraints.upper_D);
  expect_bounds_eq(a.constraints.x_N, b.constraints.x_N);
  EXPECT_EQ(a.options.mode, b.options.mode);
  EXPECT_EQ(a.options.max_sqp_iterations, b.options.max_sqp_iterations);
  EXPECT_EQ(a.options.sqp_tolerance, b.options.sqp_tolerance);
  EXPECT_EQ(a.options.max_qp_iterations, b.options.max_qp_iterations);
  EXPECT_EQ(a.options.hessian_regularization, b.options.hessian_regularization);
  EXPECT_EQ(a.x_init, b.x_init);
  EXPECT_EQ(a.u_init, b.u_init);
}

TEST(DdsContract, DefinitionSurvivesCdrSerialization) {
  // Through the generated type support, as on the wire.
  const OcpDefinition a = full_definition();
  msg::OcpDefinition m, back;
  liftmpc::dds::to_msg(a, m);
  msg::OcpDefinitionPubSubType ts;
  eprosima::fastrtps::rtps::SerializedPayload_t payload(ts.getSerializedSizeProvider(&m)());
  ASSERT_TRUE(ts.serialize(&m, &payload));
  ASSERT_TRUE(ts.deserialize(&payload, &back));
  EXPECT_TRUE(m == back);
  OcpDefinition b;
  ASSERT_TRUE(liftmpc::dds::from_msg(back, b));
  EXPECT_EQ(a.cost.W.data, b.cost.W.data);
  EXPECT_EQ(a.constraints.upper_D, b.constraints.upper_D);  // +inf survives
}

TEST(DdsContract, EnumOutOfRangeIsNamed) {
  msg::OcpDefinition m;
  liftmpc::dds::to_msg(full_definition(), m);
  m.integrator().scheme(9);
  m.options().mode(-1);
  OcpDefinition b;
  std::string err;
  EXPECT_FALSE(liftmpc::dds::from_msg(m, b, &err));
  EXPECT_NE(err.find("integrator.scheme: unknown value 9"), std::string::npos) << err;
  EXPECT_NE(err.find("options.mode: unknown value -1"), std::string::npos) << err;
  EXPECT_EQ(b.id, "contract");  // the rest is still copied

  msg::RtiSolution sm;
  sm.status(42);
  RtiSolution s;
  err.clear();
  EXPECT_FALSE(liftmpc::dds::from_msg(sm, s, &err));
  EXPECT_NE(err.find("status: unknown value 42"), std::string::npos) << err;
}

TEST(DdsContract, EstimateSolutionStatusRoundTrip) {
  StateEstimate e;
  e.ocp_id = "robot";
  e.sequence = 0xFFFFFFFFFFFFull + 7;
  e.stamp_ns = -123456789;
  e.x0 = {1, 2, 3};
  e.yref = {4};
  e.yref_N = {5, 6};
  e.parameters = {7, 8, 9, 10};
  msg::StateEstimate em;
  liftmpc::dds::to_msg(e, em);
  EXPECT_EQ(em.sequence(), e.sequence);
  StateEstimate e2;
  liftmpc::dds::from_msg(em, e2);
  EXPECT_EQ(e2.ocp_id, e.ocp_id);
  EXPECT_EQ(e2.sequence, e.sequence);
  EXPECT_EQ(e2.stamp_ns, e.stamp_ns);
  EXPECT_EQ(e2.x0, e.x0);
  EXPECT_EQ(e2.yref, e.yref);
  EXPECT_EQ(e2.yref_N, e.yref_N);
  EXPECT_EQ(e2.parameters, e.parameters);

  RtiSolution s;
  s.ocp_id = "robot";
  s.sequence = 99;
  s.stamp_ns = 5;
  s.status = SolveStatus::QP_INFEASIBLE;
  s.message = "qp: infeasible";
  s.u0 = {0.5};
  s.U = {0.5, 0.25};
  s.X = {1, 2, 3};
  s.stats = SolveStatistics{1, 2, 3, 4, 5, 6, 7, 8, 9, 10};
  msg::RtiSolution sm;
  liftmpc::dds::to_msg(s, sm);
  RtiSolution s2;
  ASSERT_TRUE(liftmpc::dds::from_msg(sm, s2));
  EXPECT_EQ(s2.ocp_id, s.ocp_id);
  EXPECT_EQ(s2.sequence, s.sequence);
  EXPECT_EQ(s2.stamp_ns, s.stamp_ns);
  EXPECT_EQ(s2.status, s.status);
  EXPECT_EQ(s2.message, s.message);
  EXPECT_EQ(s2.u0, s.u0);
  EXPECT_EQ(s2.U, s.U);
  EXPECT_EQ(s2.X, s.X);
  EXPECT_EQ(s2.stats.feedback_us, 1);
  EXPECT_EQ(s2.stats.total_us, 6);
  EXPECT_EQ(s2.stats.qp_iterations, 7);
  EXPECT_EQ(s2.stats.sqp_iterations, 8);
  EXPECT_EQ(s2.stats.kkt_residual, 9);
  EXPECT_EQ(s2.stats.cost, 10);

  OcpStatus st;
  st.ocp_id = "robot";
  st.code = OcpStatusCode::REJECTED;
  st.message = "N: must be in 1..2000, got 0";
  st.dims = OcpDimensions{18, 0, 3, 3, 12, 9, 20};
  msg::OcpStatus stm;
  liftmpc::dds::to_msg(st, stm);
  OcpStatus st2;
  ASSERT_TRUE(liftmpc::dds::from_msg(stm, st2));
  EXPECT_EQ(st2.code, st.code);
  EXPECT_EQ(st2.message, st.message);
  EXPECT_EQ(st2.dims.nx, 18);
  EXPECT_EQ(st2.dims.ny_N, 9);
  EXPECT_EQ(st2.dims.N, 20);
}

TEST(DdsContract, NamesAndDefaultQos) {
  EXPECT_STREQ(liftmpc::dds::topic_name(liftmpc::dds::TopicId::DEFINITION), "liftmpc/ocp/definition");
  EXPECT_STREQ(liftmpc::dds::topic_name(liftmpc::dds::TopicId::STATUS), "liftmpc/ocp/status");
  EXPECT_STREQ(liftmpc::dds::topic_name(liftmpc::dds::TopicId::REMOVAL), "liftmpc/ocp/removal");
  EXPECT_STREQ(liftmpc::dds::topic_name(liftmpc::dds::TopicId::ESTIMATE), "liftmpc/estimate");
  EXPECT_STREQ(liftmpc::dds::topic_name(liftmpc::dds::TopicId::SOLUTION), "liftmpc/solution");
  EXPECT_STREQ(liftmpc::dds::topic_name(liftmpc::dds::TopicId::DIAGNOSTICS), "liftmpc/diagnostics");
  // The registered names are the generated types' own names.
  EXPECT_EQ(std::string(liftmpc::dds::type_name(liftmpc::dds::TopicId::DEFINITION)), msg::OcpDefinitionPubSubType().getName());
  EXPECT_EQ(std::string(liftmpc::dds::type_name(liftmpc::dds::TopicId::STATUS)), msg::OcpStatusPubSubType().getName());
  EXPECT_EQ(std::string(liftmpc::dds::type_name(liftmpc::dds::TopicId::REMOVAL)), msg::OcpRemovalPubSubType().getName());
  EXPECT_EQ(std::string(liftmpc::dds::type_name(liftmpc::dds::TopicId::ESTIMATE)), msg::StateEstimatePubSubType().getName());
  EXPECT_EQ(std::string(liftmpc::dds::type_name(liftmpc::dds::TopicId::SOLUTION)), msg::RtiSolutionPubSubType().getName());
  EXPECT_EQ(std::string(liftmpc::dds::type_name(liftmpc::dds::TopicId::DIAGNOSTICS)),
            msg::ServiceDiagnosticsPubSubType().getName());
  // Every type is keyed (one instance per OCP).
  EXPECT_TRUE(msg::OcpDefinition::isKeyDefined());
  EXPECT_TRUE(msg::StateEstimate::isKeyDefined());
  EXPECT_TRUE(msg::RtiSolution::isKeyDefined());

  for (liftmpc::dds::TopicId t : liftmpc::dds::kAllTopics) {
    const bool state = t == liftmpc::dds::TopicId::DEFINITION || t == liftmpc::dds::TopicId::STATUS ||
                       t == liftmpc::dds::TopicId::DIAGNOSTICS;
    const fdds::DataWriterQos w = liftmpc::dds::default_writer_qos(t, 5);
    const fdds::DataReaderQos r = liftmpc::dds::default_reader_qos(t, 5);
    SCOPED_TRACE(liftmpc::dds::topic_name(t));
    EXPECT_EQ(w.reliability().kind, fdds::RELIABLE_RELIABILITY_QOS);
    EXPECT_EQ(r.reliability().kind, fdds::RELIABLE_RELIABILITY_QOS);
    const auto dur = state ? fdds::TRANSIENT_LOCAL_DURABILITY_QOS : fdds::VOLATILE_DURABILITY_QOS;
    EXPECT_EQ(w.durability().kind, dur);
    EXPECT_EQ(r.durability().kind, dur);
    EXPECT_EQ(w.history().kind, fdds::KEEP_LAST_HISTORY_QOS);
    const int depth = (t == liftmpc::dds::TopicId::ESTIMATE || t == liftmpc::dds::TopicId::SOLUTION) ? 5 : 1;
    EXPECT_EQ(w.history().depth, depth);
    EXPECT_EQ(r.history().depth, depth);
    EXPECT_EQ(r.resource_limits().max_instances, 0);  // unlimited OCPs
  }
  liftmpc::dds::Transport tr;
  EXPECT_TRUE(liftmpc::dds::parse_transport("shm", &tr));
  EXPECT_EQ(tr, liftmpc::dds::Transport::SHM);
  EXPECT_TRUE(liftmpc::dds::parse_transport("profile", &tr));
  EXPECT_EQ(tr, liftmpc::dds::Transport::CONFIGURED);
  EXPECT_FALSE(liftmpc::dds::parse_transport("tcp", &tr));
}

namespace {
// UDP sockets of this process and their local IPv4 addresses (from /proc/net/udp).
std::vector<std::string> own_udp_local_addresses() {
  std::set<std::string> inodes;
  if (DIR* fds = opendir("/proc/self/fd")) {
    while (dirent* f = readdir(fds)) {
      char target[256];
      const std::string link = std::string("/proc/self/fd/") + f->d_name;
      const ssize_t n = readlink(link.c_str(), target, sizeof target - 1);
      if (n > 0) {
        target[n] = 0;
        if (std::strncmp(target, "socket:[", 8) == 0) inodes.insert(std::string(target + 8, target + n - 1));
      }
    }
    closedir(fds);
  }
  std::vector<std::string> out;
  std::ifstream f("/proc/net/udp");
  std::string line;
  std::getline(f, line);  // header
  while (std::getline(f, line)) {
    std::istringstream s(line);
    std::string sl, local, rem, st, txrx, trtm, retr, uid, timeout, inode;
    s >> sl >> local >> rem >> st >> txrx >> trtm >> retr >> uid >> timeout >> inode;
    if (inodes.count(inode)) out.push_back(local.substr(0, 8));
  }
  return out;
}
}  // namespace

TEST(DdsContract, DefaultParticipantUsesLoopbackOnly) {
  liftmpc::dds::ParticipantOptions o;
  o.domain_id = 120;
  o.transport = liftmpc::dds::Transport::UDP;
  std::string err;
  auto p = liftmpc::dds::Participant::create(o, &err);
  ASSERT_TRUE(p) << err;
  const auto addrs = own_udp_local_addresses();
  ASSERT_FALSE(addrs.empty());
  for (const auto& a : addrs) EXPECT_EQ(a, "0100007F") << "a UDP socket is bound outside 127.0.0.1 (hex " << a << ")";
  EXPECT_NE(p->describe().find("loopback only"), std::string::npos);
}

TEST(DdsContract, BadOptionsAreNamed) {
  std::string err;
  liftmpc::dds::ParticipantOptions o;
  o.domain_id = 233;
  EXPECT_FALSE(liftmpc::dds::Participant::create(o, &err));
  EXPECT_NE(err.find("domain_id"), std::string::npos) << err;
  o.domain_id = 121;
  o.profile_file = "/nonexistent/profile.xml";
  EXPECT_FALSE(liftmpc::dds::Participant::create(o, &err));
  EXPECT_NE(err.find("profile_file"), std::string::npos) << err;
  o.profile_file = std::string(LIFTMPC_PROFILES_DIR) + "/shm.xml";
  o.participant_profile = "no_such_profile";
  EXPECT_FALSE(liftmpc::dds::Participant::create(o, &err));
  EXPECT_NE(err.find("participant_profile"), std::string::npos) << err;
  o = liftmpc::dds::ParticipantOptions{};
  o.history_depth = 0;
  EXPECT_FALSE(liftmpc::dds::Participant::create(o, &err));
  EXPECT_NE(err.find("history_depth"), std::string::npos) << err;
}

namespace {
// Echo one estimate -> solution through the transport between two
// participants of this process (intraprocess delivery off).
struct EchoListener : fdds::DataReaderListener {
  liftmpc::dds::Participant* p = nullptr;
  fdds::DataWriter* w = nullptr;
  void on_data_available(fdds::DataReader* r) override {
    msg::StateEstimate in;
    fdds::SampleInfo info;
    while (liftmpc::dds::ok(r->take_next_sample(&in, &info))) {
      if (!info.valid_data) continue;
      msg::RtiSolution out;
      out.ocp_id(in.ocp_id());
      out.sequence(in.sequence());
      out.u0(in.x0());
      p->write(w, &out);
    }
  }
};

void echo_through(int domain, liftmpc::dds::Transport t, const std::string& profile) {
  liftmpc::dds::ParticipantOptions o;
  o.domain_id = domain;
  o.transport = t;
  o.profile_file = profile;
  std::string err;
  auto server = liftmpc::dds::Participant::create(o, &err);
  ASSERT_TRUE(server) << err;
  // Whatever the configuration, nothing is bound outside 127.0.0.1.
  for (const auto& a : own_udp_local_addresses()) {
    ASSERT_EQ(a, "0100007F") << "a UDP socket is bound outside 127.0.0.1 (hex " << a << ")";
  }
  if (t == liftmpc::dds::Transport::SHM || profile.find("shm.xml") != std::string::npos) {
    EXPECT_TRUE(own_udp_local_addresses().empty()) << "shared memory only, yet UDP sockets exist";
  }
  EchoListener echo;
  echo.p = server.get();
  echo.w = server->create_writer(liftmpc::dds::TopicId::SOLUTION);
  ASSERT_TRUE(echo.w);
  ASSERT_TRUE(server->create_reader(liftmpc::dds::TopicId::ESTIMATE, &echo));

  liftmpc::ddstest::TestClient client(domain, t, profile);
  ASSERT_TRUE(client.wait_service(10s, false)) << "no match on domain " << domain;
  ASSERT_TRUE(client.ping(10s)) << "the echo never answered on domain " << domain;
  StateEstimate e;
  e.ocp_id = "echo";
  e.x0 = {1.0, 2.0, 3.0};
  for (uint64_t k = 1; k <= 20; ++k) {
    e.sequence = k;
    const RtiSolution s = client.solve(e, 10s);
    EXPECT_EQ(s.sequence, k);
    EXPECT_EQ(s.u0, e.x0);
  }
  server.reset();  // before `echo`
}
}  // namespace

// The remaining tests need a participant-to-participant path through the
// transport (not intraprocess delivery): the switch is process-wide.
class DdsTransport : public ::testing::Test {
 protected:
  static void SetUpTestSuite() { liftmpc::dds::set_intraprocess_delivery(false); }
  static void TearDownTestSuite() { liftmpc::dds::set_intraprocess_delivery(true); }
};

TEST_F(DdsTransport, EchoOverSharedMemory) { echo_through(122, liftmpc::dds::Transport::SHM, ""); }
TEST_F(DdsTransport, EchoOverUdpLoopback) { echo_through(123, liftmpc::dds::Transport::UDP, ""); }
TEST_F(DdsTransport, EchoWithShippedUdpProfile) {
  // CONFIGURED: the transports come from the file (UDPv4 on 127.0.0.1 only).
  echo_through(124, liftmpc::dds::Transport::CONFIGURED, std::string(LIFTMPC_PROFILES_DIR) + "/loopback_udp.xml");
}

TEST(DdsContract, ShippedProfilesGiveTheDocumentedEndpointQos) {
  for (const char* file : {"shm.xml", "loopback_udp.xml"}) {
    SCOPED_TRACE(file);
    liftmpc::dds::ParticipantOptions o;
    o.domain_id = 125;
    o.profile_file = std::string(LIFTMPC_PROFILES_DIR) + "/" + file;
    std::string err;
    auto p = liftmpc::dds::Participant::create(o, &err);
    ASSERT_TRUE(p) << err;
    for (liftmpc::dds::TopicId t : liftmpc::dds::kAllTopics) {
      SCOPED_TRACE(liftmpc::dds::topic_name(t));
      const fdds::DataWriterQos a = p->writer_qos(t), b = liftmpc::dds::default_writer_qos(t);
      const fdds::DataReaderQos c = p->reader_qos(t), d = liftmpc::dds::default_reader_qos(t);
      EXPECT_EQ(a.durability().kind, b.durability().kind);
      EXPECT_EQ(a.reliability().kind, b.reliability().kind);
      EXPECT_EQ(a.history().kind, b.history().kind);
      EXPECT_EQ(a.history().depth, b.history().depth);
      EXPECT_EQ(a.resource_limits().max_instances, 0);
      EXPECT_EQ(c.durability().kind, d.durability().kind);
      EXPECT_EQ(c.reliability().kind, d.reliability().kind);
      EXPECT_EQ(c.history().depth, d.history().depth);
    }
  }
}

TEST_F(DdsTransport, EchoWithShippedShmProfile) {
  echo_through(126, liftmpc::dds::Transport::CONFIGURED, std::string(LIFTMPC_PROFILES_DIR) + "/shm.xml");
}

TEST(DdsContract, HotPathConversionsDoNotAllocateOnceSized) {
  // The service's per-sample conversions: estimate msg -> plain, solution plain -> msg.
  StateEstimate e;
  e.ocp_id = "a_rather_long_ocp_identifier_beyond_sso";
  e.x0.assign(18, 0.5);
  msg::StateEstimate em;
  liftmpc::dds::to_msg(e, em);
  RtiSolution s;
  s.ocp_id = e.ocp_id;
  s.u0.assign(3, 1.0);
  s.U.assign(60, 1.0);
  s.X.assign(378, 1.0);
  s.message = "qp: QP_MAX_ITERATIONS";
  msg::RtiSolution sm;
  StateEstimate dst;
  liftmpc::dds::from_msg(em, dst);  // sizes the destinations once
  liftmpc::dds::to_msg(s, sm);
  liftmpc::test::AllocationCounter counter;
  for (int k = 0; k < 100; ++k) {
    em.sequence(static_cast<uint64_t>(k));
    em.x0()[0] = k;
    liftmpc::dds::from_msg(em, dst);
    s.sequence = static_cast<uint64_t>(k);
    s.message = k % 2 ? "" : "qp: QP_MAX_ITERATIONS";
    liftmpc::dds::to_msg(s, sm);
  }
  EXPECT_EQ(counter.count(), 0u);
  EXPECT_EQ(dst.x0[0], 99.0);
  EXPECT_EQ(sm.sequence(), 99u);
}
