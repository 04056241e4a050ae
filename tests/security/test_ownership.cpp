// OwnershipTable (service/src/ownership.hpp): the rule without DDS.
#include <gtest/gtest.h>

#include <thread>
#include <vector>

#include "ownership.hpp"

using liftmpc::service::OwnershipTable;
using liftmpc::service::ParticipantId;

namespace {
ParticipantId pid(uint8_t k) {
  ParticipantId p{};
  p.fill(0x01);
  p[11] = k;
  return p;
}
}  // namespace

TEST(Ownership, FirstAcceptedDefinerOwnsOthersAreRejectedByName) {
  OwnershipTable t;
  EXPECT_TRUE(t.check_define("robot", pid(1)).allowed);
  EXPECT_TRUE(t.claim("robot", pid(1)).allowed);
  EXPECT_EQ(t.owner("robot"), pid(1));
  EXPECT_TRUE(t.check_define("robot", pid(1)).allowed);  // the owner redefines
  const auto d = t.check_define("robot", pid(2));
  EXPECT_FALSE(d.allowed);
  EXPECT_NE(d.reason.find("ocp_id: 'robot' belongs to participant 01.01.01.01.01.01.01.01.01.01.01.01"),
            std::string::npos) << d.reason;
  EXPECT_NE(d.reason.find("definition from participant 01.01.01.01.01.01.01.01.01.01.01.02"), std::string::npos)
      << d.reason;
  const auto r = t.check_remove("robot", pid(2));
  EXPECT_FALSE(r.allowed);
  EXPECT_NE(r.reason.find("a removal from participant"), std::string::npos) << r.reason;
  EXPECT_TRUE(t.check_remove("robot", pid(1)).allowed);
  // Other ids are independent.
  EXPECT_TRUE(t.check_define("pendulum", pid(2)).allowed);
}

TEST(Ownership, RacingFirstDefinitionsTheFirstClaimWins) {
  OwnershipTable t;
  EXPECT_TRUE(t.check_define("x", pid(1)).allowed);
  EXPECT_TRUE(t.check_define("x", pid(2)).allowed);  // both pass the check (no owner yet)
  EXPECT_TRUE(t.claim("x", pid(2)).allowed);
  EXPECT_FALSE(t.claim("x", pid(1)).allowed);      // claimed second: refused
  EXPECT_EQ(t.owner("x"), pid(2));
}

TEST(Ownership, RemovalFreesAndOwnerGoneMakesIdsOwnerless) {
  OwnershipTable t;
  ASSERT_TRUE(t.claim("a", pid(1)).allowed);
  ASSERT_TRUE(t.claim("b", pid(1)).allowed);
  ASSERT_TRUE(t.claim("c", pid(2)).allowed);
  t.forget("a");
  EXPECT_FALSE(t.owner("a").has_value());
  EXPECT_TRUE(t.claim("a", pid(3)).allowed);
  const auto gone = t.participant_gone(pid(1));
  EXPECT_EQ(gone, std::vector<std::string>{"b"});
  EXPECT_TRUE(t.check_define("b", pid(4)).allowed);  // adoptable
  EXPECT_TRUE(t.claim("b", pid(4)).allowed);
  EXPECT_FALSE(t.check_define("c", pid(4)).allowed);  // still owned
  EXPECT_EQ(t.size(), 3u);
}

TEST(Ownership, ConcurrentUseIsSafe) {
  OwnershipTable t;
  std::vector<std::thread> th;
  for (int k = 0; k < 4; ++k)
    th.emplace_back([&, k] {
      for (int i = 0; i < 2000; ++i) {
        const std::string id = "id" + std::to_string(i % 50);
        (void)t.check_define(id, pid(static_cast<uint8_t>(k)));
        (void)t.claim(id, pid(static_cast<uint8_t>(k)));
        if (i % 7 == 0) t.forget(id);
        if (i % 101 == 0) (void)t.participant_gone(pid(static_cast<uint8_t>(k)));
      }
    });
  for (auto& x : th) x.join();
  EXPECT_LE(t.size(), 50u);
}
