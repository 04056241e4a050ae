// liftmpc::client and liftmpc-client against a real liftmpc-service process.
//
// Every test has its own DDS domain id (ctest runs tests in parallel) and uses
// the UDP loopback transport, so a killed process leaves no /dev/shm files.
// Domain ids of this suite: 171..179, 95..96 (closed-loop --ocp; tests/dds uses its own range), 27.
#include <gtest/gtest.h>

#include <atomic>
#include <csignal>
#include <cstdio>
#include <cmath>
#include <chrono>
#include <filesystem>
#include <fstream>
#include <functional>
#include <iterator>
#include <mutex>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "liftmpc/client.hpp"
#include "liftmpc/json.hpp"
#include "liftmpc/problems.hpp"
#include "liftmpc/registry.hpp"
#include "process.hpp"
#include "service_fixture.hpp"

namespace lc = liftmpc::client;
namespace fs = std::filesystem;
using liftmpc::OcpStatusCode;
using liftmpc::SolveStatus;
using namespace std::chrono_literals;

namespace {

lc::ClientOptions udp() {
  lc::ClientOptions o;
  o.transport = lc::Transport::UDP;
  return o;
}

std::string test_dir() { return liftmpc::test::fresh_test_dir(LIFTMPC_TEST_TMP); }

/// A liftmpc-service on `domain` (UDP loopback), stopped with SIGINT at the end.
struct Service : liftmpc::test::ServiceUnderTest {
  Service(int domain, const std::string& dir)
      : ServiceUnderTest(LIFTMPC_SERVICE_PATH, domain, "udp", dir + "/service.log") {}
};

liftmpc::OcpDefinition delta_robot(const std::string& id) {
  auto def = liftmpc::problems::delta_robot(liftmpc::IntegratorScheme::SINGLE_NEWTON, 4, 1);
  def.id = id;
  return def;
}

liftmpc::StateEstimate estimate(const std::string& id, uint64_t seq) {
  liftmpc::StateEstimate e;
  e.ocp_id = id;
  e.sequence = seq;
  e.stamp_ns = static_cast<int64_t>(seq) * 20000000;
  e.x0 = liftmpc::problems::delta_robot_equilibrium_state();
  return e;
}

}  // namespace

// ----------------------------------------------------------------------------- overload
// The estimate writer keeps the last 64 estimates per OCP (KEEP_LAST): a 65th
// written while a service has not acknowledged the first pushes it out of the
// history, and if it was lost in transport it can never be repaired. Such an
// estimate's solve must not just time out like any other: the client reports,
// once, that it was dropped unacknowledged (DroppedError). The service is
// stopped (SIGSTOP) while 100 estimates of one OCP are sent: the 36 oldest
// left the history unacknowledged, the 64 others are plain timeouts.
TEST(ClientOverload, EstimatesDroppedFromTheWriterHistoryAreReportedOnce) {
  const std::string dir = test_dir();
  Service svc(27, dir);
  lc::Client c(27, udp());
  ASSERT_EQ(c.define(delta_robot("robot"), 20s).code, OcpStatusCode::ACCEPTED);
  ASSERT_EQ(c.solve(estimate("robot", 1), 10s).status, SolveStatus::SUCCESS);
  ASSERT_EQ(::kill(svc.proc.pid(), SIGSTOP), 0);
  std::vector<std::future<liftmpc::RtiSolution>> futs;
  for (uint64_t s = 2; s <= 101; ++s) futs.push_back(c.solve_async(estimate("robot", s), 2s));
  int solved = 0, dropped = 0, timeouts = 0, other = 0;
  std::vector<uint64_t> dropped_seqs;
  std::string dropped_message;
  for (std::size_t i = 0; i < futs.size(); ++i) {
    try {
      (void)futs[i].get();
      ++solved;
    } catch (const lc::DroppedError& e) {
      ++dropped;
      dropped_seqs.push_back(2 + i);
      dropped_message = e.what();
    } catch (const lc::TimeoutError&) {
      ++timeouts;
    } catch (...) {
      ++other;
    }
  }
  ASSERT_EQ(::kill(svc.proc.pid(), SIGCONT), 0);
  std::printf("service stopped: %d solved, %d dropped (sequences %llu..%llu), %d timeouts, %d other\n", solved,
              dropped, dropped_seqs.empty() ? 0ULL : static_cast<unsigned long long>(dropped_seqs.front()),
              dropped_seqs.empty() ? 0ULL : static_cast<unsigned long long>(dropped_seqs.back()), timeouts, other);
  EXPECT_EQ(solved, 0);
  EXPECT_EQ(dropped, 36);
  EXPECT_EQ(timeouts, 64);
  EXPECT_EQ(other, 0);
  if (!dropped_seqs.empty()) {
    EXPECT_EQ(dropped_seqs.front(), 2u);
    EXPECT_EQ(dropped_seqs.back(), 37u);
  }
  EXPECT_NE(dropped_message.find("dropped from this client's DDS writer history"), std::string::npos)
      << dropped_message;
  EXPECT_NE(dropped_message.find("solve 'robot' #37"), std::string::npos) << dropped_message;
  // The service runs on: the next estimate is answered.
  const auto after = c.solve(estimate("robot", 500), 20s);
  EXPECT_EQ(after.sequence, 500u);
  EXPECT_TRUE(after.status == SolveStatus::SUCCESS || after.status == SolveStatus::OVERLOADED) << after.message;
}

