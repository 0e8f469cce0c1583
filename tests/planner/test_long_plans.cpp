// The long plans: the walk and the kick, planned cold and verified. Minutes each on a 2-core
// machine (docs/planner.md), beyond the suite's budget: they run with MCPC_LONG_TESTS=1
// (`MCPC_LONG_TESTS=1 scripts/test -R Long`) and are skipped otherwise; their own test binary
// carries a 2-hour timeout.
#include <gtest/gtest.h>

#include <algorithm>
#include <cstdio>
#include <cstdlib>
#include <string>

#include "mcpc/planner/sampler.hpp"
#include "solve_test_support.hpp"

namespace mcpc::planner {
namespace {

bool long_tests() {
  const char* enabled = std::getenv("MCPC_LONG_TESTS");
  return enabled && std::string(enabled) == "1";
}

// Issue 23's bars on the motion: every foot point below 0.2 m above the floor all along (1 kHz),
// and the right hand, where the scenario has one, below 1.0 m at the end.
void expect_a_motion_a_person_accepts(const PlanningOutcome& o, const Scenario& s) {
  PlanSampler sampler(o.plan, s);
  double highest_foot = -1.0;
  for (double t = 0.0; t <= sampler.duration(); t += 1e-3) {
    const PlanSample& sample = sampler.sample(t);
    for (std::size_t c = 0; c < s.contacts.size(); ++c)
      if (s.contacts[c].name.find("foot") != std::string::npos)
        for (const Eigen::Vector3d& p : sample.contacts[c].p_world)
          highest_foot = std::max(highest_foot, p.z());
  }
  EXPECT_LT(highest_foot, 0.2);
  const PlanSample& end = sampler.sample(sampler.duration());
  for (std::size_t c = 0; c < s.contacts.size(); ++c) {
    if (s.contacts[c].name != "right_hand") continue;
    for (const Eigen::Vector3d& p : end.contacts[c].p_world) EXPECT_LT(p.z(), 1.0);
  }
  std::printf("highest foot point %.3f m\n", highest_foot);
}

void plan_long_scenario(const std::string& name) {
  if (!long_tests()) GTEST_SKIP() << "set MCPC_LONG_TESTS=1 to run";
  VerificationReport report;
  const PlanningOutcome o = test::plan_and_verify(name, Discretisation::taylor, report);
  EXPECT_TRUE(o.result.success) << o.result.status;
  EXPECT_TRUE(report.passed);
  expect_a_motion_a_person_accepts(o, test::shipped_scenario(name));
}

TEST(PlanScenarioLong, WalkFourStepsSolvesAndVerifies) {
  plan_long_scenario("walk_4_steps");
}

TEST(PlanScenarioLong, KickHandOnTableSolvesAndVerifies) {
  plan_long_scenario("kick_hand_on_table");
}

// Issue 23: a weight shift whose lifted (right) foot carries at most 40 N per point (a sore
// foot) failed with the Gauss–Newton Hessian, the weight shift's default (3,545 iterations,
// Maximum_Iterations_Exceeded), while L-BFGS planned it. The scenario's own Hessian must plan it.
TEST(PlanScenarioLong, AForceCappedWeightShiftSolvesWithTheDefaultHessian) {
  if (!long_tests()) GTEST_SKIP() << "set MCPC_LONG_TESTS=1 to run";
  Scenario s = test::shipped_scenario("weight_shift");
  for (ContactBody& body : s.contacts)
    if (body.name == "right_foot") body.max_normal_force_N = 40.0;
  SolveSettings settings;
  settings.max_iterations = 3000;
  const PlanningOutcome o = plan_scenario(s, ProblemOptions{}, settings);
  std::printf("force-capped weight shift (%s): %s in %d iterations, cost %.4f\n",
              hessian_name(s.hessian), o.result.status.c_str(), o.result.iterations, o.result.cost);
  EXPECT_TRUE(o.result.success) << o.result.status;
  EXPECT_TRUE(verify_plan(o.plan, s, 1000.0).passed);
}

}  // namespace
}  // namespace mcpc::planner
