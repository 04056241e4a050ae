// A group of liftmpc-service processes on one domain (docs/scale-out.md):
// OCPs spread by rendezvous hashing (none twice, none unserved), all
// answered exactly once by the service the status names; a service added
// later takes its share; one stopped cleanly hands over; definitions and
// removals during a handover are not lost; the placement weighs the load
// (the members' workers, the OCPs' measured steps). Domains 80..84, 88.
#include "group_harness.hpp"

using namespace liftmpc;
using namespace liftmpc::grouptest;
using namespace std::chrono_literals;

namespace {

std::vector<std::string> ids_of(int n, const std::string& prefix = "robot") {
  std::vector<std::string> ids;
  for (int i = 0; i < n; ++i) ids.push_back(prefix + std::to_string(i));
  return ids;
}

// Every id's latest status: ACCEPTED by its expected primary over `members`.
bool wait_placement(GroupClient& c, const std::vector<std::string>& ids, const std::vector<std::string>& members,
                    std::chrono::milliseconds timeout = 30s) {
  return c.wait_statuses(
      ids,
      [&](const OcpStatus& s) {
        return s.code == OcpStatusCode::ACCEPTED && s.service == expected_primary(members, s.ocp_id);
      },
      timeout);
}

// One estimate per id; each must be answered exactly once, SUCCESS, by the
// expected primary. Returns the number of OCPs each service answered.
std::map<std::string, int> solve_round(GroupClient& c, const std::vector<std::string>& ids,
                                       const std::vector<std::string>& members, uint64_t seq) {
  const Round r = answer_round(
      c, ids, seq, SolveStatus::SUCCESS, [&](const std::string& id) { return expected_primary(members, id); }, 20s);
  EXPECT_TRUE(r.answered) << "round " << seq << ": not all answered";
  return r.per_service;
}

}  // namespace

TEST(GroupPlacement, RendezvousSpreadsAndMovesOnlyTheChangedShare) {
  const std::vector<std::string> two = {"a", "b"}, three = {"a", "b", "c"};
  std::map<std::string, int> n2, n3;
  int moved = 0, moved_not_to_c = 0;
  for (int i = 0; i < 3000; ++i) {
    const std::string id = "ocp" + std::to_string(i);
    const std::string p2 = expected_primary(two, id), p3 = expected_primary(three, id);
    ++n2[p2];
    ++n3[p3];
    if (p2 != p3) {
      ++moved;
      if (p3 != "c") ++moved_not_to_c;
    }
  }
  EXPECT_NEAR(n2["a"], 1500, 150);
  EXPECT_NEAR(n3["c"], 1000, 150);
  EXPECT_EQ(moved, n3["c"]);   // only what c takes moves
  EXPECT_EQ(moved_not_to_c, 0);
  // A required service serves alone; its standby is another one.
  const service::Placement p = service::place(three, "x", "b", true);
  ASSERT_TRUE(p.primary && p.standby);
  EXPECT_EQ(*p.primary, "b");
  EXPECT_NE(*p.standby, "b");
  EXPECT_EQ(service::place(three, "x", "zz", true).primary, nullptr);
  // The standby is the second-best score, never the primary.
  for (int i = 0; i < 200; ++i) {
    const service::Placement q = service::place(three, "id" + std::to_string(i), {}, true);
    ASSERT_TRUE(q.primary && q.standby);
    EXPECT_NE(*q.primary, *q.standby);
  }
}

