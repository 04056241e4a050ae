// liftmpc-service end to end: a real service process on loopback, driven by a
// raw-DDS test client. Each test uses its own domain id (130..139).
#include <gtest/gtest.h>

#include <cmath>
#include <ctime>
#include <limits>

#include "service_fixture.hpp"
#include "liftmpc/ocp_solver.hpp"
#include "liftmpc/problems.hpp"

using namespace liftmpc;
using liftmpc::ddstest::TestClient;
using namespace std::chrono_literals;

namespace {


OcpDefinition robot(const std::string& id, IntegratorScheme s = IntegratorScheme::EXACT_LIFTED, int stages = 4) {
  OcpDefinition d = problems::delta_robot(s, stages, 1);
  d.id = id;
  return d;
}

OcpDefinition chain(const std::string& id, int nm) {
  OcpDefinition d = problems::chain(nm);
  d.id = id;
  return d;
}

// The k-th estimate of a delta-robot sequence: the equilibrium state, perturbed.
StateEstimate estimate_for(const OcpDefinition& def, uint64_t seq) { return liftmpc::ddstest::delta_robot_estimate(def.id, seq); }

StateEstimate chain_estimate(const std::string& id, int nm, uint64_t seq) {
  StateEstimate e;
  e.ocp_id = id;
  e.sequence = seq;
  e.x0 = problems::chain_x0(nm);
  for (std::size_t i = 0; i < e.x0.size(); ++i) e.x0[i] += 1e-3 * std::cos(0.3 * static_cast<double>(seq) + static_cast<double>(i));
  return e;
}

void expect_near_vec(const std::vector<double>& a, const std::vector<double>& b, double tol, const char* what) {
  ASSERT_EQ(a.size(), b.size()) << what;
  for (std::size_t i = 0; i < a.size(); ++i) EXPECT_NEAR(a[i], b[i], tol) << what << "[" << i << "]";
}

// The service process and its log, shm cleanup: service_fixture.hpp.
class ServiceTest : public liftmpc::ddstest::ServiceFixture {};

}  // namespace

TEST_F(ServiceTest, DefineAcceptedAndSolutionsEqualInProcessSolver) {
  start_service(130);
  TestClient c(130);
  ASSERT_TRUE(c.wait_service());
  ASSERT_TRUE(c.ping());
  const OcpDefinition def = robot("robot");
  const OcpStatus st = define_ok(c, def);

  std::string err;
  auto local = OcpSolver::create(def, &err);
  ASSERT_TRUE(local) << err;
  EXPECT_EQ(st.dims.nx, local->dims().nx);
  EXPECT_EQ(st.dims.nu, local->dims().nu);
  EXPECT_EQ(st.dims.ny, local->dims().ny);
  EXPECT_EQ(st.dims.ny_N, local->dims().ny_N);
  EXPECT_EQ(st.dims.N, def.N);

  RtiSolution ref;
  for (uint64_t k = 1; k <= 10; ++k) {
    const StateEstimate e = estimate_for(def, k);
    const RtiSolution s = c.solve(e);
    local->feedback(e, ref);
    local->prepare(true);
    SCOPED_TRACE("sample " + std::to_string(k));
    EXPECT_EQ(s.status, ref.status) << s.message;
    EXPECT_EQ(s.status, SolveStatus::SUCCESS) << s.message;
    EXPECT_EQ(s.sequence, k);
    EXPECT_EQ(s.stamp_ns, e.stamp_ns);
    EXPECT_EQ(s.u0.size(), static_cast<std::size_t>(st.dims.nu));
    expect_near_vec(s.u0, ref.u0, 1e-12, "u0");
    expect_near_vec(s.U, ref.U, 1e-12, "U");
    expect_near_vec(s.X, ref.X, 1e-12, "X");
    EXPECT_NEAR(s.stats.cost, ref.stats.cost, 1e-12 * std::max(1.0, std::abs(ref.stats.cost)));
    EXPECT_EQ(s.stats.qp_iterations, ref.stats.qp_iterations);
    EXPECT_GT(s.stats.feedback_us, 0.0);
  }
  // The service logs the definition and prints statistics lines.
  std::this_thread::sleep_for(1200ms);
  const std::string log = service_.log();
  EXPECT_NE(log.find("accepted ocp 'robot'"), std::string::npos) << log;
  EXPECT_NE(log.find("stats ocp 'robot'"), std::string::npos) << log;
}

