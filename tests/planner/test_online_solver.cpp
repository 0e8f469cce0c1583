// The preview controller's own interior-point solver (online_solver.hpp, docs/online_solver.md):
// the weight shift's windows solved cold against IPOPT (the margin check and the dense verifier
// pass, the cost within a few per cent), warm from a shifted solution in far fewer Newton steps
// than cold, a deadline stop that returns a flagged iterate, and a failed solve that reports a
// status instead of throwing. No timing is asserted.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>

#include "mcpc/planner/online_solver.hpp"
#include "mcpc/planner/plan_window.hpp"
#include "mcpc/planner/shift.hpp"
#include "mcpc/planner/verify.hpp"
#include "mcpc/planner/window.hpp"
#include "solve_test_support.hpp"

namespace mcpc::planner {
namespace {

using test::shipped_scenario;

// The controller's check (mpc::check_solution) restated in this layer: the margins re-measured
// at z, every row and variable within its new bounds to `tolerance`. Returns the largest excess.
double margin_check(MotionProblem& problem, const Eigen::VectorXd& z) {
  const int n = problem.variable_count(), m = problem.constraint_count();
  Eigen::VectorXd zl(n), zu(n), gl(m), gu(m), g(m);
  static_cast<void>(problem.update_margins(z.data(), false));
  problem.bounds(zl.data(), zu.data(), gl.data(), gu.data());
  if (!problem.constraints(z.data(), g.data())) return 1e300;
  double worst = 0.0;
  for (int i = 0; i < m; ++i) worst = std::max({worst, gl(i) - g(i), g(i) - gu(i)});
  for (int j = 0; j < n; ++j) worst = std::max({worst, zl(j) - z(j), z(j) - zu(j)});
  return worst;
}

// ‖σ∇f + Jᵀλ − z_L + z_U‖∞ over the free variables at a primal-dual point.
double dual_residual(MotionProblem& problem, const WarmStart& w, double sigma) {
  const int n = problem.variable_count(), m = problem.constraint_count();
  Eigen::VectorXd grad(n), zl(n), zu(n), gl(m), gu(m);
  problem.bounds(zl.data(), zu.data(), gl.data(), gu.data());
  EXPECT_TRUE(problem.gradient(w.z.data(), grad.data()));
  std::vector<int> rows(static_cast<std::size_t>(problem.jacobian_nonzeros())), cols(rows.size());
  problem.jacobian_structure(rows.data(), cols.data());
  Eigen::VectorXd values(static_cast<Eigen::Index>(rows.size()));
  EXPECT_TRUE(problem.jacobian(w.z.data(), values.data()));
  Eigen::VectorXd r = sigma * grad - w.z_lower + w.z_upper;
  for (std::size_t k = 0; k < rows.size(); ++k)
    r(cols[k]) += values(static_cast<Eigen::Index>(k)) * w.lambda(rows[k]);
  double worst = 0.0;
  for (int j = 0; j < n; ++j)
    if (zl(j) < zu(j)) worst = std::max(worst, std::abs(r(j)));
  return worst;
}

class OnlineSolverSolves : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    full_ = new Scenario(shipped_scenario("weight_shift"));
    offline_ = new PlanningOutcome(plan_scenario(*full_, ProblemOptions{}, SolveSettings{}));
    ASSERT_TRUE(offline_->result.success) << offline_->result.status;
  }
  static void TearDownTestSuite() {
    delete offline_;
    delete full_;
  }
  static double boundary() { return offline_->plan.phases[0].duration_s; }
  static SolveSettings ipopt_settings() {
    SolveSettings s;
    s.max_iterations = 1000;
    s.hessian = Hessian::gauss_newton;
    return s;
  }
  static OnlineSettings cold_settings() {
    OnlineSettings s;
    s.max_iterations = 400;
    s.acceptable_iterations = 10;
    return s;
  }
  static void print(const char* what, const SolveResult& r, const OnlineReport& report) {
    std::printf(
        "%s: %s, %d Newton steps (%d factorisations, %d backtracks, μ %.1e → %.1e, %d raises, "
        "δ ≤ %.1e), %.3f s (KKT %.3f s, evaluation %.3f s), cost %.5f, error %.2e, returned %s\n",
        what, r.status.c_str(), r.iterations, report.factorisations, report.backtracks,
        report.mu_start, report.mu_final, report.mu_raises, report.regularisation, r.seconds,
        report.kkt_seconds, report.evaluation_seconds, r.cost, report.optimality_error,
        report.returned.c_str());
  }