// The load-aware plan (docs/scale-out.md, "Load"): with worker capacities and
// the OCPs' demands, an OCP whose rendezvous primary has no spare workers for it
// goes to the next member that has; with no room anywhere, to the member with the
// most spare workers; unknown demands (0) and no worker capacities: rendezvous.
TEST(GroupPlacement, LoadPlanPrefersTheMemberWithSpareWorkers) {
  const std::vector<std::string> two = {"a", "b"};
  std::vector<std::string> pref_a;
  for (int i = 0; pref_a.size() < 4; ++i) {
    const std::string id = "w" + std::to_string(i);
    if (expected_primary(two, id) == "a") pref_a.push_back(id);
  }
  std::sort(pref_a.begin(), pref_a.end());  // the plan takes the ids in this order
  const std::map<std::string, double> workers = {{"a", 1.0}, {"b", 1.0}};
  auto plan = [&](std::vector<double> w, const std::map<std::string, double>& wc) {
    std::vector<service::PlannedOcp> o;
    for (std::size_t i = 0; i < w.size(); ++i) o.push_back({pref_a[i], "", false, w[i]});
    return service::plan_placement(two, {}, o, wc);
  };
  // Unknown demands, or no worker capacities: every one on its rendezvous primary.
  for (const auto& [id, p] : plan({0, 0, 0}, workers)) EXPECT_EQ(p.primary, "a") << id;
  for (const auto& [id, p] : plan({0.7, 0.5, 0.4}, {})) EXPECT_EQ(p.primary, "a") << id;
  // 0.7 + 0.5 > 1: the second (in id order) goes to b; the third (0.2) fits on a again.
  {
    const auto p = plan({0.7, 0.5, 0.2}, workers);
    EXPECT_EQ(p.at(pref_a[0]).primary, "a");
    EXPECT_EQ(p.at(pref_a[1]).primary, "b");
    EXPECT_EQ(p.at(pref_a[2]).primary, "a");
    for (const auto& [id, pp] : p) EXPECT_FALSE(pp.over_capacity) << id;
  }
  // An unknown demand goes where the planned demand is still below the workers.
  {
    const auto p = plan({1.0, 0}, workers);
    EXPECT_EQ(p.at(pref_a[1]).primary, "b");
  }
  // No room anywhere: the most spare workers (b: 1 - 0.9), flagged.
  {
    const auto p = plan({0.8, 0.9, 0.5}, workers);
    EXPECT_EQ(p.at(pref_a[0]).primary, "a");
    EXPECT_EQ(p.at(pref_a[1]).primary, "b");
    EXPECT_EQ(p.at(pref_a[2]).primary, "a");  // a 0.2 spare, b 0.1 spare
    EXPECT_TRUE(p.at(pref_a[2]).over_capacity);
  }
}

class Group : public GroupFixture {
 protected:
  // Services a and b on `domain`, then a client that reached them, `ids` defined
  // and placed by rendezvous over {a, b}.
  void two_services_serving(int domain, const std::vector<std::string>& ids) {
    start("a", domain);
    start("b", domain);
    ASSERT_TRUE(wait_view({"a", "b"}));
    client_ = std::make_unique<GroupClient>(domain);
    ASSERT_TRUE(client_->ping("__ping__"));
    for (const auto& id : ids) client_->define(robot(id));
    ASSERT_TRUE(wait_placement(*client_, ids, {"a", "b"})) << "statuses do not show the rendezvous placement";
  }
  void TearDown() override {
    client_.reset();  // before the services stop and the shared-memory cleanup, as a test's local client
    GroupFixture::TearDown();
  }
  std::unique_ptr<GroupClient> client_;
};

TEST_F(Group, TwoServicesSpreadTheOcpsAndAnswerEachEstimateOnce) {
  const int domain = 80;
  const auto ids = ids_of(12);
  ASSERT_NO_FATAL_FAILURE(two_services_serving(domain, ids));
  GroupClient& c = *client_;
  for (uint64_t round = 1; round <= 3; ++round) {
    const auto per = solve_round(c, ids, {"a", "b"}, round);
    EXPECT_GT(per.count("a") ? per.at("a") : 0, 0);
    EXPECT_GT(per.count("b") ? per.at("b") : 0, 0);
  }
  // An unknown id is answered once (UNKNOWN_OCP) by its primary.
  ASSERT_TRUE(answer_round(
                  c, {"nobody"}, 7, SolveStatus::UNKNOWN_OCP,
                  [](const std::string& id) { return expected_primary({"a", "b"}, id); }, 10s)
                  .answered);
}

TEST_F(Group, ThirdServiceTakesItsShareAndACleanStopHandsOver) {
  const int domain = 81;
  const auto ids = ids_of(12);
  ASSERT_NO_FATAL_FAILURE(two_services_serving(domain, ids));
  GroupClient& c = *client_;
  solve_round(c, ids, {"a", "b"}, 1);

  start("c", domain);  // joins: takes the OCPs it now has the best score for
  ASSERT_TRUE(wait_view({"a", "b", "c"}));
  ASSERT_TRUE(wait_placement(c, ids, {"a", "b", "c"})) << "c did not take its share";
  const auto per3 = solve_round(c, ids, {"a", "b", "c"}, 2);
  EXPECT_GT(per3.count("c") ? per3.at("c") : 0, 0) << "c serves nothing";
  EXPECT_EQ(static_cast<int>(ids.size()),
            (per3.count("a") ? per3.at("a") : 0) + (per3.count("b") ? per3.at("b") : 0) +
                (per3.count("c") ? per3.at("c") : 0));

  EXPECT_EQ(proc("b").stop(), 0);  // clean stop: a and c take b's OCPs
  ASSERT_TRUE(wait_view({"a", "c"}));
  ASSERT_TRUE(wait_placement(c, ids, {"a", "c"})) << "b's OCPs were not taken over";
  solve_round(c, ids, {"a", "c"}, 3);
  EXPECT_NE(proc("a").log().find("taking over ocp"), std::string::npos);
}

