// The scheme table (liftmpc/schemes.hpp) is the one rule: its names, values and
// supported S are what JSON, the validation and Integrator::create use, and the
// validation accepts exactly what the integrator factory can build.
#include <gtest/gtest.h>

#include <set>
#include <string>

#include "liftmpc/integrator.hpp"
#include "liftmpc/json.hpp"
#include "liftmpc/ocp_validate.hpp"
#include "liftmpc/problems.hpp"
#include "liftmpc/registry.hpp"

using namespace liftmpc;

TEST(SchemeTable, NamesAndValuesAreUniqueAndStagesWithinTheLimits) {
  std::set<std::string> names, enumerators;
  std::set<int32_t> values;
  for (const auto& s : kIntegratorSchemes) {
    EXPECT_TRUE(names.insert(s.name).second) << s.name;
    EXPECT_TRUE(enumerators.insert(s.enumerator).second) << s.enumerator;
    EXPECT_TRUE(values.insert(static_cast<int32_t>(s.value)).second) << s.name;
    EXPECT_EQ(scheme_info(s.value), &s);
    EXPECT_STREQ(to_string(s.value), s.name);
    EXPECT_FALSE(s.supports(0)) << s.name;
    EXPECT_FALSE(s.supports(OcpLimits::kMaxStages + 1)) << s.name;
    EXPECT_TRUE(s.supports(1)) << s.name;
  }
  EXPECT_EQ(scheme_info(static_cast<IntegratorScheme>(99)), nullptr);
  EXPECT_EQ(stages_text(*scheme_info(IntegratorScheme::SINGLE_NEWTON)), "1, 3, 4");
  EXPECT_EQ(stages_text(*scheme_info(IntegratorScheme::SINGLE_NEWTON), " or "), "1, 3 or 4");
}

TEST(SchemeTable, JsonNamesComeFromTheTable) {
  for (const auto& s : kIntegratorSchemes) {
    OcpDefinition d = problems::delta_robot(s.value, 1, 1);
    const std::string j = to_json(d);
    EXPECT_NE(j.find(std::string("\"scheme\": \"") + s.name + "\""), std::string::npos) << j.substr(0, 300);
    OcpDefinition back;
    std::string err;
    ASSERT_TRUE(from_json(j, back, &err)) << err;
    EXPECT_EQ(back.integrator.scheme, s.value);
  }
}

TEST(SchemeTable, ValidationAcceptsExactlyWhatTheFactoryBuilds) {
  // For every scheme and S in 0..kMaxStages+1: check_ocp accepts the definition
  // iff Integrator::create builds the integrator, and both name the same field.
  auto model = create_model("pendulum", {}, nullptr);
  ASSERT_TRUE(model);
  for (const auto& s : kIntegratorSchemes) {
    for (int S = 0; S <= OcpLimits::kMaxStages + 1; ++S) {
      OcpDefinition d = problems::delta_robot(s.value, 1, 1);
      d.integrator.stages = S;
      const OcpCheck c = check_ocp(d);
      std::string err;
      IntegratorSettings ig = d.integrator;
      const bool built = Integrator::create(*model, ig, 0.05, &err) != nullptr;
      EXPECT_EQ(c.ok(), built) << s.name << " S = " << S << ": validation '" << format_errors(c.errors)
                               << "', factory '" << err << "'";
      EXPECT_EQ(built, s.supports(S)) << s.name << " S = " << S;
      if (!built) {
        EXPECT_EQ(err.rfind("integrator.stages: ", 0), 0u) << err;
        ASSERT_FALSE(c.errors.empty());
        EXPECT_EQ(c.errors[0].field, "integrator.stages") << format_errors(c.errors);
      }
    }
  }
}

TEST(SchemeTable, UnknownValuesAreRejectedEverywhereWithTheKnownList) {
  OcpDefinition d = problems::delta_robot(IntegratorScheme::EXACT_LIFTED, 4, 1);
  d.integrator.scheme = static_cast<IntegratorScheme>(static_cast<int32_t>(std::size(kIntegratorSchemes)) + 3);
  const OcpCheck c = check_ocp(d);
  ASSERT_FALSE(c.ok());
  const std::string v = format_errors(c.errors);
  EXPECT_NE(v.find("integrator.scheme: invalid value"), std::string::npos) << v;
  auto model = create_model("pendulum", {}, nullptr);
  std::string err;
  EXPECT_EQ(Integrator::create(*model, d.integrator, 0.05, &err), nullptr);
  for (const auto& s : kIntegratorSchemes) {
    EXPECT_NE(v.find(s.name), std::string::npos) << v;
    EXPECT_NE(err.find(s.name), std::string::npos) << err;
  }
}
