// Fresh clients against a real liftmpc-service process: the first solve of a new
// process is always answered (probe handshake, docs/client.md), mixed transports
// discover each other or fail saying why, and a client creates only the
// endpoints it uses. Domain ids 30..36 (engineer security's range).
#include <gtest/gtest.h>

#include <algorithm>
#include <chrono>
#include <filesystem>
#include <map>
#include <mutex>
#include <set>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include <fastdds/dds/domain/DomainParticipantListener.hpp>

#include "liftmpc/client.hpp"
#include "liftmpc/dds/participant.hpp"
#include "liftmpc/json.hpp"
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

std::string test_dir() { return liftmpc::test::fresh_test_dir(LIFTMPC_TEST_TMP); }

struct Service : liftmpc::test::ServiceUnderTest {
  Service(int domain, const std::string& transport, const std::string& dir)
      : ServiceUnderTest(LIFTMPC_SERVICE_PATH, domain, transport, dir + "/service-" + transport + ".log") {}
};

lc::ClientOptions with(lc::Transport t, const std::string& name = "liftmpc-client") {
  lc::ClientOptions o;
  o.transport = t;
  o.participant_name = name;
  return o;
}

liftmpc::OcpDefinition delta_robot(const std::string& id) {
  auto def = liftmpc::problems::delta_robot(liftmpc::IntegratorScheme::SINGLE_NEWTON, 4, 1);
  def.id = id;
  return def;
}

std::string x0_arg() {
  std::ostringstream s;
  s.precision(17);
  const auto x0 = liftmpc::problems::delta_robot_equilibrium_state();
  for (std::size_t i = 0; i < x0.size(); ++i) s << (i ? "," : "") << x0[i];
  return s.str();
}

double median(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  return v.empty() ? 0.0 : v[v.size() / 2];
}

}  // namespace

// 50 fresh liftmpc-client processes, five at a time, while two busy loops keep
// both cores saturated: every one's first (and only) solve is answered.
TEST(ClientFresh, FiftyFreshProcessSolvesUnderCpuLoadAreAllAnswered) {
  const std::string dir = test_dir();
  Service svc(30, "both", dir);
  {
    lc::Client c(30, with(lc::Transport::BOTH));
    ASSERT_EQ(c.define(delta_robot("robot"), 30s).code, OcpStatusCode::ACCEPTED)
        << liftmpc::test::read_file(svc.log);
  }
  liftmpc::test::Process burn1({"/bin/sh", "-c", "while :; do :; done"}, dir + "/burn1.log");
  liftmpc::test::Process burn2({"/bin/sh", "-c", "while :; do :; done"}, dir + "/burn2.log");

  const char* transports[] = {"both", "udp", "shm"};
  const std::string x0 = x0_arg();
  int answered = 0, launched = 0;
  std::vector<double> seconds;
  std::mutex mu;
  for (int round = 0; round < 10; ++round) {
    std::vector<std::thread> th;
    for (int k = 0; k < 5; ++k) {
      const int i = round * 5 + k;
      ++launched;
      th.emplace_back([&, i] {
        const std::string cmd = std::string(LIFTMPC_CLIENT_PATH) + " --domain 30 --transport " + transports[i % 3] +
                                " --timeout-ms 20000 solve --ocp robot --x0 " + x0 + " --seq " +
                                std::to_string(1000 + i) + " 2>&1";
        const auto t0 = std::chrono::steady_clock::now();
        const auto r = liftmpc::test::run(cmd);
        const double dt = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
        liftmpc::RtiSolution sol;
        std::string err;
        const bool ok = r.exit_code == 0 && liftmpc::from_json(r.out, sol, &err) &&
                        sol.sequence == static_cast<uint64_t>(1000 + i) && sol.status == SolveStatus::SUCCESS;
        std::lock_guard<std::mutex> lk(mu);
        seconds.push_back(dt);
        if (ok) ++answered;
        else ADD_FAILURE() << "fresh solve #" << i << " (" << transports[i % 3] << "): exit " << r.exit_code
                           << "\n" << r.out;
      });
    }
    for (auto& t : th) t.join();
  }
  EXPECT_EQ(answered, 50);
  EXPECT_EQ(launched, 50);
  std::cout << "[fresh solves] " << answered << "/50 answered under CPU load; wall time per process: median "
            << median(seconds) << " s, max " << *std::max_element(seconds.begin(), seconds.end()) << " s"
            << std::endl;
}