TEST_F(ServiceTest, TwentyOcpsInterleavedEveryEstimateAnswered) {
  start_service(131, {"--threads", "2"});
  TestClient c(131);
  ASSERT_TRUE(c.wait_service());
  ASSERT_TRUE(c.ping());
  std::vector<OcpDefinition> defs;
  std::vector<int> chain_nm;
  const IntegratorScheme schemes[] = {IntegratorScheme::STANDARD, IntegratorScheme::EXACT_LIFTED,
                                      IntegratorScheme::INEXACT_REUSE, IntegratorScheme::SIMPLIFIED_NEWTON,
                                      IntegratorScheme::SINGLE_NEWTON};
  for (int i = 0; i < 10; ++i) {
    defs.push_back(robot("robot" + std::to_string(i), schemes[i % 5], i % 5 == 4 ? 3 : 2 + i % 3));
    chain_nm.push_back(0);
    const int nm = 3 + i % 3;
    defs.push_back(chain("chain" + std::to_string(i), nm));
    chain_nm.push_back(nm);
  }
  for (const auto& d : defs) c.define(d);  // all at once
  for (const auto& d : defs) {
    OcpStatus st;
    ASSERT_TRUE(c.wait_status(d.id, &st, 40s)) << d.id;
    ASSERT_EQ(st.code, OcpStatusCode::ACCEPTED) << d.id << ": " << st.message;
  }
  // Rounds of interleaved estimates: 3 rounds sent back to back, then wait.
  const int rounds = 12;
  std::size_t sent = 0;
  for (int r = 1; r <= rounds; ++r) {
    for (std::size_t i = 0; i < defs.size(); ++i) {
      const uint64_t seq = 1000 * (i + 1) + r;
      const StateEstimate e = chain_nm[i] ? chain_estimate(defs[i].id, chain_nm[i], seq) : estimate_for(defs[i], seq);
      c.send(e);
      ++sent;
    }
    if (r % 3 == 0) {
      ASSERT_TRUE(c.wait_solutions(sent, 30s)) << c.solutions().size() << " of " << sent;
    }
  }
  const auto sols = c.solutions();
  EXPECT_EQ(sols.size(), sent);
  EXPECT_EQ(c.solutions_received(), sent) << "duplicates or strays";
  for (std::size_t i = 0; i < defs.size(); ++i) {
    for (int r = 1; r <= rounds; ++r) {
      const uint64_t seq = 1000 * (i + 1) + r;
      auto it = sols.find({defs[i].id, seq});
      ASSERT_NE(it, sols.end()) << defs[i].id << " #" << seq << " lost";
      EXPECT_EQ(it->second.status, SolveStatus::SUCCESS) << defs[i].id << ": " << it->second.message;
      EXPECT_EQ(it->second.ocp_id, defs[i].id);
      EXPECT_EQ(it->second.sequence, seq);
    }
  }
}

TEST_F(ServiceTest, LateServiceReceivesEarlierDefinitions) {
  TestClient c(132);
  const OcpDefinition a = robot("early_robot"), b = chain("early_chain", 3);
  c.define(a);
  c.define(b);
  std::this_thread::sleep_for(300ms);
  start_service(132);  // after the definitions were published
  OcpStatus st;
  ASSERT_TRUE(c.wait_status(a.id, &st, 30s));
  EXPECT_EQ(st.code, OcpStatusCode::ACCEPTED) << st.message;
  ASSERT_TRUE(c.wait_status(b.id, &st, 30s));
  EXPECT_EQ(st.code, OcpStatusCode::ACCEPTED) << st.message;
  ASSERT_TRUE(c.wait_service());
  ASSERT_TRUE(c.ping());
  const RtiSolution s = c.solve(estimate_for(a, 1));
  EXPECT_EQ(s.status, SolveStatus::SUCCESS) << s.message;
  const RtiSolution s2 = c.solve(chain_estimate(b.id, 3, 2));
  EXPECT_EQ(s2.status, SolveStatus::SUCCESS) << s2.message;
}

TEST_F(ServiceTest, ServiceKilledAndRestartedMidRun) {
  start_service(133);
  TestClient c(133);
  ASSERT_TRUE(c.wait_service());
  ASSERT_TRUE(c.ping());
  const OcpDefinition def = robot("survivor");
  define_ok(c, def);
  for (uint64_t k = 1; k <= 5; ++k) EXPECT_EQ(c.solve(estimate_for(def, k)).status, SolveStatus::SUCCESS);

  const std::size_t statuses_before = c.status_count(def.id);
  service_.kill9();
  // Requests while no service runs are not answered (nothing crashes).
  c.send(estimate_for(def, 6));
  std::this_thread::sleep_for(300ms);
  start_service(133);
  // The restarted service gets the definition from the client's TRANSIENT_LOCAL writer.
  OcpStatus st;
  ASSERT_TRUE(c.wait_status(def.id, &st, 30s, statuses_before)) << "no status from the restarted service";
  EXPECT_EQ(st.code, OcpStatusCode::ACCEPTED) << st.message;
  // The new service's endpoints match; later requests are answered.
  const auto deadline = std::chrono::steady_clock::now() + 30s;
  bool answered = false;
  uint64_t seq = 100;
  while (!answered && std::chrono::steady_clock::now() < deadline) {
    StateEstimate e = estimate_for(def, ++seq);
    c.send(e);
    answered = c.wait_solution(def.id, seq, nullptr, 500ms);
  }
  ASSERT_TRUE(answered);
  for (uint64_t k = 1; k <= 10; ++k) {
    const RtiSolution s = c.solve(estimate_for(def, 200 + k));
    EXPECT_EQ(s.status, SolveStatus::SUCCESS) << s.message;
  }
  EXPECT_TRUE(service_.alive());
}