// ----------------------------------------------------------------------------- no service
TEST(ClientNoService, SolveDefineRemoveTimeOutCleanly) {
  lc::Client c(171, udp());
  try {
    c.solve("nobody", {1.0, 2.0}, 300ms);
    FAIL() << "solve without a service returned";
  } catch (const lc::TimeoutError& e) {
    const std::string m = e.what();
    EXPECT_NE(m.find("no liftmpc-service matched"), std::string::npos) << m;
    EXPECT_NE(m.find("domain 171"), std::string::npos) << m;
    EXPECT_NE(m.find("300 ms"), std::string::npos) << m;
  }
  // The asynchronous form: the future always becomes ready, holding the timeout.
  auto fut = c.solve_async(estimate("nobody", 5), 200ms);
  ASSERT_EQ(fut.wait_for(5s), std::future_status::ready);
  EXPECT_THROW(fut.get(), lc::TimeoutError);

  const auto t0 = std::chrono::steady_clock::now();
  EXPECT_THROW(c.define(delta_robot("nobody"), 300ms), lc::TimeoutError);
  EXPECT_THROW(c.remove("nobody", 300ms), lc::TimeoutError);
  EXPECT_LT(std::chrono::steady_clock::now() - t0, 3s);
  EXPECT_FALSE(c.wait_for_service(100ms));
}

TEST(ClientNoService, BadArgumentsAreErrors) {
  try {
    lc::Client bad(233);
    FAIL() << "domain 233 accepted";
  } catch (const lc::Error& e) {
    EXPECT_NE(std::string(e.what()).find("domain_id"), std::string::npos) << e.what();
  }
  lc::Client c(172, udp());
  liftmpc::StateEstimate e;  // empty ocp_id
  EXPECT_THROW(c.solve(e, 100ms), lc::Error);
  EXPECT_THROW(c.define(liftmpc::OcpDefinition{}, 100ms), lc::Error);
  EXPECT_THROW(c.remove("", 100ms), lc::Error);
  // Ids beyond liftmpc::kMaxIdLength (128) are refused before anything is sent, naming the limit.
  const std::string long_id(liftmpc::kMaxIdLength + 1, 'a');
  for (const auto& call : std::vector<std::function<void()>>{
           [&] { c.solve(long_id, {1.0}, 100ms); },
           [&] {
             liftmpc::OcpDefinition d;
             d.id = long_id;
             c.define(d, 100ms);
           },
           [&] { c.remove(long_id, 100ms); }}) {
    try {
      call();
      ADD_FAILURE() << "a 129-character id was accepted";
    } catch (const lc::TimeoutError& t) {
      ADD_FAILURE() << "sent (timed out) instead of refused: " << t.what();
    } catch (const lc::Error& err) {
      EXPECT_NE(std::string(err.what()).find("longer than 128 characters (129)"), std::string::npos) << err.what();
    }
  }
  EXPECT_THROW(c.subscribe("x", nullptr), lc::Error);
  EXPECT_EQ(lc::parse_transport("shm"), lc::Transport::SHM);
  EXPECT_THROW(lc::parse_transport("tcp"), std::invalid_argument);
}

