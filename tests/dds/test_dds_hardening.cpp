// liftmpc-service against hostile and careless peers (issue 10): real service
// processes, a raw-DDS test client and a raw Fast DDS publisher, loopback only.
// Each test uses its own domain id (10..29).
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <ctime>
#include <fstream>
#include <map>

#include <fastdds/dds/domain/DomainParticipantFactory.hpp>
#include <fastdds/rtps/transport/UDPv4TransportDescriptor.h>
#include <fastrtps/utils/IPLocator.h>
#include <fastrtps/utils/md5.h>

#include "liftmpc/ocp_validate.hpp"
#include "service_fixture.hpp"
#include "liftmpc/problems.hpp"

namespace {

using namespace liftmpc;
using liftmpc::ddstest::TestClient;
namespace ddstest = liftmpc::ddstest;
namespace fdds = eprosima::fastdds::dds;
using namespace std::chrono_literals;


OcpDefinition robot(const std::string& id, int stages = 2) {
  OcpDefinition d = problems::delta_robot(IntegratorScheme::EXACT_LIFTED, stages, 1);
  d.id = id;
  return d;
}

// Resident set size of a process (kB), from /proc/<pid>/status.
long rss_kb(pid_t pid) {
  std::ifstream f("/proc/" + std::to_string(pid) + "/status");
  std::string line;
  while (std::getline(f, line))
    if (line.rfind("VmRSS:", 0) == 0) return std::atol(line.c_str() + 6);
  return -1;
}

// A Fast DDS participant (shared memory only) that publishes raw bytes under
// the type name of a liftmpc topic: what a buggy or hostile peer can send.
class RawPublisher {
 public:
  struct Sample {
    std::vector<unsigned char> bytes;  // the whole serialized payload, encapsulation included
    std::string key;                   // the key hash is computed from it (MD5)
  };
  class RawType : public fdds::TopicDataType {
   public:
    explicit RawType(const char* name) {
      setName(name);
      m_typeSize = 1 << 20;
      m_isGetKeyDefined = true;
    }
    bool serialize(void* data, eprosima::fastrtps::rtps::SerializedPayload_t* p) override {
      auto* s = static_cast<Sample*>(data);
      if (s->bytes.size() > p->max_size) return false;
      std::memcpy(p->data, s->bytes.data(), s->bytes.size());
      p->length = static_cast<uint32_t>(s->bytes.size());
      return true;
    }
    bool deserialize(eprosima::fastrtps::rtps::SerializedPayload_t*, void*) override { return false; }
    std::function<uint32_t()> getSerializedSizeProvider(void* data) override {
      return [data] { return static_cast<uint32_t>(static_cast<Sample*>(data)->bytes.size()); };
    }
    void* createData() override { return new Sample(); }
    void deleteData(void* d) override { delete static_cast<Sample*>(d); }
    bool getKey(void* data, eprosima::fastrtps::rtps::InstanceHandle_t* h, bool) override {
      const std::string& k = static_cast<Sample*>(data)->key;
      MD5 md5;
      md5.init();
      md5.update(reinterpret_cast<const unsigned char*>(k.data()), static_cast<unsigned int>(k.size()));
      md5.finalize();
      for (int i = 0; i < 16; ++i) h->value[i] = md5.digest[i];
      return true;
    }
  };

  RawPublisher(int domain, liftmpc::dds::TopicId topic) {
    // UDPv4 on 127.0.0.1 with the initial peer 127.0.0.1, as liftmpc's participants.
    auto* f = fdds::DomainParticipantFactory::get_instance();
    fdds::DomainParticipantQos q = f->get_default_participant_qos();
    q.name("liftmpc-raw-publisher");
    q.transport().use_builtin_transports = false;
    auto udp = std::make_shared<eprosima::fastdds::rtps::UDPv4TransportDescriptor>();
    udp->interfaceWhiteList = {"127.0.0.1"};
    q.transport().user_transports.push_back(udp);
    eprosima::fastrtps::rtps::Locator_t peer;
    peer.kind = LOCATOR_KIND_UDPv4;
    eprosima::fastrtps::rtps::IPLocator::setIPv4(peer, 127, 0, 0, 1);
    q.wire_protocol().builtin.initialPeersList.push_back(peer);
    eprosima::fastrtps::rtps::Locator_t meta = peer;
    meta.port = 0;
    q.wire_protocol().builtin.metatrafficUnicastLocatorList.push_back(meta);
    part_ = f->create_participant(domain, q);
    if (!part_) throw std::runtime_error("raw participant");
    fdds::TypeSupport type(new RawType(liftmpc::dds::type_name(topic)));
    type.register_type(part_);
    topic_ = part_->create_topic(liftmpc::dds::topic_name(topic), liftmpc::dds::type_name(topic), fdds::TOPIC_QOS_DEFAULT);
    pub_ = part_->create_publisher(fdds::PUBLISHER_QOS_DEFAULT);
    writer_ = pub_->create_datawriter(topic_, liftmpc::dds::default_writer_qos(topic), nullptr, fdds::StatusMask::none());
    if (!topic_ || !pub_ || !writer_) throw std::runtime_error("raw writer");
  }
  ~RawPublisher() {
    part_->delete_contained_entities();
    fdds::DomainParticipantFactory::get_instance()->delete_participant(part_);
  }
  bool wait_matched(std::chrono::milliseconds timeout) {
    const auto deadline = std::chrono::steady_clock::now() + timeout;
    while (std::chrono::steady_clock::now() < deadline) {
      fdds::PublicationMatchedStatus st;
      writer_->get_publication_matched_status(st);
      if (st.current_count > 0) return true;
      std::this_thread::sleep_for(std::chrono::milliseconds(10));
    }
    return false;
  }
  void write(Sample s) {
    if (!writer_->write(&s)) throw std::runtime_error("raw write failed");
  }