  static Scenario* full_;
  static PlanningOutcome* offline_;
};
Scenario* OnlineSolverSolves::full_ = nullptr;
PlanningOutcome* OnlineSolverSolves::offline_ = nullptr;

// IPOPT 3.11 hands back the multipliers of the unscaled cost f (not of σ f, σ its
// obj_scaling_factor): the online solver converts them (and its own back), so that a warm start
// from either solver means the same to the other. On the offline plan's solution the dual
// residual ∇f + Jᵀλ − z_L + z_U is far smaller than σ∇f + Jᵀλ − z_L + z_U.
TEST_F(OnlineSolverSolves, IpoptsMultipliersAreThoseOfTheUnscaledCost) {
  const auto whole = MotionProblem::create(*full_, ProblemOptions{});
  static_cast<void>(whole->update_margins(offline_->result.solution.z.data(), false));
  const double unscaled = dual_residual(*whole, offline_->result.solution, 1.0);
  const double scaled = dual_residual(*whole, offline_->result.solution, 0.01);
  std::printf("IPOPT's dual residual with σ = 1: %.3e, with σ = 0.01: %.3e\n", unscaled, scaled);
  EXPECT_LT(3.0 * unscaled, scaled);
}

// Cold, from the window's guess (the executing plan's values, no multipliers): a solution that
// passes the margin check and the dense verifier, at a cost within a few per cent of IPOPT's.
TEST_F(OnlineSolverSolves, AWindowSolvedColdPassesTheChecksAtIpoptsCost) {
  const Window window = make_window(*full_, offline_->plan, *full_, 0.5 * boundary(), nullptr);
  const auto problem = MotionProblem::create(window.scenario, ProblemOptions{});
  PlanningOutcome ipopt = plan_window(window, *problem, ipopt_settings());
  ASSERT_TRUE(ipopt.result.success) << ipopt.result.status;
  std::printf("IPOPT cold: %s, %d iterations, %.3f s, cost %.5f\n", ipopt.result.status.c_str(),
              ipopt.result.iterations, ipopt.result.seconds, ipopt.result.cost);
  if (ipopt.result.status == "Feasible_Cost_Stalled") {
    // Not a solution (optimality not certified; docs/windows.md): IPOPT goes on warm from there.
    SolveSettings s = ipopt_settings();
    s.measure_start_margins = false;
    const WarmStart stalled = ipopt.result.solution;
    ipopt = plan_window(window, *problem, s, &stalled);
    ASSERT_TRUE(ipopt.result.success) << ipopt.result.status;
    std::printf("IPOPT continued warm: %s, %d iterations, cost %.5f\n", ipopt.result.status.c_str(),
                ipopt.result.iterations, ipopt.result.cost);
  }
  const auto own_problem = MotionProblem::create(window.scenario, ProblemOptions{});
  OnlineReport report;
  const PlanningOutcome own =
      solve_online_to_plan(*own_problem, own_problem->variables(window.guess), cold_settings(),
                           nullptr, nullptr, &report);
  print("own cold", own.result, report);
  ASSERT_TRUE(own.result.success) << own.result.status;
  EXPECT_NE(own.result.status, "Iteration_Cap_Feasible");
  EXPECT_LE(margin_check(*own_problem, own.result.solution.z), 1e-6);
  const VerificationReport verification = verify_plan(own.plan, window.scenario, 1000.0);
  EXPECT_TRUE(verification.passed) << format_report(verification, window.scenario);
  EXPECT_NEAR(own.result.cost, ipopt.result.cost, 0.03 * std::abs(ipopt.result.cost));
}

