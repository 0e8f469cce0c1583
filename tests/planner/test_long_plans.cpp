// The long plans: the walk and the kick, planned cold and verified. Minutes each on a 2-core
// machine (docs/planner.md), beyond the suite's budget: they run with MCPC_LONG_TESTS=1
// (`MCPC_LONG_TESTS=1 scripts/test -R Long`) and are skipped otherwise; their own test binary
// carries a 2-hour timeout.
#include <gtest/gtest.h>

#include <algorithm>
#include <cstdio>
#include <cstdlib>
#include <optional>
#include <string>

#include <cstdio>
#include <vector>

#include "mcpc/planner/plan_window.hpp"
#include "mcpc/planner/sampler.hpp"
#include "mcpc/planner/shift.hpp"
#include "mcpc/planner/state.hpp"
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
  expect_a_motion_a_person_accepts(o, s);
}

TEST(PlanScenarioLong, WalkFourStepsSolvesAndVerifies) {
  plan_long_scenario("walk_4_steps");
}

TEST(PlanScenarioLong, KickHandOnTableSolvesAndVerifies) {
  plan_long_scenario("kick_hand_on_table");
}

// The walk with the summation order of its cost and rows reversed (the test hook of
// PlanScenario.TheWeightShiftSolvesToTheSameCostInEitherSummationOrder), each with the scenario's
// Hessian and with Gauss–Newton: what the result owes to rounding (issue 23 asks for the figure;
// printed, and both orders must end with a plan whose rows hold).
TEST(PlanScenarioLong, TheWalkInEitherSummationOrder) {
  if (!long_tests()) GTEST_SKIP() << "set MCPC_LONG_TESTS=1";
  const Scenario s = test::shipped_scenario("walk_4_steps");
  for (const bool gauss_newton : {false, true}) {
    SolveSettings settings;
    if (gauss_newton) settings.hessian = Hessian::gauss_newton;
    ProblemOptions forward, reversed;
    reversed.reverse_summation = true;
    const PlanningOutcome a = plan_scenario(s, forward, settings);
    const PlanningOutcome b = plan_scenario(s, reversed, settings);
    std::printf(
        "walk (%s): %s %d iterations, cost %.4f (eq. 6.1 %.4f); reversed: %s %d "
        "iterations, cost %.4f (eq. 6.1 %.4f): %+.2f %%\n",
        gauss_newton ? "gauss-newton" : "its own Hessian", a.result.status.c_str(),
        a.result.iterations, a.result.cost, a.cost.paper(), b.result.status.c_str(),
        b.result.iterations, b.result.cost, b.cost.paper(),
        100.0 * (b.result.cost - a.result.cost) / a.result.cost);
    EXPECT_TRUE(a.result.success) << a.result.status;
    EXPECT_TRUE(b.result.success) << b.result.status;
  }
}

