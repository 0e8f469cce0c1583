// The long plans: the walk and the kick, planned cold and verified. Minutes each on a 2-core
// machine (docs/planner.md), beyond the suite's budget: they run with MCPC_LONG_TESTS=1
// (`MCPC_LONG_TESTS=1 scripts/test -R Long`) and are skipped otherwise; their own test binary
// carries a 2-hour timeout.
#include <gtest/gtest.h>

#include <cstdlib>
#include <string>

#include "solve_test_support.hpp"

namespace mcpc::planner {
namespace {

void plan_long_scenario(const std::string& name) {
  const char* enabled = std::getenv("MCPC_LONG_TESTS");
  if (!enabled || std::string(enabled) != "1") GTEST_SKIP() << "set MCPC_LONG_TESTS=1 to run";
  VerificationReport report;
  const SolveResult r = test::plan_and_verify(name, Discretisation::taylor, report).result;
  EXPECT_TRUE(r.success) << r.status;
  EXPECT_TRUE(report.passed);
  // The joint families' worst margins are the moving joints' (the locked ones apart), and a
  // passing plan has no negative margin left (round-off within the tolerance counts as 0).
  const Scenario s = test::shipped_scenario(name);
  for (const ConstraintFamily f : {ConstraintFamily::joint_position,
                                   ConstraintFamily::joint_velocity, ConstraintFamily::torque}) {
    const FamilyReport& family = report.family(f);
    ASSERT_GE(family.where.joint, 0) << family_name(f);
    EXPECT_FALSE(s.locked[static_cast<std::size_t>(family.where.joint)])
        << family_name(f) << ": " << describe(family.where, f, s);
    EXPECT_GE(family.worst_margin, 0.0) << family_name(f);
    if (family.locked_checks > 0) {
      EXPECT_TRUE(s.locked[static_cast<std::size_t>(family.locked_where.joint)]);
      EXPECT_GE(family.locked_worst_margin, 0.0) << family_name(f);
    }
  }
}

TEST(PlanScenarioLong, WalkFourStepsSolvesAndVerifies) {
  plan_long_scenario("walk_4_steps");
}

TEST(PlanScenarioLong, KickHandOnTableSolvesAndVerifies) {
  plan_long_scenario("kick_hand_on_table");
}

}  // namespace
}  // namespace mcpc::planner