 private:
  fdds::DomainParticipant* part_ = nullptr;
  fdds::Topic* topic_ = nullptr;
  fdds::Publisher* pub_ = nullptr;
  fdds::DataWriter* writer_ = nullptr;
};

class Hardening : public liftmpc::ddstest::ServiceFixture {
 protected:
  OcpStatus define(TestClient& c, const OcpDefinition& d) { return define_and_wait(c, d); }
};

// Bytes of a sample whose encapsulation (first two bytes) no CDR reader knows.
std::vector<unsigned char> bad_encapsulation() {
  return {0x7f, 0x7f, 0x00, 0x00, 0x05, 0x00, 0x00, 0x00, 'r', 'o', 'b', 'o', 't', 0x00, 0x00, 0x00};
}

TEST_F(Hardening, BadCdrEncapsulationOnDefinitionAndEstimateDoesNotKillTheService) {
  start_service(10);
  TestClient c(10);
  ASSERT_TRUE(c.wait_service());
  ASSERT_TRUE(c.ping());
  ASSERT_EQ(define(c, robot("robot")).code, OcpStatusCode::ACCEPTED);
  {
    RawPublisher est(10, liftmpc::dds::TopicId::ESTIMATE), def(10, liftmpc::dds::TopicId::DEFINITION);
    ASSERT_TRUE(est.wait_matched(15s));
    ASSERT_TRUE(def.wait_matched(15s));
    std::this_thread::sleep_for(300ms);  // both directions matched (the reader side too)
    for (int i = 0; i < 5; ++i) {
      est.write({bad_encapsulation(), "robot"});
      def.write({bad_encapsulation(), "robot"});
      // Truncated: a valid encapsulation, then a string length beyond the payload.
      est.write({{0x00, 0x01, 0x00, 0x00, 0xff, 0xff, 0xff, 0x7f, 'x'}, "x"});
      def.write({{0x00, 0x01, 0x00, 0x00}, "y"});
    }
    std::this_thread::sleep_for(500ms);
  }
  ASSERT_TRUE(service_.alive()) << "the service died on a bad sample";
  // Still serving, the OCP is still there.
  const RtiSolution s = c.solve(ddstest::delta_robot_estimate("robot", 1));
  EXPECT_EQ(s.status, SolveStatus::SUCCESS) << s.message;
  EXPECT_EQ(s.u0.size(), 3u);
}

TEST_F(Hardening, KeysAtAndBeyondTheIdLimitAreAnsweredNotFatal) {
  start_service(11);
  TestClient c(11);
  ASSERT_TRUE(c.wait_service());
  ASSERT_TRUE(c.ping());
  // kMaxIdLength (liftmpc/limits.hpp) = 128: the longest id a definition may have.
  for (std::size_t n : {kMaxIdLength, kMaxIdLength + 1, std::size_t{255}, std::size_t{256}, std::size_t{300},
                        std::size_t{5000}}) {
    const std::string id(n, 'k');
    // Estimate for an unknown long id: answered UNKNOWN_OCP (the answer's key is as long).
    StateEstimate e = ddstest::delta_robot_estimate(id, n);
    const RtiSolution s = c.solve(e, 10s);
    EXPECT_EQ(s.status, SolveStatus::UNKNOWN_OCP) << n;
    EXPECT_EQ(s.ocp_id, id);
    EXPECT_TRUE(s.u0.empty() && s.U.empty() && s.X.empty());
    // A definition with that id: rejected above the id limit, with the field.
    OcpDefinition d = robot(id);
    const OcpStatus st = define(c, d);
    if (n <= kMaxIdLength) {
      EXPECT_EQ(st.code, OcpStatusCode::ACCEPTED) << n << ": " << st.message;
    } else {
      EXPECT_EQ(st.code, OcpStatusCode::REJECTED) << n;
      EXPECT_NE(st.message.find("id: longer than " + std::to_string(kMaxIdLength) + " characters (" +
                                std::to_string(n) + ")"),
                std::string::npos)
          << st.message;
    }
    ASSERT_TRUE(service_.alive()) << "died on a key of " << n << " characters";
  }
  // Served afterwards.
  const RtiSolution s = c.solve(ddstest::delta_robot_estimate(std::string(kMaxIdLength, 'k'), 1));
  EXPECT_EQ(s.status, SolveStatus::SUCCESS) << s.message;
}

TEST_F(Hardening, OversizedEstimatesAreDroppedOrAnsweredAndTheMemoryIsGivenBack) {
  start_service(12);
  TestClient c(12);
  ASSERT_TRUE(c.wait_service());
  ASSERT_TRUE(c.ping());
  ASSERT_EQ(define(c, robot("robot")).code, OcpStatusCode::ACCEPTED);
  uint64_t seq = 0;
  for (int i = 0; i < 20; ++i) ASSERT_EQ(c.solve(ddstest::delta_robot_estimate("robot", ++seq)).status, SolveStatus::SUCCESS);
  const long base = rss_kb(service_.pid());
  ASSERT_GT(base, 0);
  // 10^7 doubles (80 MB): larger than the estimate topic's maximum sample size
  // (4 MiB): dropped by the reader before anything is allocated for it.
  {
    StateEstimate big = ddstest::delta_robot_estimate("robot", ++seq);
    big.x0.assign(10000000, 1.0);
    c.send(big);
  }
  // 400000 doubles (3.2 MB, below the maximum): answered INVALID_INPUT, repeatedly.
  for (int i = 0; i < 10; ++i) {
    StateEstimate big = ddstest::delta_robot_estimate("robot", ++seq);
    big.x0.assign(400000, 1.0);
    const RtiSolution s = c.solve(big, 30s);
    EXPECT_EQ(s.status, SolveStatus::INVALID_INPUT);
    EXPECT_NE(s.message.find("x0"), std::string::npos) << s.message;
    EXPECT_TRUE(s.u0.empty() && s.U.empty() && s.X.empty());
  }
  for (int i = 0; i < 5; ++i) ASSERT_EQ(c.solve(ddstest::delta_robot_estimate("robot", ++seq)).status, SolveStatus::SUCCESS);
  std::this_thread::sleep_for(300ms);
  const long after = rss_kb(service_.pid());
  std::cerr << "service RSS: " << base << " kB before, " << after << " kB after the oversized estimates\n";
  // Bound: 32 MB. Measured growth: 3.6 MB alone; 12.5-16 MB when the suite runs at -j2 on a
  // loaded host (more samples in flight at once). Without giving memory back, the growth was
  // 305 MB (issue 10), so this bound still fails on the bug.
  EXPECT_LT(after - base, 32 * 1024) << "the service kept the memory of the oversized samples";
  ASSERT_TRUE(service_.alive());
}

TEST_F(Hardening, DefineSolveRemove2000IdsKeepsRssFlat) {
  // --retire-ms 1000: the writer instances of removed ids are unregistered 1 s
  // after their REMOVED status (default 10 s), so that the test can wait for it.
  start_service(13, {"--retire-ms", "1000"});
  TestClient c(13);
  ASSERT_TRUE(c.wait_service());
  ASSERT_TRUE(c.ping());
  OcpDefinition d = robot("x", 1);
  d.N = 5;
  auto cycle = [&](int from, int to) {
    // Batches of 20 ids: define, solve once, remove, and (as liftmpc::client
    // does after REMOVED) unregister the client's instances of the id.
    for (int b = from; b < to; b += 20) {
      for (int i = b; i < b + 20; ++i) {
        d.id = "ocp-" + std::to_string(i);
        c.define(d);
      }
      for (int i = b; i < b + 20; ++i) {
        const std::string id = "ocp-" + std::to_string(i);
        OcpStatus st;
        ASSERT_TRUE(c.wait_status(id, &st, 30s)) << id;
        ASSERT_EQ(st.code, OcpStatusCode::ACCEPTED) << st.message;
        ASSERT_EQ(c.solve(ddstest::delta_robot_estimate(id, 1)).status, SolveStatus::SUCCESS);
        c.remove(id);
      }
      for (int i = b; i < b + 20; ++i) {
        const std::string id = "ocp-" + std::to_string(i);
        OcpStatus st;
        ASSERT_TRUE(c.wait_status(id, &st, 30s, 1)) << id;
        ASSERT_EQ(st.code, OcpStatusCode::REMOVED);
        c.forget(id);
      }
    }
  };
  // RSS once the last batch's instances were retired (1 s) and that was acknowledged.
  auto settled_rss = [&] {
    std::this_thread::sleep_for(2500ms);
    return rss_kb(service_.pid());
  };
  constexpr int kWarmUp = 400, kBatch = 400, kBatches = 4;
  cycle(0, kWarmUp);  // warm-up: pools, maps and the heap reach their working size
  ASSERT_FALSE(HasFatalFailure());
  std::vector<long> rss{settled_rss()};
  for (int k = 0; k < kBatches; ++k) {
    cycle(kWarmUp + k * kBatch, kWarmUp + (k + 1) * kBatch);
    ASSERT_FALSE(HasFatalFailure());
    rss.push_back(settled_rss());
  }
  std::string trace;
  for (long r : rss) trace += " " + std::to_string(r);
  const double per_id = static_cast<double>(rss.back() - rss.front()) * 1024.0 / (kBatch * kBatches);
  // The median of the batches' growths: a leak grows every batch alike, the heap's
  // noise comes as a single step (one batch of 4 grew 1072 kB, the others 216-284 kB,
  // in a suite run at load 12: 1157 bytes per id on the total, 665 on the median).
  std::vector<long> growth;
  for (std::size_t k = 1; k < rss.size(); ++k) growth.push_back(rss[k] - rss[k - 1]);
  std::sort(growth.begin(), growth.end());
  const double median_kb = growth.size() % 2 ? static_cast<double>(growth[growth.size() / 2])
                                             : 0.5 * static_cast<double>(growth[growth.size() / 2 - 1] +
                                                                         growth[growth.size() / 2]);
  const double median_per_id = median_kb * 1024.0 / kBatch;
  std::cerr << "service RSS (kB) after the warm-up and after each batch of " << kBatch << " ids:" << trace << " ("
            << per_id << " bytes per id in all, " << median_per_id << " on the median batch)\n";
  // Before the retirement of writer instances (and with clients that kept
  // theirs registered) every id left 4-7 KB behind (Fast DDS's per-instance
  // state; docs/dds.md "Removed ids"): 1.6-2.8 MB in every batch of 400 ids. Flat
  // now: the bound (1 KB per id on the median batch, 2 KB per id in all) leaves room
  // for the heap's noise only.
  EXPECT_LT(median_per_id, 1024.0) << "the service keeps memory per removed id:" << trace;
  EXPECT_LT(per_id, 2048.0) << "the service keeps memory per removed id:" << trace;
}

// A TestClient that can wait until the service acknowledged everything its
// writers hold (unregistrations included).
class AckedClient : public TestClient {
 public:
  using TestClient::TestClient;
  bool wait_acknowledged(std::chrono::milliseconds timeout) {
    const eprosima::fastrtps::Duration_t d(static_cast<double>(timeout.count()) * 1e-3);
    bool all = true;
    for (fdds::DataWriter* w : {def_w_, rem_w_, est_w_})
      all = liftmpc::dds::ok(w->wait_for_acknowledgments(d)) && all;
    return all;
  }
};

TEST_F(Hardening, ThousandsOfBogusIdsAreAnsweredAndNotKept) {
  // Issue 10 "memory that is kept": definitions and estimates under thousands of
  // distinct bogus ids (what a hostile or buggy peer sends). Every request gets
  // its answer (REJECTED status, UNKNOWN_OCP solution), and nothing of the ids
  // stays in the service once they are retired (--retire-ms after the answer):
  // not the REJECTED statuses (TRANSIENT_LOCAL status writer), not the
  // definitions. The sender unregisters its instances as liftmpc::client does
  // (a sender that never does is the next test).
  start_service(19, {"--retire-ms", "1000"});
  AckedClient c(19);
  ASSERT_TRUE(c.wait_service());
  ASSERT_TRUE(c.ping());
  OcpDefinition bad = robot("x", 1);
  bad.N = 0;  // invalid: REJECTED "N: must be in 1..2000, got 0"
  uint64_t rejected = 0, unknown = 0;
  auto cycle = [&](int from, int to) {
    for (int b = from; b < to; b += 50) {
      for (int i = b; i < b + 50; ++i) {
        bad.id = "bogus-def-" + std::to_string(i);
        c.define(bad);
        c.send(ddstest::delta_robot_estimate("bogus-est-" + std::to_string(i), 1));
      }
      for (int i = b; i < b + 50; ++i) {
        const std::string id = "bogus-def-" + std::to_string(i);
        OcpStatus st;
        ASSERT_TRUE(c.wait_status(id, &st, 30s)) << "no status for " << id;
        ASSERT_EQ(st.code, OcpStatusCode::REJECTED) << st.message;
        ASSERT_NE(st.message.find("N: must be in"), std::string::npos) << st.message;
        ++rejected;
        RtiSolution s;
        ASSERT_TRUE(c.wait_solution("bogus-est-" + std::to_string(i), 1, &s, 30s)) << i;
        ASSERT_EQ(s.status, SolveStatus::UNKNOWN_OCP);
        ++unknown;
        c.forget(id);
        c.forget("bogus-est-" + std::to_string(i));
      }
    }
  };
  auto settled_rss = [&] {
    std::this_thread::sleep_for(2500ms);  // retired after 1 s, acknowledged within a few heartbeats
    return rss_kb(service_.pid());
  };
  constexpr int kWarmUp = 1500, kBatch = 1000, kBatches = 3;  // warm-up > the 1024 rejections the table remembers
  cycle(0, kWarmUp);
  ASSERT_FALSE(HasFatalFailure());
  std::vector<long> rss{settled_rss()};
  for (int k = 0; k < kBatches; ++k) {
    cycle(kWarmUp + k * kBatch, kWarmUp + (k + 1) * kBatch);
    ASSERT_FALSE(HasFatalFailure());
    rss.push_back(settled_rss());
  }
  EXPECT_EQ(rejected, static_cast<uint64_t>(kWarmUp + kBatch * kBatches));
  EXPECT_EQ(unknown, rejected);
  std::string trace;
  for (long r : rss) trace += " " + std::to_string(r);
  // Per bogus id = one rejected definition + one unknown estimate: the median of
  // the three batches' growth. The heap can grow once by 1.2-1.5 MB in one batch
  // (seen in batch 1 and in batch 2 under a full parallel suite run, the other
  // batches -36..+0 kB: a new malloc arena or the retirement's tables reaching
  // their peak size at that load); a per-id cost grows every batch.
  std::vector<long> growth;
  for (std::size_t k = 1; k < rss.size(); ++k) growth.push_back(rss[k] - rss[k - 1]);
  std::sort(growth.begin(), growth.end());
  const double per_id = static_cast<double>(growth[growth.size() / 2]) * 1024.0 / kBatch;
  std::cerr << "service RSS (kB) after the warm-up and after each batch of " << kBatch << " bogus ids:" << trace
            << " (" << per_id << " bytes per id)\n";
  // Before: every rejected id kept its REJECTED status in the status writer and
  // its definition in the service (measured: see docs/dds.md "Removed ids").
  // Measured now: -26 to -37 bytes per id (load 6-9). Before: 12.4 KB per id (every batch).
  // Under a parallel build (load 12-14) the batches grew +376, -148 and +596 kB
  // (median 385 bytes per id: growth of both signs, heap noise, not a per-id
  // cost); the limit of 1 KB per id still fails the old 12.4 KB per id by 12x.
  EXPECT_LT(per_id, 1024.0) << "the service keeps memory per rejected id:" << trace;
  // A late joiner is not given the REJECTED statuses of the retired ids.
  AckedClient late(19);
  ASSERT_TRUE(late.wait_service());
  ASSERT_TRUE(late.ping());
  std::this_thread::sleep_for(1000ms);  // the transient-local replay has arrived by now
  std::size_t replayed = 0;
  for (int i = 0; i < kWarmUp + kBatch * kBatches; i += 97) replayed += late.status_count("bogus-def-" + std::to_string(i));
  EXPECT_EQ(replayed, 0u) << "REJECTED statuses of retired ids were replayed to a late joiner";
  // A valid OCP is still served.
  OcpDefinition good = robot("good", 1);
  good.N = 5;
  ASSERT_EQ(define_and_wait(c, good).code, OcpStatusCode::ACCEPTED);
  EXPECT_EQ(c.solve(ddstest::delta_robot_estimate("good", 1)).status, SolveStatus::SUCCESS);
  // Leave the clients' writer histories empty before they are destroyed: Fast DDS
  // 2.9 releases a writer's samples on deletion without its lock while the
  // periodic heartbeat may still walk the history (upstream fix eProsima/Fast-DDS
  // #4076, 2.13); with holes in the history (thousands of unregistered ids) that
  // walk never ended once here (docs/dds.md "Removed ids").
  c.forget("good");
  c.forget(TestClient::kPing);
  late.forget(TestClient::kPing);
  // Until the unregistrations are acknowledged (the histories are empty then):
  // a fixed 1.5 s was a guess that a starved service (or a writer waiting for
  // its next 3 s heartbeat) can exceed.
  EXPECT_TRUE(c.wait_acknowledged(20s)) << "the service did not acknowledge the client's last samples";
  EXPECT_TRUE(late.wait_acknowledged(20s)) << "the service did not acknowledge the late client's last samples";
}

TEST_F(Hardening, APeerThatNeverUnregistersIsBoundedByMaxIds) {
  // Issue 10: a peer that solves distinct ids and never unregisters its
  // instances (a non-liftmpc peer, a careless one) keeps Fast DDS's per-instance
  // state alive in the service's readers (~0.3 KB per id and reader). The
  // readers hold at most --max-ids instances: beyond, samples of new ids are
  // dropped by Fast DDS (logged, naming the option) while the old ones stay
  // registered; when the peer leaves, its instances are freed and new ids are
  // served again. docs/dds.md "Removed ids".
  constexpr int kCap = 300;
  start_service(20, {"--retire-ms", "1000", "--max-ids", std::to_string(kCap)});
  auto p = std::make_unique<TestClient>(20);
  ASSERT_TRUE(p->wait_service());
  ASSERT_TRUE(p->ping());  // the ping id is one instance of the estimate reader
  constexpr int kDefined = 40, kBelow = 200, kBeyond = 3000;
  // Below the limit: ids defined, solved and removed (never unregistered: their
  // instances stay registered in the definition, removal and estimate readers)...
  OcpDefinition d = robot("x", 1);
  d.N = 5;
  for (int i = 0; i < kDefined; ++i) {
    d.id = "careless-ocp-" + std::to_string(i);
    ASSERT_EQ(define_and_wait(*p, d).code, OcpStatusCode::ACCEPTED) << d.id;
    ASSERT_EQ(p->solve(ddstest::delta_robot_estimate(d.id, 1)).status, SolveStatus::SUCCESS) << d.id;
    const std::size_t before = p->status_count(d.id);
    p->remove(d.id);
    OcpStatus st;
    ASSERT_TRUE(p->wait_status(d.id, &st, 30s, before)) << d.id;
    ASSERT_EQ(st.code, OcpStatusCode::REMOVED) << d.id;
  }
  // ... and estimates for unknown ids.
  for (int i = 0; i < kBelow; ++i) {
    const std::string id = "careless-" + std::to_string(i);
    RtiSolution s = p->solve(ddstest::delta_robot_estimate(id, 1), 30s);
    ASSERT_EQ(s.status, SolveStatus::UNKNOWN_OCP) << id;
  }
  std::this_thread::sleep_for(2500ms);
  const long r0 = rss_kb(service_.pid());
  for (int i = kBelow; i < kBelow + kBeyond; ++i) {
    p->send(ddstest::delta_robot_estimate("careless-" + std::to_string(i), 1));
    if (i % 100 == 0) std::this_thread::sleep_for(20ms);
  }
  std::this_thread::sleep_for(2500ms);
  const long r1 = rss_kb(service_.pid());
  const std::size_t answered = p->solutions_received();
  const double per_id = static_cast<double>(r1 - r0) * 1024.0 / kBeyond;
  std::cerr << "never-unregistering peer: " << answered << " of " << kDefined + kBelow + kBeyond
            << " distinct ids answered with --max-ids " << kCap << "; service RSS " << r0 << " -> " << r1
            << " kB over the " << kBeyond << " ids beyond (" << per_id << " bytes per id)\n";
  EXPECT_GE(answered, static_cast<std::size_t>(kDefined + kBelow));
  EXPECT_LE(answered, static_cast<std::size_t>(kCap)) << "more ids than --max-ids were taken";
  EXPECT_LT(per_id, 200.0) << "the service's readers grow beyond --max-ids";
  EXPECT_NE(service_.log().find("--max-ids"), std::string::npos) << "the overflow is not logged";
  // The peer leaves: its instances are no longer registered, new ids are served.
  p.reset();
  TestClient q(20);
  ASSERT_TRUE(q.wait_service());
  ASSERT_TRUE(q.ping());
  d.id = "after";
  ASSERT_EQ(define_and_wait(q, d).code, OcpStatusCode::ACCEPTED);
  EXPECT_EQ(q.solve(ddstest::delta_robot_estimate("after", 1)).status, SolveStatus::SUCCESS);
  for (int i = 0; i < 20; ++i)
    EXPECT_EQ(q.solve(ddstest::delta_robot_estimate("fresh-" + std::to_string(i), 1), 10s).status,
              SolveStatus::UNKNOWN_OCP);
}

TEST_F(Hardening, RemovedIdsAreForgottenByLateJoinersButARedefinedOneIsNot) {
  // The retirement of writer instances (docs/dds.md "Removed ids"): the REMOVED
  // status reaches the client that removed the id; once retired, a client that
  // joins later sees no status of the removed id (the TRANSIENT_LOCAL status
  // writer forgot it), while an id removed and defined again within the delay
  // keeps its ACCEPTED status for late joiners, and both keep being served.
  start_service(17, {"--retire-ms", "1000"});
  TestClient c(17);
  ASSERT_TRUE(c.wait_service());
  ASSERT_TRUE(c.ping());
  OcpDefinition gone = robot("gone", 1), back = robot("back", 1);
  gone.N = back.N = 5;
  ASSERT_EQ(define_and_wait(c, gone).code, OcpStatusCode::ACCEPTED);
  ASSERT_EQ(define_and_wait(c, back).code, OcpStatusCode::ACCEPTED);
  ASSERT_EQ(c.solve(ddstest::delta_robot_estimate("gone", 1)).status, SolveStatus::SUCCESS);
  for (const char* id : {"gone", "back"}) {
    const std::size_t before = c.status_count(id);
    c.remove(id);
    OcpStatus st;
    ASSERT_TRUE(c.wait_status(id, &st, 30s, before)) << id;
    EXPECT_EQ(st.code, OcpStatusCode::REMOVED) << id;
  }
  ASSERT_EQ(define_and_wait(c, back).code, OcpStatusCode::ACCEPTED);  // within the 1 s
  std::this_thread::sleep_for(2500ms);  // both retirements are due: only 'gone' may go
  EXPECT_EQ(c.solve(ddstest::delta_robot_estimate("back", 1)).status, SolveStatus::SUCCESS);
  EXPECT_EQ(c.solve(ddstest::delta_robot_estimate("gone", 2)).status, SolveStatus::UNKNOWN_OCP);

  TestClient late(17);
  ASSERT_TRUE(late.wait_service());
  ASSERT_TRUE(late.ping());
  OcpStatus st;
  ASSERT_TRUE(late.wait_status("back", &st, 10s)) << "a late joiner must see the status of a live OCP";
  EXPECT_EQ(st.code, OcpStatusCode::ACCEPTED);
  std::this_thread::sleep_for(500ms);  // the transient-local replay has arrived by now
  EXPECT_EQ(late.status_count("gone"), 0u) << "the removed id's status was replayed to a late joiner";
  EXPECT_EQ(late.solve(ddstest::delta_robot_estimate("back", 3)).status, SolveStatus::SUCCESS);
}

TEST_F(Hardening, ShmOnlyServiceRecoversFromThreeSigkillsInARow) {
  // Issue 10 part 7 on shared memory alone: before the shared-memory health
  // check of 10 s (docs/dds.md "Participants"), a restarted shm-only service
  // stayed deaf to its client in 4 of 7 restarts (liftmpc-bench restart).
  start_service(18, {"--transport", "shm"});
  TestClient c(18, liftmpc::dds::Transport::SHM);
  ASSERT_TRUE(c.wait_service());
  ASSERT_TRUE(c.ping());
  OcpDefinition def = robot("phoenix", 1);
  def.N = 5;
  ASSERT_EQ(define_and_wait(c, def).code, OcpStatusCode::ACCEPTED);
  uint64_t seq = 1;
  ASSERT_EQ(c.solve(ddstest::delta_robot_estimate(def.id, seq)).status, SolveStatus::SUCCESS);
  for (int round = 1; round <= 3; ++round) {
    const std::size_t statuses = c.status_count(def.id);
    service_.kill9();
    std::this_thread::sleep_for(200ms);
    const auto t0 = std::chrono::steady_clock::now();
    start_service(18, {"--transport", "shm"});
    OcpStatus st;
    ASSERT_TRUE(c.wait_status(def.id, &st, 30s, statuses)) << "round " << round << ": no status from the new service";
    EXPECT_EQ(st.code, OcpStatusCode::ACCEPTED) << st.message;
    bool answered = false;
    while (!answered && std::chrono::steady_clock::now() - t0 < 30s) {
      c.send(ddstest::delta_robot_estimate(def.id, ++seq));
      answered = c.wait_solution(def.id, seq, nullptr, 200ms);
    }
    ASSERT_TRUE(answered) << "round " << round << ": the restarted shm-only service never answered";
    const double ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
    std::cerr << "round " << round << ": first answer " << ms << " ms after the restart\n";
    // Goal 1 s (liftmpc-bench restart: median 0.2-0.3 s on the default transport). On
    // shared memory only, a SIGKILL that lands while the killed service holds a port's
    // lock stalls every writer to that port until Fast DDS's health check (10 s here)
    // marks it broken (docs/scale-out.md, "Hot standby on one host"): seen once in ~25
    // loaded suite runs, 10.7 s in round 3. This test checks the recovery; 15 s covers
    // that documented stall and still fails a service that never comes back.
    EXPECT_LT(ms, 15000.0) << "round " << round;
  }
}

TEST_F(Hardening, DefinitionBeyondTheMemoryBudgetIsRejectedNamingTheBudget) {
  start_service(14, {"--memory-budget-mb", "40"});
  TestClient c(14);
  ASSERT_TRUE(c.wait_service());
  ASSERT_TRUE(c.ping());
  OcpDefinition small = robot("small");
  ASSERT_EQ(define(c, small).code, OcpStatusCode::ACCEPTED);
  OcpDefinition big = robot("big", 4);
  // N = 1000 (the Riccati path, linear in N): the estimate of what the solver would hold
  // (check_ocp, within 20% of the real heap: tests/ocp/test_memory_estimate) is above 40 MB.
  // (N = 400 was above it by the old hand formula, not by what the solver allocates.)
  big.N = 1000;
  ASSERT_GT(check_ocp(big).memory_bytes, 40.0 * 1024 * 1024);
  const OcpStatus st = define(c, big);
  EXPECT_EQ(st.code, OcpStatusCode::REJECTED);
  EXPECT_NE(st.message.find("memory budget"), std::string::npos) << st.message;
  EXPECT_NE(st.message.find("40 MB"), std::string::npos) << st.message;
  EXPECT_NE(st.message.find("--memory-budget-mb"), std::string::npos) << st.message;
  // The accepted one keeps running.
  EXPECT_EQ(c.solve(ddstest::delta_robot_estimate("small", 1)).status, SolveStatus::SUCCESS);
  const RtiSolution s = c.solve(ddstest::delta_robot_estimate("big", 1));
  EXPECT_EQ(s.status, SolveStatus::UNKNOWN_OCP);
  EXPECT_NE(s.message.find("memory budget"), std::string::npos) << s.message;
}

TEST_F(Hardening, ErrorSolutionsCarryNoStaleTrajectory) {
  start_service(15);
  TestClient c(15);
  ASSERT_TRUE(c.wait_service());
  ASSERT_TRUE(c.ping());
  ASSERT_EQ(define(c, robot("robot")).code, OcpStatusCode::ACCEPTED);
  RtiSolution s = c.solve(ddstest::delta_robot_estimate("robot", 1));
  ASSERT_EQ(s.status, SolveStatus::SUCCESS);
  ASSERT_EQ(s.u0.size(), 3u);
  StateEstimate wrong = ddstest::delta_robot_estimate("robot", 2);
  wrong.x0.resize(5);
  s = c.solve(wrong);
  EXPECT_EQ(s.status, SolveStatus::INVALID_INPUT);
  EXPECT_TRUE(s.u0.empty()) << s.u0.size();
  EXPECT_TRUE(s.U.empty());
  EXPECT_TRUE(s.X.empty());
  StateEstimate nan = ddstest::delta_robot_estimate("robot", 3);
  nan.x0[2] = std::nan("");
  s = c.solve(nan);
  EXPECT_EQ(s.status, SolveStatus::INVALID_INPUT);
  EXPECT_TRUE(s.u0.empty() && s.U.empty() && s.X.empty());
  s = c.solve(ddstest::delta_robot_estimate("robot", 4));
  EXPECT_EQ(s.status, SolveStatus::SUCCESS);
  EXPECT_EQ(s.u0.size(), 3u);
}

TEST_F(Hardening, OverloadIsAnsweredEveryEstimateExactlyOnce) {
  // One worker, no inline feedback, short queue wait: 12 robots with N = 100 at 50 Hz
  // need ~4x what one worker gives (preparation ~7 ms each on this machine kind); with
  // 6 robots at N = 60 a quiet machine kept up and nothing was overloaded.
  start_service(16, {"--threads", "1", "--inline-limit-us", "0", "--max-wait-ms", "40", "--queue", "8"});
  TestClient c(16);
  ASSERT_TRUE(c.wait_service());
  ASSERT_TRUE(c.ping());
  const int K = 12, samples = 50;
  for (int k = 0; k < K; ++k) {
    OcpDefinition d = robot("r" + std::to_string(k), 4);
    d.N = 100;
    ASSERT_EQ(define(c, d).code, OcpStatusCode::ACCEPTED);
  }
  auto next = std::chrono::steady_clock::now();
  for (int i = 1; i <= samples; ++i) {
    for (int k = 0; k < K; ++k) c.send(ddstest::delta_robot_estimate("r" + std::to_string(k), i));
    next += 20ms;
    std::this_thread::sleep_until(next);
  }
  ASSERT_TRUE(c.wait_solutions(K * samples, 20s)) << c.solutions().size() << " of " << K * samples << " answered";
  int ok = 0, not_ready = 0, other = 0;
  for (const auto& [key, s] : c.solutions()) {
    if (s.status == SolveStatus::SUCCESS)
      ++ok;
    else if (s.status == SolveStatus::OVERLOADED && s.message.find("overloaded") != std::string::npos)
      ++not_ready;
    else
      ++other;
    if (s.status != SolveStatus::SUCCESS) {
      EXPECT_TRUE(s.u0.empty() && s.X.empty());
    }
  }
  std::cerr << "overload: " << ok << " solved, " << not_ready << " OVERLOADED, " << other << " other, of "
            << K * samples << "\n";
  EXPECT_EQ(ok + not_ready + other, K * samples);
  EXPECT_EQ(c.solutions_received(), static_cast<std::size_t>(K * samples)) << "an estimate was answered twice";
  EXPECT_GT(not_ready, 0) << "not overloaded: make the OCPs longer";
  EXPECT_GT(ok, 0);
  EXPECT_EQ(other, 0);
}

// A client that cannot lose an estimate itself: its estimate writer and its
// solution reader keep 4096 samples per OCP (more than the test sends), so an
// estimate without an answer was lost or left unanswered by the service. It
// records, per (ocp, sequence), the send time and each answer's arrival time.
class DeepClient : public fdds::DataReaderListener {
 public:
  explicit DeepClient(int domain) {
    liftmpc::dds::ParticipantOptions o;
    o.domain_id = domain;
    o.name = "liftmpc-test-deep-client";
    o.history_depth = 4096;
    std::string err;
    part_ = liftmpc::dds::Participant::create(o, &err);
    if (!part_) throw std::runtime_error("deep client: " + err);
    est_w_ = part_->create_writer(liftmpc::dds::TopicId::ESTIMATE);
    sol_r_ = part_->create_reader(liftmpc::dds::TopicId::SOLUTION, this,
                                  fdds::StatusMask::data_available() << fdds::StatusMask::sample_lost());
    if (!est_w_ || !sol_r_) throw std::runtime_error("deep client: endpoints");
  }
  ~DeepClient() override { part_.reset(); }
  struct Record {
    double sent_us = 0;
    std::vector<std::pair<double, SolveStatus>> answers;  // arrival (steady us), status
  };
  static double now_us() {
    return std::chrono::duration<double, std::micro>(std::chrono::steady_clock::now().time_since_epoch()).count();
  }
  /// Sends "__ping__" estimates until one is answered (both directions matched).
  bool ping(std::chrono::milliseconds timeout) {
    const auto deadline = std::chrono::steady_clock::now() + timeout;
    for (uint64_t seq = 1; std::chrono::steady_clock::now() < deadline; ++seq) {
      StateEstimate e;
      e.ocp_id = "__ping__";
      e.sequence = seq;
      e.x0 = {0.0};
      send(e);
      std::unique_lock<std::mutex> l(m_);
      if (cv_.wait_for(l, 200ms, [&] { return pings_ > 0; })) return true;
    }
    return false;
  }
  void send(const StateEstimate& e) {
    msg::StateEstimate m;
    liftmpc::dds::to_msg(e, m);
    if (e.ocp_id != "__ping__") {
      std::lock_guard<std::mutex> l(m_);
      records_[{e.ocp_id, e.sequence}].sent_us = now_us();
    }
    if (!part_->write(est_w_, &m)) throw std::runtime_error("deep client: write failed");
  }
  bool wait_answered(std::size_t n, std::chrono::milliseconds timeout) {
    std::unique_lock<std::mutex> l(m_);
    return cv_.wait_for(l, timeout, [&] { return answered_ >= n; });
  }
  std::map<std::pair<std::string, uint64_t>, Record> records() {
    std::lock_guard<std::mutex> l(m_);
    return records_;
  }
  void on_data_available(fdds::DataReader* r) override {
    msg::RtiSolution m;
    fdds::SampleInfo info;
    while (liftmpc::dds::ok(r->take_next_sample(&m, &info))) {
      if (!info.valid_data) continue;
      const double t = now_us();
      std::lock_guard<std::mutex> l(m_);
      if (m.ocp_id() == "__ping__") {
        ++pings_;
        continue;
      }
      Record& rec = records_[{m.ocp_id(), m.sequence()}];
      if (rec.answers.empty()) ++answered_;
      rec.answers.emplace_back(t, static_cast<SolveStatus>(m.status()));
    }
    cv_.notify_all();
  }
  void on_sample_lost(fdds::DataReader*, const fdds::SampleLostStatus& st) override {
    lost_.store(st.total_count);
  }
  int lost() const { return lost_.load(); }
  /// The service's own count of answered estimates of ids starting with `prefix`
  /// (samples + errors of its diagnostics samples, one a period): the first that
  /// reaches `at_least`, else the last within `timeout`; -1 when none arrived.
  long service_answered(const std::string& prefix, std::chrono::milliseconds timeout, long at_least = 0) {
    fdds::DataReader* r = part_->create_reader(liftmpc::dds::TopicId::DIAGNOSTICS, nullptr, fdds::StatusMask::none());
    if (r == nullptr) return -1;
    long n = -1;
    const auto deadline = std::chrono::steady_clock::now() + timeout;
    msg::ServiceDiagnostics m;
    fdds::SampleInfo info;
    while (std::chrono::steady_clock::now() < deadline && n < at_least) {
      while (liftmpc::dds::ok(r->take_next_sample(&m, &info)))
        if (info.valid_data) {
          ServiceDiagnostics d;
          liftmpc::dds::from_msg(m, d);
          n = 0;
          for (const auto& o : d.ocps)
            if (o.ocp.rfind(prefix, 0) == 0) n += static_cast<long>(o.samples + o.errors);
        }
      if (n >= 0 && at_least == 0) break;
      std::this_thread::sleep_for(50ms);
    }
    part_->delete_reader(r);
    return n;
  }