// ----------------------------------------------------------------------------- with a service
TEST(ClientService, DefineAcceptedAndRejectedWithMessage) {
  const std::string dir = test_dir();
  Service svc(173, dir);
  lc::Client c(173, udp());
  ASSERT_TRUE(c.wait_for_service(10s)) << liftmpc::test::read_file(svc.log);

  const auto st = c.define(delta_robot("robot"), 20s);
  EXPECT_EQ(st.code, OcpStatusCode::ACCEPTED) << st.message;
  EXPECT_EQ(st.ocp_id, "robot");
  EXPECT_EQ(st.dims.nx, 18);
  EXPECT_EQ(st.dims.nu, 3);
  EXPECT_EQ(st.dims.N, 20);

  auto bad = delta_robot("broken");
  bad.model = "no_such_model";
  const auto rj = c.define(bad, 20s);
  EXPECT_EQ(rj.code, OcpStatusCode::REJECTED);
  EXPECT_EQ(rj.ocp_id, "broken");
  EXPECT_NE(rj.message.find("model"), std::string::npos) << rj.message;

  // A second definition of an id is answered by its own status, not the old one.
  auto bad2 = delta_robot("robot");
  bad2.Ts = -1;
  const auto rj2 = c.define(bad2, 20s);
  EXPECT_EQ(rj2.code, OcpStatusCode::REJECTED);
  EXPECT_NE(rj2.message.find("Ts"), std::string::npos) << rj2.message;
}

TEST(ClientService, SolveMatchesSequenceBlockingAndAsync) {
  const std::string dir = test_dir();
  Service svc(174, dir);
  lc::Client c(174, udp());
  ASSERT_EQ(c.define(delta_robot("robot"), 20s).code, OcpStatusCode::ACCEPTED);

  const auto s7 = c.solve(estimate("robot", 7), 10s);
  EXPECT_EQ(s7.ocp_id, "robot");
  EXPECT_EQ(s7.sequence, 7u);
  EXPECT_EQ(s7.stamp_ns, 7 * 20000000);
  EXPECT_EQ(s7.status, SolveStatus::SUCCESS) << s7.message;
  EXPECT_EQ(s7.u0.size(), 3u);
  EXPECT_EQ(s7.X.size(), 21u * 18u);
  EXPECT_GT(s7.stats.feedback_us, 0.0);

  // Automatic sequence numbers continue above what this client used.
  EXPECT_EQ(c.next_sequence("robot"), 8u);
  const auto s9 = c.solve("robot", liftmpc::problems::delta_robot_equilibrium_state(), 10s);
  EXPECT_EQ(s9.sequence, 9u);

  // Several in flight: each future gets its own (ocp_id, sequence).
  std::vector<std::future<liftmpc::RtiSolution>> futs;
  for (uint64_t s = 20; s < 25; ++s) futs.push_back(c.solve_async(estimate("robot", s), 10s));
  for (uint64_t s = 20; s < 25; ++s) {
    const auto sol = futs[s - 20].get();
    EXPECT_EQ(sol.sequence, s);
    EXPECT_EQ(sol.status, SolveStatus::SUCCESS) << sol.message;
  }

  // Concurrent blocking callers from several threads.
  std::atomic<int> ok{0};
  std::vector<std::thread> th;
  for (int t = 0; t < 3; ++t)
    th.emplace_back([&, t] {
      for (uint64_t k = 0; k < 4; ++k) {
        const uint64_t seq = 100 + 10 * static_cast<uint64_t>(t) + k;
        const auto sol = c.solve(estimate("robot", seq), 10s);
        if (sol.sequence == seq && sol.status == SolveStatus::SUCCESS) ++ok;
      }
    });
  for (auto& t : th) t.join();
  EXPECT_EQ(ok.load(), 12);

  // Wrong size: the service's answer names the field; the client reports it as is.
  auto wrong = estimate("robot", 200);
  wrong.x0.resize(5);
  const auto sw = c.solve(wrong, 10s);
  EXPECT_EQ(sw.sequence, 200u);
  EXPECT_EQ(sw.status, SolveStatus::INVALID_INPUT);
  EXPECT_NE(sw.message.find("x0"), std::string::npos) << sw.message;
}