TEST_F(ServiceTest, BadDefinitionsRejectedWithTheFieldWhileValidOnesKeepRunning) {
  start_service(134);
  TestClient c(134);
  ASSERT_TRUE(c.wait_service());
  ASSERT_TRUE(c.ping());
  const OcpDefinition good = robot("good");
  define_ok(c, good);
  uint64_t seq = 0;
  auto serve_good = [&] {
    const RtiSolution s = c.solve(estimate_for(good, ++seq));
    EXPECT_EQ(s.status, SolveStatus::SUCCESS) << s.message;
  };
  serve_good();

  struct Bad {
    std::string id, field;
    std::function<void(OcpDefinition&)> edit;
  };
  const double nan = std::numeric_limits<double>::quiet_NaN();
  std::vector<Bad> bad = {
      {"bad_model", "model", [](OcpDefinition& d) { d.model = "no_such_robot"; }},
      {"bad_N0", "N", [](OcpDefinition& d) { d.N = 0; }},
      {"bad_Nhuge", "N", [](OcpDefinition& d) { d.N = 10000000; }},
      {"bad_Ts0", "Ts", [](OcpDefinition& d) { d.Ts = 0.0; }},
      {"bad_Tsneg", "Ts", [](OcpDefinition& d) { d.Ts = -0.01; }},
      {"bad_Wnan", "cost.W", [nan](OcpDefinition& d) { d.cost.W.data[0] = nan; }},
      {"bad_Wsize", "cost.W", [](OcpDefinition& d) { d.cost.W = Matrix::identity(3); }},
      {"bad_bounds", "constraints.u.lower", [](OcpDefinition& d) {
         d.constraints.u.lower[0] = 5.0;
         d.constraints.u.upper[0] = -5.0;
       }},
      {"bad_S7", "integrator.stages", [](OcpDefinition& d) { d.integrator.stages = 7; }},
      {"bad_single_S2", "integrator.stages", [](OcpDefinition& d) {
         d.integrator.scheme = IntegratorScheme::SINGLE_NEWTON;
         d.integrator.stages = 2;
       }},
  };
  for (const auto& b : bad) {
    OcpDefinition d = robot(b.id);
    b.edit(d);
    c.define(d);
    serve_good();  // interleaved with the bad definitions
  }
  // An enum value outside the IDL constants, sent as a raw message.
  {
    msg::OcpDefinition m;
    liftmpc::dds::to_msg(robot("bad_scheme"), m);
    m.integrator().scheme(9);
    c.define_raw(m);
    bad.push_back({"bad_scheme", "integrator.scheme", nullptr});
  }
  for (const auto& b : bad) {
    OcpStatus st;
    ASSERT_TRUE(c.wait_status(b.id, &st, 30s)) << b.id;
    EXPECT_EQ(st.code, OcpStatusCode::REJECTED) << b.id;
    EXPECT_NE(st.message.find(b.field), std::string::npos) << b.id << ": '" << st.message << "' lacks " << b.field;
    // An estimate for a rejected OCP gets an error solution saying so.
    StateEstimate e = estimate_for(good, ++seq);
    e.ocp_id = b.id;
    const RtiSolution s = c.solve(e);
    EXPECT_EQ(s.status, SolveStatus::UNKNOWN_OCP) << b.id;
    EXPECT_NE(s.message.find("rejected"), std::string::npos) << s.message;
  }
  serve_good();
  const std::string log = service_.log();
  EXPECT_NE(log.find("rejected ocp 'bad_model'"), std::string::npos) << log;
}

