// mcpc's KKT solver (condensed_kkt.hpp) in IPOPT where its systems are hardest: against MUMPS
// late in a solve, where IPOPT's barrier parameter is small and its KKT systems are at their
// worst conditioned (the slacks of the active rows near zero, their barrier terms Σs = λ/s near
// 1/μ; the first iterations of a cold solve are compared in test_motion_problem.cpp), and when
// IPOPT asks it for a more accurate factorisation (ma57_entry_points.hpp).
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <map>
#include <string>
#include <vector>

#include "mcpc/planner/ipopt_solver.hpp"
#include "mcpc/planner/motion_problem.hpp"
#include "solve_test_support.hpp"

namespace mcpc::planner {
namespace {

using test::shipped_scenario;

struct LateRun {
  SolveResult result;
  std::vector<double> costs, violations;  // per IPOPT iteration
};

// The weight shift solved cold to its end (the stall stop: IPOPT's μ is then 1.6e-4), then IPOPT
// restarted from that primal-dual point with μ = 1e-7 (mu_init; the monotone strategy never
// raises it) for `iterations` iterations with the given KKT solver.
LateRun late_iterations(const Scenario& s, const WarmStart& from, LinearSolver solver,
                        int iterations) {
  std::unique_ptr<MotionProblem> problem = MotionProblem::create(s, ProblemOptions{});
  SolveSettings settings;
  settings.max_iterations = iterations;
  settings.max_margin_rounds = 1;
  settings.stall_iterations = 0;
  settings.tolerance = 1e-12;  // no stop before `iterations`
  settings.acceptable_iterations = iterations + 1;
  settings.linear_solver = solver;
  settings.options.emplace_back("mu_init", 1e-7);
  LateRun run;
  settings.progress = [&run](const SolveProgress& p) {
    run.costs.push_back(p.cost);
    run.violations.push_back(p.violation);
  };
  run.result = solve_to_plan(*problem, s, from.z, settings, &from).result;
  return run;
}

// The same steps: per iteration the same cost and infeasibility, and the same point after 15
// iterations, up to what IPOPT itself accepts of a linear solve. It takes a step once its
// refinement leaves a residual ratio within residual_ratio_max (1e-10), so two solvers' steps
// may differ by about that much relative to the step at each iteration; over 15 iterations that
// adds to 1.5e-9, and 1e-8 leaves room for the iteration's own amplification (measured: 8e-13
// for the worst cost, 3e-12 for the point). "Solves" in the name: the sanitizer stage
// (scripts/test) leaves it out with the other long IPOPT solves.
TEST(PlanScenario, AfterTheWeightShiftSolvesItsLateIterationsTakeTheStepsOfMumps) {
  const Scenario s = shipped_scenario("weight_shift");
  SolveSettings cold;
  cold.max_margin_rounds = 1;
  const PlanningOutcome start = plan_scenario(s, ProblemOptions{}, cold);
  ASSERT_TRUE(start.result.success) << start.result.status;
  const int iterations = 15;
  const LateRun condensed =
      late_iterations(s, start.result.solution, LinearSolver::condensed, iterations);
  const LateRun mumps = late_iterations(s, start.result.solution, LinearSolver::mumps, iterations);
  ASSERT_EQ(condensed.result.iterations, iterations) << condensed.result.status;
  ASSERT_EQ(mumps.result.iterations, iterations) << mumps.result.status;
  ASSERT_EQ(condensed.costs.size(), mumps.costs.size());
  ASSERT_EQ(condensed.costs.size(), static_cast<std::size_t>(iterations + 1));  // with iterate 0
  const double tolerance = 1e-8;
  double worst = 0.0;
  for (std::size_t i = 0; i < mumps.costs.size(); ++i) {
    SCOPED_TRACE(i);
    EXPECT_NEAR(condensed.costs[i], mumps.costs[i], tolerance * std::abs(mumps.costs[i]));
    EXPECT_NEAR(condensed.violations[i], mumps.violations[i],
                tolerance * std::abs(mumps.violations[i]) + 1e-15);
    worst =
        std::max(worst, std::abs(condensed.costs[i] - mumps.costs[i]) / std::abs(mumps.costs[i]));
  }
  // The steps moved the point: the comparison is of real steps, not of a point at rest.
  EXPECT_LT(mumps.costs.back(), 0.99 * mumps.costs.front());
  const Eigen::VectorXd& a = condensed.result.solution.z;
  const Eigen::VectorXd& b = mumps.result.solution.z;
  EXPECT_LT((a - b).norm(), tolerance * b.norm());
  std::printf(
      "weight shift, %d iterations at mu <= 1e-7 after %d cold ones: cost %.6f -> %.6f; "
      "condensed vs MUMPS: worst cost %.2g, point %.2g (relative)\n",
      iterations, start.result.iterations, mumps.costs.front(), mumps.costs.back(), worst,
      (a - b).norm() / b.norm());
}

// IPOPT's request for a more accurate factorisation reaches the entry points as a raised CNTL(1):
// with residual_ratio_max at 1e-20, IPOPT's refinement of every step falls short and it asks at
// once. The solver says it refines from then on, and the stand is planned as without the
// request (its solves were accurate already; refining them changes the cost by rounding only).
TEST(PlanScenario, IpoptsRequestForAMoreAccurateFactorisationReachesTheCondensedSolver) {
  const Scenario s = shipped_scenario("stand_both_feet");
  SolveSettings settings;
  const PlanningOutcome plain = plan_scenario(s, ProblemOptions{}, settings);
  settings.options.emplace_back("residual_ratio_max", 1e-20);
  ::testing::internal::CaptureStderr();
  const PlanningOutcome asked = plan_scenario(s, ProblemOptions{}, settings);
  const std::string err = ::testing::internal::GetCapturedStderr();
  EXPECT_NE(err.find("IPOPT asked for a more accurate factorisation (pivot tolerance 1e-06)"),
            std::string::npos)
      << err;
  EXPECT_EQ(plain.result.status, "Solve_Succeeded");
  EXPECT_EQ(asked.result.status, plain.result.status);
  EXPECT_NEAR(asked.result.cost, plain.result.cost, 1e-6 * std::abs(plain.result.cost));
}

}  // namespace
}  // namespace mcpc::planner