TEST(ClientService, SubscribeReceivesSolutionsUntilCancelled) {
  const std::string dir = test_dir();
  Service svc(175, dir);
  lc::Client driver(175, udp());
  lc::Client listener(175, udp());
  ASSERT_EQ(driver.define(delta_robot("robot"), 20s).code, OcpStatusCode::ACCEPTED);
  ASSERT_EQ(driver.define(delta_robot("other"), 20s).code, OcpStatusCode::ACCEPTED);
  ASSERT_TRUE(listener.wait_for_service(10s));

  std::mutex mu;
  std::vector<uint64_t> got;
  std::atomic<int> all{0};
  auto sub = listener.subscribe("robot", [&](const liftmpc::RtiSolution& s) {
    std::lock_guard<std::mutex> lk(mu);
    EXPECT_EQ(s.ocp_id, "robot");
    got.push_back(s.sequence);
  });
  auto sub_all = listener.subscribe("", [&](const liftmpc::RtiSolution&) { ++all; });
  EXPECT_TRUE(sub.active());
  // Warm-up on the other OCP until the service's solution writer has matched the
  // listener too (matching is complete on both sides only after discovery settles).
  uint64_t other_seq = 1;
  for (int i = 0; i < 100 && all.load() == 0; ++i) {
    ASSERT_EQ(driver.solve(estimate("other", other_seq), 10s).sequence, other_seq);
    ++other_seq;
    std::this_thread::sleep_for(10ms);
  }
  ASSERT_GT(all.load(), 0) << "the subscriber never received a solution";
  std::this_thread::sleep_for(50ms);
  const int all0 = all.load();

  for (uint64_t s = 1; s <= 3; ++s) ASSERT_EQ(driver.solve(estimate("robot", s), 10s).sequence, s);
  ASSERT_EQ(driver.solve(estimate("other", other_seq), 10s).sequence, other_seq);
  // The subscriber sees them shortly after the driver does.
  for (int i = 0; i < 200 && all.load() < all0 + 4; ++i) std::this_thread::sleep_for(10ms);
  {
    std::lock_guard<std::mutex> lk(mu);
    EXPECT_EQ(got, (std::vector<uint64_t>{1, 2, 3}));
  }
  EXPECT_EQ(all.load(), all0 + 4);

  sub.cancel();
  EXPECT_FALSE(sub.active());
  ASSERT_EQ(driver.solve(estimate("robot", 4), 10s).sequence, 4u);
  for (int i = 0; i < 200 && all.load() < all0 + 5; ++i) std::this_thread::sleep_for(10ms);
  EXPECT_EQ(all.load(), all0 + 5);
  std::lock_guard<std::mutex> lk(mu);
  EXPECT_EQ(got.size(), 3u) << "a cancelled subscription was still called";
}