TEST_F(ServiceTest, BadEstimatesGetErrorSolutionsAndServiceKeepsServing) {
  start_service(135);
  TestClient c(135);
  ASSERT_TRUE(c.wait_service());
  ASSERT_TRUE(c.ping());
  const OcpDefinition good = robot("good");
  const OcpStatus st = define_ok(c, good);
  uint64_t seq = 0;

  StateEstimate e = estimate_for(good, ++seq);
  e.x0.resize(5);
  RtiSolution s = c.solve(e);
  EXPECT_EQ(s.status, SolveStatus::INVALID_INPUT);
  EXPECT_NE(s.message.find("x0"), std::string::npos) << s.message;
  EXPECT_EQ(s.sequence, seq);

  e = estimate_for(good, ++seq);
  e.x0[3] = std::numeric_limits<double>::quiet_NaN();
  s = c.solve(e);
  EXPECT_EQ(s.status, SolveStatus::INVALID_INPUT);
  EXPECT_NE(s.message.find("x0"), std::string::npos) << s.message;

  e = estimate_for(good, ++seq);
  e.x0[0] = std::numeric_limits<double>::infinity();
  EXPECT_EQ(c.solve(e).status, SolveStatus::INVALID_INPUT);

  e = estimate_for(good, ++seq);
  e.yref = {1.0, 2.0};  // neither ny nor N * ny
  s = c.solve(e);
  EXPECT_EQ(s.status, SolveStatus::INVALID_INPUT);
  EXPECT_NE(s.message.find("yref"), std::string::npos) << s.message;

  e = estimate_for(good, ++seq);
  e.ocp_id = "nobody";
  s = c.solve(e);
  EXPECT_EQ(s.status, SolveStatus::UNKNOWN_OCP);
  EXPECT_NE(s.message.find("nobody"), std::string::npos) << s.message;

  // Still served, and the solution has the advertised sizes.
  s = c.solve(estimate_for(good, ++seq));
  EXPECT_EQ(s.status, SolveStatus::SUCCESS) << s.message;
  EXPECT_EQ(s.X.size(), static_cast<std::size_t>((st.dims.N + 1) * st.dims.nx));
  EXPECT_EQ(s.U.size(), static_cast<std::size_t>(st.dims.N * st.dims.nu));

  // Redefinition replaces the OCP (new dimensions), removal frees it.
  OcpDefinition replaced = chain("good", 3);  // nx = 12 (the robot has 18)
  const OcpStatus st2 = define_ok(c, replaced);
  EXPECT_EQ(st2.dims.nx, static_cast<int>(problems::chain_x0(3).size()));
  s = c.solve(chain_estimate("good", 3, ++seq));
  EXPECT_EQ(s.status, SolveStatus::SUCCESS) << s.message;
  s = c.solve(estimate_for(good, ++seq));  // the robot's x0 no longer fits
  EXPECT_EQ(s.status, SolveStatus::INVALID_INPUT);

  const std::size_t before = c.status_count("good");
  c.remove("good");
  OcpStatus removed;
  ASSERT_TRUE(c.wait_status("good", &removed, 20s, before));
  EXPECT_EQ(removed.code, OcpStatusCode::REMOVED);
  s = c.solve(chain_estimate("good", 3, ++seq));
  EXPECT_EQ(s.status, SolveStatus::UNKNOWN_OCP);
  EXPECT_TRUE(service_.alive());
}

TEST_F(ServiceTest, SlowOcpDoesNotDelayOthers) {
  start_service(136, {"--threads", "2"});
  TestClient c(136);
  ASSERT_TRUE(c.wait_service());
  ASSERT_TRUE(c.ping());
  // Slow: a long chain horizon in SQP mode (each feedback iterates to the tolerance).
  OcpDefinition slow = chain("slow", 5);
  slow.N = 120;
  slow.options.mode = SolverMode::SQP;
  slow.options.max_sqp_iterations = 30;
  slow.options.sqp_tolerance = 1e-14;
  define_ok(c, slow);
  const OcpDefinition fast = robot("fast");
  define_ok(c, fast);
  for (uint64_t k = 1; k <= 3; ++k) EXPECT_EQ(c.solve(estimate_for(fast, k)).status, SolveStatus::SUCCESS);

  StateEstimate se = chain_estimate("slow", 5, 1);
  for (double& v : se.x0) v += 0.05;  // far from the iterate: the SQP needs many iterations
  c.send(se);
  std::this_thread::sleep_for(5ms);  // the slow feedback is running on a worker now
  const auto t0 = std::chrono::steady_clock::now();
  for (uint64_t k = 10; k < 15; ++k) {
    const RtiSolution s = c.solve(estimate_for(fast, k));
    EXPECT_EQ(s.status, SolveStatus::SUCCESS) << s.message;
  }
  const double fast_ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
  RtiSolution slow_sol;
  ASSERT_TRUE(c.wait_solution("slow", 1, &slow_sol, 40s));
  const double slow_ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
  // The five fast answers arrived before the slow one (which was sent first).
  EXPECT_LT(c.arrival("fast", 14), c.arrival("slow", 1))
      << "fast answers took " << fast_ms << " ms, the slow one " << slow_ms << " ms (feedback "
      << slow_sol.stats.feedback_us << " us)";
  std::cerr << "slow feedback " << slow_sol.stats.feedback_us << " us, fast answers " << fast_ms << " ms\n";
  EXPECT_GT(slow_sol.stats.feedback_us, 5.0 * 1000) << "the slow OCP was not slow; the test proves nothing";
}