// The receding horizon's step: the window 0.1 s later, warm from the first one's solution shifted
// by the keys, the barrier parameter carried over from the first solve. Far fewer Newton steps
// than the same window cold; the result passes the checks.
TEST_F(OnlineSolverSolves, AShiftedWindowWarmTakesFarFewerNewtonStepsThanCold) {
  const double t = 0.4 * boundary();
  const Window first = make_window(*full_, offline_->plan, *full_, t, nullptr);
  const auto from = MotionProblem::create(first.scenario, ProblemOptions{});
  OnlineMemory memory;
  OnlineReport report;
  const PlanningOutcome executing = solve_online_to_plan(
      *from, from->variables(first.guess), cold_settings(), nullptr, &memory, &report);
  print("first window cold", executing.result, report);
  ASSERT_TRUE(executing.result.success) << executing.result.status;
  const Window next = make_window(*full_, executing.plan, first.scenario, t + 0.1, nullptr);
  const auto to = MotionProblem::create(next.scenario, ProblemOptions{});
  const WarmStart warm = shift(executing.result.solution, *from, *to, to->variables(next.guess));
  OnlineSettings warm_settings;
  warm_settings.measure_start_margins = true;
  const PlanningOutcome warmed =
      solve_online_to_plan(*to, to->variables(next.guess), warm_settings, &warm, &memory, &report);
  print("shifted window warm", warmed.result, report);
  ASSERT_TRUE(warmed.result.success) << warmed.result.status;
  EXPECT_LE(margin_check(*to, warmed.result.solution.z), 1e-6);
  EXPECT_TRUE(verify_plan(warmed.plan, next.scenario, 1000.0).passed);
  const auto cold_problem = MotionProblem::create(next.scenario, ProblemOptions{});
  const PlanningOutcome cold =
      solve_online_to_plan(*cold_problem, cold_problem->variables(next.guess), cold_settings(),
                           nullptr, nullptr, &report);
  print("shifted window cold", cold.result, report);
  ASSERT_TRUE(cold.result.success) << cold.result.status;
  EXPECT_LE(3 * warmed.result.iterations, cold.result.iterations);
}

// A deadline that cannot be met: the solve stops at once, says so, and returns an iterate (the
// best feasible one when there is one) whose feasibility the status states.
TEST_F(OnlineSolverSolves, ADeadlineStopReturnsAFlaggedIterate) {
  const Window window = make_window(*full_, offline_->plan, *full_, 0.5 * boundary(), nullptr);
  const auto problem = MotionProblem::create(window.scenario, ProblemOptions{});
  OnlineSettings s = cold_settings();
  s.deadline_s = 1e-3;
  OnlineReport report;
  const SolveResult r =
      solve_online(*problem, problem->variables(window.guess), s, nullptr, nullptr, &report);
  print("deadline", r, report);
  EXPECT_TRUE(r.deadline);
  EXPECT_TRUE(r.status == "Deadline_Feasible" || r.status == "Deadline_Infeasible") << r.status;
  EXPECT_EQ(r.success, r.status == "Deadline_Feasible");
  EXPECT_TRUE(r.solution.valid());
  EXPECT_LE(r.iterations, 2);
  EXPECT_EQ(r.success, r.worst.empty());
}

// A window made unsolvable (the stance placement 0.4 m from the foot, as the controller's test
// injects): a status, success false, no exception; and the L-BFGS Hessian is refused by name.
TEST_F(OnlineSolverSolves, AnUnsolvableWindowFailsWithAStatusNeverAnException) {
  Window window = make_window(*full_, offline_->plan, *full_, 0.5 * boundary(), nullptr);
  for (Placement& p : window.scenario.placements) p.target(0) += 0.4;
  const auto problem = MotionProblem::create(window.scenario, ProblemOptions{});
  OnlineSettings s;
  s.max_iterations = 15;
  OnlineReport report;
  SolveResult r;
  EXPECT_NO_THROW(
      r = solve_online(*problem, problem->variables(window.guess), s, nullptr, nullptr, &report));
  print("unsolvable", r, report);
  EXPECT_FALSE(r.success);
  EXPECT_FALSE(r.status.empty());
  EXPECT_FALSE(r.worst.empty());
  s.hessian = Hessian::limited_memory;
  EXPECT_THROW(solve_online(*problem, problem->variables(window.guess), s), std::invalid_argument);
}

}  // namespace
}  // namespace mcpc::planner