TEST(ClientService, RemoveThenSolveIsUnknownOcp) {
  const std::string dir = test_dir();
  lc::Client c(176, udp());
  {
    Service svc(176, dir);
    ASSERT_EQ(c.define(delta_robot("robot"), 20s).code, OcpStatusCode::ACCEPTED);
    ASSERT_EQ(c.define(delta_robot("kept"), 20s).code, OcpStatusCode::ACCEPTED);
    ASSERT_EQ(c.solve(estimate("robot", 1), 10s).status, SolveStatus::SUCCESS);
    const auto rm = c.remove("robot", 10s);
    EXPECT_EQ(rm.code, OcpStatusCode::REMOVED) << rm.message;
    EXPECT_EQ(rm.ocp_id, "robot");
    const auto sol = c.solve(estimate("robot", 2), 10s);
    EXPECT_EQ(sol.sequence, 2u);
    EXPECT_EQ(sol.status, SolveStatus::UNKNOWN_OCP);
    EXPECT_NE(sol.message.find("robot"), std::string::npos) << sol.message;
  }
  // A service started later receives the client's live definitions (transient
  // local) but not the removed one.
  fs::create_directories(dir + "/2");
  Service svc2(176, dir + "/2");
  SolveStatus kept = SolveStatus::NOT_READY;
  uint64_t seq = 10;
  for (int i = 0; i < 100 && kept != SolveStatus::SUCCESS; ++i) {
    try {
      kept = c.solve(estimate("kept", seq++), 2s).status;
    } catch (const lc::TimeoutError&) {
    }
    if (kept != SolveStatus::SUCCESS) std::this_thread::sleep_for(50ms);
  }
  EXPECT_EQ(kept, SolveStatus::SUCCESS) << "the restarted service did not get the live definition";
  EXPECT_EQ(c.solve(estimate("robot", 3), 10s).status, SolveStatus::UNKNOWN_OCP)
      << "the removed definition came back with the new service";
}

// ----------------------------------------------------------------------------- the CLI
namespace {
std::string cli(int domain) {
  return std::string(LIFTMPC_CLIENT_PATH) + " --domain " + std::to_string(domain) + " --transport udp ";
}
std::string join(const std::vector<double>& v) {
  std::ostringstream s;
  s.precision(17);
  for (std::size_t i = 0; i < v.size(); ++i) s << (i ? "," : "") << v[i];
  return s.str();
}
}  // namespace

TEST(ClientCli, DefineSolveRemoveOnTheExamples) {
  const std::string dir = test_dir();
  std::vector<fs::path> files;
  for (const auto& f : fs::directory_iterator(LIFTMPC_EXAMPLES_DIR))
    if (f.path().extension() == ".json") files.push_back(f.path());
  ASSERT_FALSE(files.empty()) << "no examples/*.json";
  Service svc(177, dir);
  for (const auto& f : files) {
    SCOPED_TRACE(f.string());
    std::string text, err;
    liftmpc::OcpDefinition def;
    ASSERT_TRUE(liftmpc::read_text_file(f.string(), &text, &err) && liftmpc::from_json(text, def, &err)) << err;

    const auto d = liftmpc::test::run(cli(177) + "--timeout-ms 30000 define " + f.string());
    ASSERT_EQ(d.exit_code, 0) << d.out;
    liftmpc::OcpStatus st;
    ASSERT_TRUE(liftmpc::from_json(d.out, st, &err)) << err << "\n" << d.out;
    EXPECT_EQ(st.code, OcpStatusCode::ACCEPTED) << st.message;
    EXPECT_EQ(st.ocp_id, def.id);

    ASSERT_FALSE(def.x_init.empty()) << "the example has no x_init to use as x0";
    const auto s = liftmpc::test::run(cli(177) + "solve --ocp " + def.id + " --x0 " + join(def.x_init) + " --seq 42");
    ASSERT_EQ(s.exit_code, 0) << s.out;
    liftmpc::RtiSolution sol;
    ASSERT_TRUE(liftmpc::from_json(s.out, sol, &err)) << err << "\n" << s.out;
    EXPECT_EQ(sol.ocp_id, def.id);
    EXPECT_EQ(sol.sequence, 42u);
    EXPECT_EQ(sol.status, SolveStatus::SUCCESS) << sol.message;
    EXPECT_EQ(static_cast<int>(sol.u0.size()), st.dims.nu);

    const auto r = liftmpc::test::run(cli(177) + "remove --ocp " + def.id);
    EXPECT_EQ(r.exit_code, 0) << r.out;
    EXPECT_NE(r.out.find("REMOVED"), std::string::npos) << r.out;
  }

  // A rejected definition: exit code 1, the status with the message on stdout.
  liftmpc::OcpDefinition bad = delta_robot("bad");
  bad.N = 0;
  const std::string bad_file = dir + "/bad.json";
  std::ofstream(bad_file) << liftmpc::to_json(bad);
  const auto b = liftmpc::test::run(cli(177) + "--timeout-ms 30000 define " + bad_file);
  EXPECT_EQ(b.exit_code, 1) << b.out;
  EXPECT_NE(b.out.find("REJECTED"), std::string::npos) << b.out;
  EXPECT_NE(b.out.find("N"), std::string::npos) << b.out;

  // Bad input to the CLI itself: exit code 2, nothing sent.
  EXPECT_EQ(liftmpc::test::run(cli(177) + "solve --ocp x --x0 1,abc 2>/dev/null").exit_code, 2);
}