TEST_F(Group, DefinitionsAndRemovalsDuringAHandoverAreNotLost) {
  const int domain = 82;
  const auto ids = ids_of(10);
  ASSERT_NO_FATAL_FAILURE(two_services_serving(domain, ids));
  GroupClient& c = *client_;

  // a stops; meanwhile new definitions, a redefinition and removals arrive.
  ::kill(proc("a").pid(), SIGTERM);
  const auto fresh = ids_of(4, "late");
  for (const auto& id : fresh) c.define(robot(id));
  const std::vector<std::string> removed = {ids[0], ids[1], ids[2], ids[3]};
  for (const auto& id : removed) c.remove(id);
  OcpDefinition changed = robot(ids[4]);
  changed.N = 15;  // the redefinition must win (its dims say N = 15)
  c.define(changed);
  EXPECT_EQ(proc("a").stop(), 0);

  std::vector<std::string> kept(ids.begin() + 4, ids.end());
  std::vector<std::string> all = kept;
  all.insert(all.end(), fresh.begin(), fresh.end());
  ASSERT_TRUE(wait_view({"b"}));
  ASSERT_TRUE(wait_placement(c, all, {"b"})) << "b does not serve every remaining OCP";
  ASSERT_TRUE(c.wait_statuses({ids[4]}, [](const OcpStatus& s) { return s.dims.N == 15; }, 20s))
      << "the redefinition during the handover was lost";
  solve_round(c, all, {"b"}, 1);
  // The removed ones stay removed: b answers UNKNOWN_OCP.
  ASSERT_TRUE(answer_round(
                  c, removed, 2, SolveStatus::UNKNOWN_OCP, [](const std::string&) { return std::string("b"); },
                  20s, " was revived")
                  .answered);
  // A service started now gets the remaining definitions only.
  start("c", domain);
  ASSERT_TRUE(wait_view({"b", "c"}));
  ASSERT_TRUE(wait_placement(c, all, {"b", "c"}));
  solve_round(c, all, {"b", "c"}, 3);
  const std::string clog = proc("c").log();
  for (const auto& id : removed) EXPECT_EQ(clog.find("'" + id + "'"), std::string::npos) << id << " revived in c";
}

// Capacity (docs/scale-out.md): 'a' announces --capacity 2, 'b' 10. The group
// places each definition on the best-scoring service with capacity left
// (ids in order), so 'a' serves exactly 2 OCPs as primary and 'b' the rest;
// both log the group's load. A removal frees one of 'a''s places: the next
// OCP whose best score is 'a' moves there. Domain 88.
TEST_F(Group, DefinitionsArePlacedWhereCapacityRemains) {
  const int domain = 88;
  start("a", domain, {"--capacity", "2"});
  start("b", domain, {"--capacity", "10"});
  ASSERT_TRUE(wait_view({"a", "b"}));
  client_ = std::make_unique<GroupClient>(domain);
  GroupClient& c = *client_;
  ASSERT_TRUE(c.ping("__ping__"));
  auto ids = ids_of(8, "cap");
  int best_a = 0;
  for (const auto& id : ids) best_a += expected_primary({"a", "b"}, id) == "a";
  ASSERT_GE(best_a, 3) << "the test needs 3 ids whose rendezvous primary is 'a'";
  const std::map<std::string, int> caps = {{"a", 2}, {"b", 10}};
  auto planned = [&](const std::vector<std::string>& held) {
    std::vector<service::PlannedOcp> o;
    for (const auto& id : held) o.push_back({id, "", false});
    return service::plan_placement({"a", "b"}, caps, o);
  };
  auto expect_plan = [&](const std::vector<std::string>& held, const char* when) {
    const auto plan = planned(held);
    int on_a = 0;
    for (const auto& [id, p] : plan) on_a += p.primary == "a";
    EXPECT_EQ(on_a, 2) << when;
    ASSERT_TRUE(c.wait_statuses(
        held,
        [&](const OcpStatus& s) { return s.code == OcpStatusCode::ACCEPTED && s.service == plan.at(s.ocp_id).primary; },
        20s))
        << when << ": statuses do not show the capacity placement";
  };
  for (const auto& id : ids) c.define(robot(id));
  ASSERT_NO_FATAL_FAILURE(expect_plan(ids, "8 OCPs"));
  const auto plan = planned(ids);
  const Round r = answer_round(
      c, ids, 1, SolveStatus::SUCCESS, [&](const std::string& id) { return plan.at(id).primary; }, 20s);
  EXPECT_TRUE(r.answered);
  EXPECT_EQ(r.per_service.count("a") ? r.per_service.at("a") : 0, 2);
  for (const char* n : {"a", "b"})
    EXPECT_TRUE(wait_log(n, "group load: a 2/2, b 6/10, total 8/12 OCPs as primary", 10s)) << proc(n).log();
  // Free one of a's places: the next id whose best score is 'a' moves to it.
  std::string gone;
  for (const auto& [id, p] : plan)
    if (p.primary == "a") gone = id;
  c.remove(gone);
  ids.erase(std::find(ids.begin(), ids.end(), gone));
  ASSERT_NO_FATAL_FAILURE(expect_plan(ids, "after a removal"));
  const auto plan2 = planned(ids);
  answer_round(c, ids, 2, SolveStatus::SUCCESS, [&](const std::string& id) { return plan2.at(id).primary; }, 20s);
}

