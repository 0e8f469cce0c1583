// The preview controller along the walk (MCPC_LONG_TESTS=1: the offline walk takes minutes, each
// window tens of seconds on a 2-core machine): windows in the second half of the walk, where the
// executing window's plan does not reach the phases a later window needs (the offline tail,
// extend_with_offline), from the plan's own states; every accepted window passes the dense
// verifier, and the first accepted one takes fewer iterations warm than the same window cold.
#include <gtest/gtest.h>

#include <cstdio>
#include <cstdlib>
#include <string>

#include "mcpc/mpc/preview_controller.hpp"
#include "mcpc/planner/plan_window.hpp"
#include "mcpc/planner/sampler.hpp"
#include "mcpc/planner/verify.hpp"
#include "solve_test_support.hpp"

namespace mcpc::mpc {
namespace {

using namespace mcpc::planner;

bool long_tests() {
  const char* enabled = std::getenv("MCPC_LONG_TESTS");
  return enabled && std::string(enabled) == "1";
}

TEST(PreviewControllerLong, WalkWindowsAcceptedVerifyAndWarmTakesFewerIterationsThanCold) {
  if (!long_tests()) GTEST_SKIP() << "set MCPC_LONG_TESTS=1 to run";
  const Scenario full = planner::test::shipped_scenario("walk_4_steps");
  ProblemOptions options;
  options.discretisation = full.discretisation;
  options.taylor_order = full.taylor_order;
  const PlanningOutcome offline = plan_scenario(full, options, SolveSettings{});
  ASSERT_TRUE(offline.result.success) << offline.result.status;
  ControllerConfig config;
  config.deadline_s = 0.0;  // the figures, not a 10 Hz loop (mcpc bench warmstart --deadline)
  config.verify = true;
  config.problem = options;
  config.solve.max_iterations = 400;
  PreviewController controller(full, offline.plan, config, &offline.result.solution);
  int accepted = 0;
  bool compared = false;
  for (const double t : {2.13, 2.56, 2.98, 3.41}) {
    const Plan& plan = controller.executing_plan_at(t);
    PlanSampler sampler(plan, controller.executing_scenario_at(t));
    State state = state_from_sample(sampler.sample(t - plan.start_time_s()));
    state.t_s = t;
    const CycleReport& r = controller.cycle(state, t);
    std::printf("t=%.2f: %s (%s), window %.3f s phases %d+%d, %d iterations, %.1f s\n", t,
                to_string(r.outcome), r.status.c_str(), r.window_start_s, r.first_phase,
                r.phase_count, r.iterations, 1e-3 * r.times.total_ms);
    if (r.outcome != CycleOutcome::accepted) continue;
    ++accepted;
    const VerificationReport report =
        verify_plan(controller.executing_plan(), controller.executing_scenario(), 1000.0);
    EXPECT_TRUE(report.passed) << format_report(report, controller.executing_scenario());
    if (!compared && r.warm_started) {
      SolveSettings cold_settings;
      cold_settings.max_iterations = 1500;
      const PlanningOutcome cold = plan_window(*controller.last_window(), options, cold_settings);
      std::printf("  same window cold: %s, %d iterations, %.1f s\n", cold.result.status.c_str(),
                  cold.result.iterations, cold.result.seconds);
      EXPECT_LT(r.iterations, cold.result.iterations);
      compared = true;
    }
  }
  EXPECT_GE(accepted, 1);
  EXPECT_TRUE(compared);
}

}  // namespace
}  // namespace mcpc::mpc