TEST(ClientCli, WatchPrintsSolutions) {
  const std::string dir = test_dir();
  Service svc(178, dir);
  lc::Client c(178, udp());
  ASSERT_EQ(c.define(delta_robot("robot"), 20s).code, OcpStatusCode::ACCEPTED);
  liftmpc::test::CommandResult w;
  std::atomic<bool> done{false};
  std::thread watcher([&] {
    w = liftmpc::test::run(cli(178) + "watch --ocp robot --count 2 --seconds 30");
    done.store(true);
  });
  // The watcher needs a moment to match; keep solving until it has seen two.
  uint64_t seq = 1;
  const auto deadline = std::chrono::steady_clock::now() + 30s;
  for (;;) {
    ASSERT_EQ(c.solve(estimate("robot", seq++), 10s).status, SolveStatus::SUCCESS);
    std::this_thread::sleep_for(100ms);
    if (std::chrono::steady_clock::now() > deadline || seq > 100) break;
    if (done.load()) break;  // watch exits after --count 2
  }
  watcher.join();
  EXPECT_EQ(w.exit_code, 0);
  std::istringstream lines(w.out);
  std::string line;
  int n = 0;
  while (std::getline(lines, line)) {
    liftmpc::RtiSolution sol;
    std::string err;
    ASSERT_TRUE(liftmpc::from_json(line, sol, &err)) << err << "\n" << line;
    EXPECT_EQ(sol.ocp_id, "robot");
    ++n;
  }
  EXPECT_EQ(n, 2);
}