// The walk's windows (docs/windows.md) at three instants — the middle of its second single support
// (phase 3), 50 ms before that support's touchdown (less than 60 ms left: the window starts at the
// boundary), the middle of the double support after it — planned cold and verified from the plan's
// state; in the single support also from a state with the swing leg 0.2 rad/s faster (consistent
// with the stance foot). Each window's solution is then shifted onto the window 0.1 s later and
// re-solved warm. Prints the figures the controller's budget is set from.
TEST(PlanScenarioLong, WalkWindowsPlanAndVerifyColdAndShiftedWarm) {
  const char* enabled = std::getenv("MCPC_LONG_TESTS");
  if (!enabled || std::string(enabled) != "1") GTEST_SKIP() << "set MCPC_LONG_TESTS=1 to run";
  const Scenario full = test::shipped_scenario("walk_4_steps");
  // L-BFGS, as docs/windows.md measured these windows: with the walk's Gauss–Newton Hessian the
  // window from the faster swing leg does not converge in 3,000 iterations (docs/convergence.md).
  SolveSettings settings;
  settings.hessian = Hessian::limited_memory;
  const PlanningOutcome offline = plan_scenario(full, ProblemOptions{}, settings);
  ASSERT_TRUE(offline.result.success) << offline.result.status;
  std::vector<double> starts = {0.0};
  for (const PlanPhase& phase : offline.plan.phases)
    starts.push_back(starts.back() + phase.duration_s);
  const double t_single = starts[3] + 0.5 * offline.plan.phases[3].duration_s;
  const double t_touchdown = starts[4] - 0.05;
  const double t_double = starts[4] + 0.5 * offline.plan.phases[4].duration_s;
  const auto solve_and_verify = [&](const Window& window, const WarmStart* warm,
                                    const char* label) {
    PlanningOutcome outcome = plan_window(window, ProblemOptions{}, settings, warm);
    const VerificationReport report = verify_plan(outcome.plan, window.scenario, 1000.0);
    std::printf(
        "walk window %s at %.3f s (phases %d..%d): %d variables, %d rows; %s in %d "
        "iterations, %.1f s; verification %s\n",
        label, window.start_time_s, window.first_phase, window.first_phase + window.phase_count - 1,
        outcome.variables, outcome.constraints, outcome.result.status.c_str(),
        outcome.result.iterations, outcome.result.seconds, report.passed ? "PASS" : "FAIL");
    EXPECT_TRUE(outcome.result.success) << label << ": " << outcome.result.status;
    EXPECT_TRUE(report.passed) << label << "\n" << format_report(report, window.scenario);
    return outcome;
  };
  PlanSampler sampler(offline.plan, full);
  const std::vector<std::string> joints = full.robot.model.joint_names();
  std::optional<PlanningOutcome> single_cold;
  for (const double t : {t_single, t_touchdown, t_double}) {
    const Window window = make_window(full, offline.plan, full, t, nullptr);
    const PlanningOutcome cold = solve_and_verify(window, nullptr, "cold");
    if (t == t_single) single_cold = cold;
    if (t == t_touchdown) {
      EXPECT_TRUE(window.at_boundary);
    }
    if (!cold.result.success) continue;
    const Window next =
        make_window(full, cold.plan, window.scenario, window.start_time_s + 0.1, nullptr);
    const auto from = MotionProblem::create(window.scenario, ProblemOptions{});
    const auto to = MotionProblem::create(next.scenario, ProblemOptions{});
    ShiftReport report;
    const WarmStart warm =
        shift(cold.result.solution, *from, *to, to->variables(next.guess), &report);
    std::printf("  shift: %d of %d variables, %d of %d rows mapped\n", report.variables_mapped,
                report.variables, report.rows_mapped, report.rows);
    solve_and_verify(next, &warm, "shifted 0.1 s, warm");
  }
  // The swing leg (of the contact body in the air in phase 3) 0.2 rad/s faster at t_single, each
  // joint away from its nearer position limit: consistent with the stance foot.
  const Phase& support = full.phases[3];
  std::string swing_prefix;
  for (const ContactBody& body : full.contacts) {
    bool stance = false;
    for (const int p : support.placements)
      stance =
          stance ||
          full.contacts[static_cast<std::size_t>(full.placements[static_cast<std::size_t>(p)].body)]
                  .name == body.name;
    if (!stance && body.name.find("foot") != std::string::npos)
      swing_prefix = body.name.rfind("right", 0) == 0 ? "RLEG" : "LLEG";
  }
  ASSERT_FALSE(swing_prefix.empty());
  State state = state_from_sample(sampler.sample(t_single));
  const model::Model& model = full.robot.model;
  for (std::size_t j = 0; j < joints.size(); ++j)
    if (joints[j].rfind(swing_prefix, 0) == 0) {
      const auto e = static_cast<Eigen::Index>(j);
      const model::JointLimits& lim = model.limits[j];
      state.v(e) += state.q(e) - lim.position_min < lim.position_max - state.q(e) ? 0.2 : -0.2;
    }
  // Room to step (the controller's push recovery): the same window with the footsteps it makes
  // free within ±0.1 m in x and y, warm from the window's solution without the region.
  if (single_cold && single_cold->result.success) {
    WindowOptions options;
    options.footstep_region_m = 0.1;
    const Window free_steps = make_window(full, offline.plan, full, t_single, nullptr, options);
    const Window fixed_steps = make_window(full, offline.plan, full, t_single, nullptr);
    const auto from = MotionProblem::create(fixed_steps.scenario, ProblemOptions{});
    const auto to = MotionProblem::create(free_steps.scenario, ProblemOptions{});
    ShiftReport report;
    const WarmStart warm =
        shift(single_cold->result.solution, *from, *to, to->variables(free_steps.guess), &report);
    EXPECT_GT(to->variable_count(), from->variable_count());
    EXPECT_EQ(report.variables - report.variables_mapped,
              to->variable_count() - from->variable_count());
    solve_and_verify(free_steps, &warm, "footsteps free within 0.1 m, warm");
  }
  const Window perturbed = make_window(full, offline.plan, full, t_single, &state);
  EXPECT_TRUE(perturbed.state_given);
  solve_and_verify(perturbed, nullptr,
                   (std::string("cold, ") + swing_prefix + " +0.2 rad/s").c_str());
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