 private:
  std::atomic<int> lost_{0};
  std::unique_ptr<liftmpc::dds::Participant> part_;
  fdds::DataWriter* est_w_ = nullptr;
  fdds::DataReader* sol_r_ = nullptr;
  std::mutex m_;
  std::condition_variable cv_;
  std::map<std::pair<std::string, uint64_t>, Record> records_;
  std::size_t answered_ = 0, pings_ = 0;
};

TEST_F(Hardening, HeavyOverloadAnswersEveryEstimateOnceWithinTheWaitBound) {
  // issue 10 part 3: 24 delta robots (S = 4, N = 60, two with N = 400) at
  // 50 Hz on one worker need several times what it gives. Every estimate must get exactly one
  // answer, and no answer may come later than --max-wait-ms (300) plus a
  // bound (2000 ms: the deadline thread's tick, the write, and the
  // scheduling of this shared machine): OVERLOADED by a deadline, not when a
  // worker gets round to the queue. The client keeps every sample (DeepClient),
  // so nothing is lost on its side.
  constexpr double kMaxWaitMs = 300, kSlackMs = 2000;
  start_service(21, {"--threads", "1", "--max-wait-ms", "300", "--queue", "32"});
  TestClient c(21);
  ASSERT_TRUE(c.wait_service());
  ASSERT_TRUE(c.ping());
  DeepClient deep(21);
  ASSERT_TRUE(deep.ping(15s));
  const int K = 24, samples = 200;
  for (int k = 0; k < K; ++k) {
    OcpDefinition d = robot("h" + std::to_string(k), 4);
    d.N = k < 2 ? 400 : 60;  // two that alone need more than the worker: it must not stay with them
    ASSERT_EQ(define(c, d).code, OcpStatusCode::ACCEPTED);
  }
  auto next = std::chrono::steady_clock::now();
  for (int i = 1; i <= samples; ++i) {
    for (int k = 0; k < K; ++k) deep.send(ddstest::delta_robot_estimate("h" + std::to_string(k), i));
    next += 20ms;
    std::this_thread::sleep_until(next);
  }
  const std::size_t total = static_cast<std::size_t>(K) * samples;
  const bool all = deep.wait_answered(total, std::chrono::milliseconds(static_cast<int>(kMaxWaitMs + 15000)));
  std::this_thread::sleep_for(500ms);  // a second answer, if any, arrives too
  const auto within = deep.records();
  // Only on failure, to tell late from lost: answers that arrive later, and the
  // service's own count of what it answered.
  std::size_t later = 0;
  long service_count = -2;
  if (!all) {
    (void)deep.wait_answered(total, 30s);
    for (const auto& [key, rec] : deep.records())
      if (!rec.answers.empty() && within.at(key).answers.empty()) ++later;
    service_count = deep.service_answered("h", 5s);
  }
  int ok = 0, not_ready = 0, other = 0, unanswered = 0, twice = 0, late = 0;
  double worst_ms = 0;
  std::string missing;
  for (const auto& [key, rec] : within) {
    if (rec.answers.empty()) {
      if (unanswered < 200) missing += " " + key.first + "#" + std::to_string(key.second);
      ++unanswered;
      continue;
    }
    if (rec.answers.size() > 1) ++twice;
    const double ms = (rec.answers.front().first - rec.sent_us) * 1e-3;
    worst_ms = std::max(worst_ms, ms);
    if (ms > kMaxWaitMs + kSlackMs) ++late;
    const SolveStatus st = rec.answers.front().second;
    if (st == SolveStatus::SUCCESS)
      ++ok;
    else if (st == SolveStatus::OVERLOADED)
      ++not_ready;
    else
      ++other;
  }
  std::cerr << "heavy overload: " << total << " sent, " << ok << " solved, " << not_ready << " OVERLOADED, " << other
            << " other, " << unanswered << " unanswered, " << twice << " answered twice, " << late
            << " later than " << kMaxWaitMs + kSlackMs << " ms (worst " << worst_ms << " ms); solution samples lost "
            << deep.lost() << "; of the unanswered, " << later << " answered within 30 s more; the service answered "
            << service_count << " (-2: not asked); unanswered:" << missing << "\n";
  EXPECT_TRUE(all);
  EXPECT_EQ(unanswered, 0);
  EXPECT_EQ(twice, 0);
  EXPECT_EQ(late, 0) << "worst answer after " << worst_ms << " ms";
  EXPECT_EQ(other, 0);
  EXPECT_GT(not_ready, static_cast<int>(total / 4)) << "not overloaded: make the OCPs longer";
  EXPECT_GT(ok, 0);
  EXPECT_EQ(service_.log().find("sample(s) lost"), std::string::npos);
}

}  // namespace