// A service on one transport and clients on others: both <-> shm and both <->
// udp work in either direction; shm <-> udp cannot (no common transport) and
// the timeout says why.
TEST(ClientTransports, MixedTransportsDiscoverOrSayWhy) {
  const std::string dir = test_dir();
  {
    Service svc(31, "shm", dir);
    lc::Client both(31, with(lc::Transport::BOTH));
    ASSERT_EQ(both.define(delta_robot("robot"), 30s).code, OcpStatusCode::ACCEPTED);
    EXPECT_EQ(both.solve("robot", liftmpc::problems::delta_robot_equilibrium_state(), 20s).status,
              SolveStatus::SUCCESS);
    lc::Client udp(31, with(lc::Transport::UDP));
    try {
      udp.solve("robot", liftmpc::problems::delta_robot_equilibrium_state(), 1500ms);
      ADD_FAILURE() << "a UDP-only client reached a shared-memory-only service";
    } catch (const lc::TimeoutError& e) {
      const std::string m = e.what();
      EXPECT_NE(m.find("no liftmpc-service matched"), std::string::npos) << m;
      EXPECT_NE(m.find("--transport shm cannot be discovered"), std::string::npos) << m;
    }
  }
  {
    Service svc(32, "both", dir);
    lc::Client shm(32, with(lc::Transport::SHM));
    ASSERT_EQ(shm.define(delta_robot("robot"), 30s).code, OcpStatusCode::ACCEPTED);
    EXPECT_EQ(shm.solve("robot", liftmpc::problems::delta_robot_equilibrium_state(), 20s).status,
              SolveStatus::SUCCESS);
    lc::Client udp(32, with(lc::Transport::UDP));
    EXPECT_EQ(udp.solve("robot", liftmpc::problems::delta_robot_equilibrium_state(), 20s).status,
              SolveStatus::SUCCESS);
  }
  {
    Service svc(33, "udp", dir);
    lc::Client both(33, with(lc::Transport::BOTH));
    ASSERT_EQ(both.define(delta_robot("robot"), 30s).code, OcpStatusCode::ACCEPTED);
    EXPECT_EQ(both.solve("robot", liftmpc::problems::delta_robot_equilibrium_state(), 20s).status,
              SolveStatus::SUCCESS);
    lc::Client shm(33, with(lc::Transport::SHM));
    try {
      shm.solve("robot", liftmpc::problems::delta_robot_equilibrium_state(), 1500ms);
      ADD_FAILURE() << "a shared-memory-only client reached a UDP-only service";
    } catch (const lc::TimeoutError& e) {
      const std::string m = e.what();
      EXPECT_NE(m.find("--transport udp cannot be discovered"), std::string::npos) << m;
    }
  }
}

// Endpoints are created on first use: a client that only solves has exactly an
// estimate writer and a solution reader; define adds the definition writer,
// the status reader and the removal writer (created early so that every service
// has matched it before the first removal: docs/client.md).
TEST(ClientEndpoints, CreatedOnlyWhenNeeded) {
  const std::string dir = test_dir();
  Service svc(34, "udp", dir);
  liftmpc::test::DiscoverySpy spy;
  liftmpc::dds::ParticipantOptions po;
  po.domain_id = 34;
  po.transport = liftmpc::dds::Transport::UDP;
  po.name = "spy";
  std::string err;
  auto spy_part = liftmpc::dds::Participant::create(po, &err);
  ASSERT_TRUE(spy_part) << err;
  spy_part->participant()->set_listener(&spy, fdds::StatusMask::none());

  lc::Client owner(34, with(lc::Transport::UDP, "owner"));
  ASSERT_EQ(owner.define(delta_robot("robot"), 30s).code, OcpStatusCode::ACCEPTED);

  lc::Client solver(34, with(lc::Transport::UDP, "solver-only"));
  ASSERT_EQ(solver.solve("robot", liftmpc::problems::delta_robot_equilibrium_state(), 20s).status,
            SolveStatus::SUCCESS);
  const std::set<std::string> solve_only = {"W liftmpc/estimate", "R liftmpc/solution"};
  auto wait_for = [&](const std::string& name, const std::set<std::string>& want) {
    const auto deadline = std::chrono::steady_clock::now() + 20s;
    while (spy.of(name) != want && std::chrono::steady_clock::now() < deadline) std::this_thread::sleep_for(20ms);
    return spy.of(name);
  };
  EXPECT_EQ(wait_for("solver-only", solve_only), solve_only);
  // The defining client has not solved: definition and removal writers and the status reader only.
  const std::set<std::string> define_only = {"W liftmpc/ocp/definition", "R liftmpc/ocp/status",
                                             "W liftmpc/ocp/removal"};
  EXPECT_EQ(wait_for("owner", define_only), define_only);

  lc::Client listener(34, with(lc::Transport::UDP, "listener"));
  auto sub = listener.subscribe("robot", [](const liftmpc::RtiSolution&) {});
  const std::set<std::string> sub_only = {"R liftmpc/solution"};
  EXPECT_EQ(wait_for("listener", sub_only), sub_only);

  EXPECT_EQ(owner.remove("robot", 20s).code, OcpStatusCode::REMOVED);
  const std::set<std::string> after_remove = {"W liftmpc/ocp/definition", "R liftmpc/ocp/status",
                                              "W liftmpc/ocp/removal"};
  EXPECT_EQ(wait_for("owner", after_remove), after_remove);
  sub.cancel();
  spy_part->participant()->set_listener(nullptr);
}

// Probe estimates are never delivered to subscriptions, and their ids are reserved.
TEST(ClientFresh, ProbesAreInvisibleAndReserved) {
  const std::string dir = test_dir();
  Service svc(35, "udp", dir);
  lc::Client watcher(35, with(lc::Transport::UDP));
  std::atomic<int> seen{0};
  auto sub = watcher.subscribe("", [&](const liftmpc::RtiSolution&) { ++seen; });
  ASSERT_TRUE(watcher.wait_for_service(20s));  // sends probes itself
  for (int i = 0; i < 3; ++i) {
    lc::Client fresh(35, with(lc::Transport::UDP));
    EXPECT_TRUE(fresh.wait_for_service(20s));  // probes, answered UNKNOWN_OCP
  }
  std::this_thread::sleep_for(200ms);
  EXPECT_EQ(seen.load(), 0) << "a probe answer reached a subscription";
  liftmpc::StateEstimate e;
  e.ocp_id = "liftmpc/probe/x";
  EXPECT_THROW(watcher.solve(e, 1s), lc::Error);
}
