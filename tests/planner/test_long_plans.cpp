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
}

TEST(PlanScenarioLong, WalkFourStepsSolvesAndVerifies) {
  plan_long_scenario("walk_4_steps");
}

TEST(PlanScenarioLong, KickHandOnTableSolvesAndVerifies) {
  plan_long_scenario("kick_hand_on_table");
}

}  // namespace
}  // namespace mcpc::planner