TEST(ClientCli, ClosedLoopSmokeWritesCsvAndPlot) {
  const std::string dir = test_dir();
  Service svc(179, dir);
  const auto r = liftmpc::test::run(cli(179) + "--timeout-ms 30000 closed-loop --duration 0.5 --out " + dir);
  ASSERT_EQ(r.exit_code, 0) << r.out;
  EXPECT_NE(r.out.find("summary"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("median feedback"), std::string::npos) << r.out;

  std::ifstream csv(dir + "/closed_loop.csv");
  ASSERT_TRUE(csv.good());
  std::string header, line;
  std::getline(csv, header);
  EXPECT_EQ(header, "t_s,px_m,py_m,pz_m,pref_x_m,pref_y_m,pref_z_m,T1_Nm,T2_Nm,T3_Nm,u1_Nm_per_s,u2_Nm_per_s,"
                    "u3_Nm_per_s,feedback_us,preparation_us,status,roundtrip_us,error_mm");
  int rows = 0;
  double last_t = -1;
  while (std::getline(csv, line)) {
    ++rows;
    EXPECT_NE(line.find("SUCCESS"), std::string::npos) << line;
    last_t = std::stod(line.substr(0, line.find(',')));
  }
  EXPECT_EQ(rows, 25);  // 0.5 s at Ts = 0.02
  EXPECT_NEAR(last_t, 0.48, 1e-9);
  EXPECT_TRUE(fs::exists(dir + "/closed_loop.png")) << r.out;
  EXPECT_GT(fs::file_size(dir + "/closed_loop.png"), 1000u);
  // The gnuplot script names its files relative to its folder: no absolute path.
  std::ifstream gp(dir + "/closed_loop.gp");
  const std::string script((std::istreambuf_iterator<char>(gp)), std::istreambuf_iterator<char>());
  EXPECT_NE(script.find("'closed_loop.csv'"), std::string::npos) << script;
  EXPECT_EQ(script.find(dir), std::string::npos) << script;
  EXPECT_EQ(script.find("'/"), std::string::npos) << script;
}

// closed-loop --ocp FILE: any definition; the plant is the same model through the
// solver's Simulator. Starts away from the chain's rest position (the reference)
// and checks the CSV: the model's names as columns, finite values, the state
// approaching the reference, the stage cost falling, a PNG without absolute paths.
namespace {
std::vector<std::string> split_csv(const std::string& line) {
  std::vector<std::string> out;
  std::stringstream ss(line);
  std::string item;
  while (std::getline(ss, item, ',')) out.push_back(item);
  return out;
}
}  // namespace

TEST(ClientCli, ClosedLoopOcpFileChainMovesTowardTheReference) {
  const std::string dir = test_dir();
  std::string text, err;
  liftmpc::OcpDefinition def;
  ASSERT_TRUE(liftmpc::read_text_file(std::string(LIFTMPC_EXAMPLES_DIR) + "/chain4.json", &text, &err) &&
              liftmpc::from_json(text, def, &err))
      << err;
  // examples/chain4.json weighs the states by 0.01 (it settles over tens of seconds):
  // the same OCP with state weights 10 and control weights 0.1 settles within 8 s.
  for (int i = 0; i < def.cost.W.rows; ++i) def.cost.W(i, i) = i < 18 ? 10.0 : 0.1;
  for (int i = 0; i < def.cost.W_N.rows; ++i) def.cost.W_N(i, i) = 10.0;
  const std::string file = dir + "/chain4_tracking.json";
  {
    std::ofstream f(file);
    f << liftmpc::to_json(def);
  }
  auto model = liftmpc::create_model(def.model, def.model_parameters, &err);
  ASSERT_TRUE(model) << err;
  const int nx = model->nx(), nu = model->nu();
  ASSERT_EQ(def.x_init.size(), static_cast<std::size_t>(nx));
  const std::vector<double> x_ref = def.x_init;  // the rest position, also the cost's yref
  std::vector<double> x0 = x_ref;
  for (int i = 0; i < nx; i += 6) x0[static_cast<std::size_t>(i) + 1] += 0.15;  // every mass moved by 0.15 m in y
  const auto dist = [&](const std::vector<double>& x) {
    double s = 0;
    for (int i = 0; i < nx; ++i) s += (x[i] - x_ref[i]) * (x[i] - x_ref[i]);
    return std::sqrt(s);
  };

  Service svc(95, dir);
  const int samples = 32;  // Ts = 0.25 s
  const auto r = liftmpc::test::run(cli(95) + "--timeout-ms 30000 closed-loop --ocp " + file + " --x0 " + join(x0) +
                                    " --duration " + std::to_string(samples * def.Ts) + " --out " + dir);
  ASSERT_EQ(r.exit_code, 0) << r.out;
  EXPECT_NE(r.out.find("summary"), std::string::npos) << r.out;

  std::ifstream csv(dir + "/closed_loop.csv");
  ASSERT_TRUE(csv.good());
  std::string line;
  std::getline(csv, line);
  const std::vector<std::string> header = split_csv(line);
  std::vector<std::string> expected{"t_s"};
  for (const auto& n : model->info().state_names) expected.push_back(n);
  for (const auto& n : model->info().control_names) expected.push_back(n);
  for (const auto& n : model->info().output_names) expected.push_back(n);
  for (const char* n : {"stage_cost", "feedback_us", "preparation_us", "status", "roundtrip_us"}) expected.push_back(n);
  ASSERT_EQ(header, expected) << line;
  ASSERT_EQ(header[1], "px1");  // the chain's own names, not x0, x1, ...
  const std::size_t c_cost = 1 + static_cast<std::size_t>(nx + nu + model->ny());

  std::vector<std::vector<double>> X;
  std::vector<double> cost;
  while (std::getline(csv, line)) {
    const auto f = split_csv(line);
    ASSERT_EQ(f.size(), header.size()) << line;
    EXPECT_EQ(f[c_cost + 3], "SUCCESS") << line;
    std::vector<double> x;
    for (std::size_t i = 0; i < f.size(); ++i) {
      if (i == c_cost + 3) continue;
      const double v = std::stod(f[i]);
      EXPECT_TRUE(std::isfinite(v)) << header[i] << " in " << line;
      if (i >= 1 && i <= static_cast<std::size_t>(nx)) x.push_back(v);
    }
    X.push_back(x);
    cost.push_back(std::stod(f[c_cost]));
  }
  ASSERT_EQ(X.size(), static_cast<std::size_t>(samples));
  for (int i = 0; i < nx; ++i) EXPECT_DOUBLE_EQ(X[0][i], x0[i]) << header[1 + i];  // the plant starts at --x0
  const double d0 = dist(X.front()), d_end = dist(X.back());
  EXPECT_NEAR(d0, 0.15 * std::sqrt(3.0), 1e-6);
  EXPECT_LT(d_end, 0.1 * d0) << "the state did not approach the reference: |x - x_ref| " << d0 << " -> " << d_end;
  EXPECT_LT(cost.back(), 0.01 * cost.front());
  EXPECT_TRUE(fs::exists(dir + "/closed_loop.png")) << r.out;
  std::ifstream gp(dir + "/closed_loop.gp");
  const std::string script((std::istreambuf_iterator<char>(gp)), std::istreambuf_iterator<char>());
  EXPECT_EQ(script.find(dir), std::string::npos) << script;
  EXPECT_EQ(script.find("'/"), std::string::npos) << script;
  EXPECT_NE(script.find("'px1'"), std::string::npos) << script;
}

// Model mismatch: the plant's parameters from --plant-params (a heavier chain);
// bad input to the new options is refused with the flag's name (exit code 2).
TEST(ClientCli, ClosedLoopOcpFilePlantParamsAndBadInput) {
  const std::string dir = test_dir();
  const std::string file = std::string(LIFTMPC_EXAMPLES_DIR) + "/chain4.json";
  const std::string base = cli(96) + "--timeout-ms 30000 closed-loop --no-plot --ocp " + file + " --out " + dir + " ";
  // Refused before any DDS traffic (no service needed).
  auto r = liftmpc::test::run(base + "--x0 1,2,3" + " 2>&1");
  EXPECT_EQ(r.exit_code, 2) << r.out;
  EXPECT_NE(r.out.find("--x0: 3 values"), std::string::npos) << r.out;
  r = liftmpc::test::run(base + "--plant-params 4,0.03,abc,0.033,9.81" + " 2>&1");
  EXPECT_EQ(r.exit_code, 2) << r.out;
  EXPECT_NE(r.out.find("--plant-params[2]"), std::string::npos) << r.out;
  r = liftmpc::test::run(base + "--plant-params 4,-1,1,0.033,9.81" + " 2>&1");
  EXPECT_EQ(r.exit_code, 2) << r.out;
  EXPECT_NE(r.out.find("plant (--plant-params)"), std::string::npos) << r.out;
  r = liftmpc::test::run(cli(96) + "closed-loop --no-plot --x0 1,2 --out " + dir + " 2>&1");
  EXPECT_EQ(r.exit_code, 2) << r.out;
  EXPECT_NE(r.out.find("need --ocp"), std::string::npos) << r.out;

  Service svc(96, dir);
  r = liftmpc::test::run(base + "--duration 2 --plant-params 4,0.045,1,0.033,9.81");
  ASSERT_EQ(r.exit_code, 0) << r.out;
  EXPECT_NE(r.out.find("parameters --plant-params"), std::string::npos) << r.out;
  std::ifstream csv(dir + "/closed_loop.csv");
  std::string line;
  int rows = -1;
  while (std::getline(csv, line)) ++rows;
  EXPECT_EQ(rows, 8);  // 2 s at Ts = 0.25
}