// The placement weighs the load (docs/scale-out.md, "Load"): two services that
// each solve 1 at once; three OCPs whose rendezvous primary is 'a', all declared
// at 0.1 Hz first (negligible): a warm-up (the process's first solver measures
// slower: cold pages), then h, whose measured step sets the periods (so the test
// does not depend on the machine's speed): h redefined at about 0.7 of a worker,
// then l at about 0.6: together they do not fit on 'a', so the one that sorts
// later moves to 'b', where each is ACCEPTED with its step and answered once by
// the service its status names. Without the load in the plan both stay on 'a'.
TEST_F(Group, PlacementByLoadMovesTheOcpThatDoesNotFit) {
  const int domain = 84;
  start("a", domain);
  start("b", domain);
  ASSERT_TRUE(wait_view({"a", "b"}));
  client_ = std::make_unique<GroupClient>(domain);
  GroupClient& c = *client_;
  ASSERT_TRUE(c.ping("__ping__"));
  std::vector<std::string> ids;
  for (int i = 0; ids.size() < 3; ++i) {
    const std::string id = "load" + std::to_string(i);
    if (expected_primary({"a", "b"}, id) == "a") ids.push_back(id);
  }
  const std::string ref = ids[0], h = ids[1], l = ids[2];
  auto heavy = [](const std::string& id, double period) {
    OcpDefinition d = robot(id);
    d.N = 100;
    d.sample_period = period;
    return d;
  };
  auto accepted_by = [](const std::string& by) {
    return [by](const OcpStatus& s) {
      return s.code == OcpStatusCode::ACCEPTED && s.step_cpu_us > 0 && (by.empty() || s.service == by);
    };
  };
  c.define(heavy(ref, 10));
  ASSERT_TRUE(c.wait_statuses({ref}, accepted_by("a"), 30s)) << "the warm-up is not ACCEPTED by 'a' with a step";
  c.define(heavy(h, 10));
  ASSERT_TRUE(c.wait_statuses({h}, accepted_by("a"), 30s)) << "h is not ACCEPTED by 'a' with a step";
  const double step = c.latest(h).step_cpu_us;
  std::cerr << "steps (CPU, measured by 'a'): warm-up " << c.latest(ref).step_cpu_us << " us, h " << step << " us\n";
  c.define(heavy(h, step * 1e-6 / 0.7));
  ASSERT_TRUE(wait_log("a", "replaced ocp '" + h + "'", 30s));
  ASSERT_TRUE(c.wait_statuses({h}, accepted_by("a"), 30s));
  c.define(heavy(l, step * 1e-6 / 0.6));
  const auto deadline = Clock::now() + 30s;
  bool apart = false;
  while (!apart && Clock::now() < deadline) {
    const OcpStatus sh = c.latest(h), sl = c.latest(l);
    apart = accepted_by("")(sh) && accepted_by("")(sl) && sh.service != sl.service;
    if (!apart) std::this_thread::sleep_for(50ms);
  }
  ASSERT_TRUE(apart) << "h and l are not on different services: h on '" << c.latest(h).service << "', l on '"
                     << c.latest(l).service << "'";
  const std::string moved = std::max(h, l);  // the one that sorts later
  EXPECT_EQ(c.latest(moved).service, "b");
  EXPECT_EQ(c.latest(ref).service, "a");
  const std::vector<std::string> all = {ref, h, l};
  const Round r = answer_round(
      c, all, 1, SolveStatus::SUCCESS, [&](const std::string& id) { return c.latest(id).service; }, 20s);
  EXPECT_TRUE(r.answered);
  for (const char* n : {"a", "b"}) EXPECT_TRUE(wait_log(n, "; workers: a 0.", 10s)) << proc(n).log();
}