namespace {

// SIGSTOP / SIGCONT of a process for a scope (SIGCONT also when the scope is
// left early by a failed assertion, so that TearDown can stop the service).
class Stopped {
 public:
  explicit Stopped(pid_t pid) : pid_(pid) { stopped_ = ::kill(pid_, SIGSTOP) == 0; }
  ~Stopped() { resume(); }
  void resume() {
    if (stopped_) (void)::kill(pid_, SIGCONT);
    stopped_ = false;
  }
  bool stopped() const { return stopped_; }

 private:
  pid_t pid_;
  bool stopped_ = false;
};

}  // namespace

TEST_F(Hardening, EstimatesHeldBackBehindALostSampleAreAllAnswered) {
  // A reliable reader delivers a writer's samples in order: behind one lost in
  // transport it holds back every later one until the writer repairs the loss
  // (its next heartbeat: Fast DDS's 3 s for DeepClient's writer). The service is
  // stopped (SIGSTOP) for 1.5 s while 12 OCPs are fed at 50 Hz: its
  // shared-memory port (512 descriptors) fills and later samples are lost in
  // transport, as on a machine that starves the service of CPU. Every estimate
  // must still get exactly one answer: a KEEP_LAST reader (depth 8 per id) had
  // replaced the held-back samples beyond 8 per id and discarded the repaired
  // one as older, so runs of estimates per OCP were never seen by the service
  // (idl/src/participant.cpp, default_reader_qos).
  start_service(26, {"--max-wait-ms", "300"});
  TestClient c(26);
  ASSERT_TRUE(c.wait_service());
  ASSERT_TRUE(c.ping());
  DeepClient deep(26);
  ASSERT_TRUE(deep.ping(15s));
  const int K = 12, samples = 250, stop_at = 75, resume_at = 150;
  for (int k = 0; k < K; ++k) ASSERT_EQ(define(c, robot("held" + std::to_string(k))).code, OcpStatusCode::ACCEPTED);
  std::unique_ptr<Stopped> stop;
  auto next = std::chrono::steady_clock::now();
  for (int i = 1; i <= samples; ++i) {
    if (i == stop_at) {
      stop = std::make_unique<Stopped>(service_.pid());
      ASSERT_TRUE(stop->stopped());
    }
    if (i == resume_at) stop->resume();
    for (int k = 0; k < K; ++k) deep.send(ddstest::delta_robot_estimate("held" + std::to_string(k), i));
    next += 20ms;
    std::this_thread::sleep_until(next);
  }
  const std::size_t total = static_cast<std::size_t>(K) * samples;
  const bool all = deep.wait_answered(total, 30s);
  std::this_thread::sleep_for(500ms);  // a second answer, if any, arrives too
  int answered = 0, unanswered = 0, twice = 0, other = 0;
  std::string missing;
  for (const auto& [key, rec] : deep.records()) {
    if (rec.answers.empty()) {
      if (unanswered < 40) missing += " " + key.first + "#" + std::to_string(key.second);
      ++unanswered;
      continue;
    }
    ++answered;
    if (rec.answers.size() > 1) ++twice;
    const SolveStatus st = rec.answers.front().second;
    if (st != SolveStatus::SUCCESS && st != SolveStatus::OVERLOADED) ++other;
  }
  const long service_count = deep.service_answered("held", 5s, static_cast<long>(total));
  std::cerr << "held back: " << total << " sent, " << answered << " answered, " << unanswered << " unanswered"
            << missing << (unanswered > 40 ? " ..." : "") << "; " << twice << " answered twice, " << other
            << " neither SUCCESS nor OVERLOADED; the service counts " << service_count << " answers\n";
  EXPECT_TRUE(all);
  EXPECT_EQ(unanswered, 0);
  EXPECT_EQ(twice, 0);
  EXPECT_EQ(other, 0);
  EXPECT_EQ(service_count, static_cast<long>(total)) << "the service answered what it saw";
}
