// The NLP: its Jacobian and gradient against finite differences (with the structure containing
// every non-zero), and small problems that IPOPT solves.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <random>
#include <set>

#include "mcpc/planner/ipopt_solver.hpp"
#include "mcpc/planner/motion_problem.hpp"
#include "nlp_test_support.hpp"

namespace mcpc::planner {
namespace {

using test::legs_scenario;

Eigen::VectorXd perturbed_start(const MotionProblem& problem, const Scenario& s, unsigned seed) {
  Eigen::VectorXd z =
      problem.variables(test::standing_guess(s, test::half_sitting_coordinates(s.robot)));
  Eigen::VectorXd lower(z.size()), upper(z.size()), gl(problem.constraint_count()),
      gu(problem.constraint_count());
  problem.bounds(lower.data(), upper.data(), gl.data(), gu.data());
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  for (int i = 0; i < z.size(); ++i) {
    if (lower(i) == upper(i)) continue;
    const double range = std::min(upper(i) - lower(i), 1.0);
    z(i) = std::clamp(z(i) + 0.01 * range * u(rng), lower(i), upper(i));
  }
  return z;
}

void expect_jacobian_matches_differences(const Discretisation discretisation) {
  const Scenario s = legs_scenario(MCPC_CONFIG_DIR, {{0, 1}, {1}});
  ProblemOptions options;
  options.discretisation = discretisation;
  options.threads = 2;
  auto problem = MotionProblem::create(s, options);
  const int n = problem->variable_count(), m = problem->constraint_count();
  const Eigen::VectorXd z = perturbed_start(*problem, s, 7);
  std::vector<int> rows(static_cast<std::size_t>(problem->jacobian_nonzeros())), cols(rows.size());
  problem->jacobian_structure(rows.data(), cols.data());
  Eigen::VectorXd values(rows.size());
  ASSERT_TRUE(problem->jacobian(z.data(), values.data()));
  Eigen::MatrixXd J = Eigen::MatrixXd::Zero(m, n);
  Eigen::Matrix<bool, Eigen::Dynamic, Eigen::Dynamic> structural =
      Eigen::Matrix<bool, Eigen::Dynamic, Eigen::Dynamic>::Constant(m, n, false);
  for (std::size_t e = 0; e < rows.size(); ++e) {
    J(rows[e], cols[e]) += values(static_cast<Eigen::Index>(e));
    structural(rows[e], cols[e]) = true;
  }
  // Central differences: truncation O(h²) and rounding O(ε/h) balance at h ≈ ε^(1/3) ≈ 6e-6;
  // the error is then about ε^(2/3) ≈ 4e-11 relative to the second derivatives' scale, so 1e-5
  // of a row's largest entry (rows are scaled to O(1)) leaves a wide berth and still catches a
  // wrong entry.
  const double h = 6e-6;
  Eigen::VectorXd gp(m), gm(m), zp = z, zm = z;
  double worst = 0.0;
  int wrong_structure = 0;
  Eigen::VectorXd row_scale = J.cwiseAbs().rowwise().maxCoeff().cwiseMax(1.0);
  for (int j = 0; j < n; ++j) {
    zp(j) = z(j) + h;
    zm(j) = z(j) - h;
    ASSERT_TRUE(problem->constraints(zp.data(), gp.data()));
    ASSERT_TRUE(problem->constraints(zm.data(), gm.data()));
    zp(j) = zm(j) = z(j);
    const Eigen::VectorXd fd = (gp - gm) / (2 * h);
    for (int r = 0; r < m; ++r) {
      const double error = std::abs(fd(r) - J(r, j)) / row_scale(r);
      if (error > worst) worst = error;
      if (!structural(r, j) && std::abs(fd(r)) > 1e-6 * row_scale(r)) ++wrong_structure;
      if (error > 1e-5)
        ADD_FAILURE() << "row " << r << " (" << problem->describe(r).family << ", "
                      << problem->describe(r).what << ", phase " << problem->describe(r).phase
                      << ") column " << j << ": analytic " << J(r, j) << ", differences " << fd(r);
      if (::testing::Test::HasFailure() && error > 1e-5) return;
    }
  }
  std::printf("%d variables, %d rows, %d non-zeros; worst relative Jacobian error %.2e\n", n, m,
              problem->jacobian_nonzeros(), worst);
  EXPECT_EQ(wrong_structure, 0) << "non-zeros outside the structure";
}

TEST(MotionProblem, TaylorJacobianMatchesFiniteDifferences) {
  expect_jacobian_matches_differences(Discretisation::taylor);
}

TEST(MotionProblem, GridJacobianMatchesFiniteDifferences) {
  expect_jacobian_matches_differences(Discretisation::grid);
}

TEST(MotionProblem, GradientMatchesFiniteDifferences) {
  const Scenario s = legs_scenario(MCPC_CONFIG_DIR, {{0, 1}, {1}});
  auto problem = MotionProblem::create(s, {});
  const int n = problem->variable_count();
  const Eigen::VectorXd z = perturbed_start(*problem, s, 11);
  Eigen::VectorXd grad(n);
  ASSERT_TRUE(problem->gradient(z.data(), grad.data()));
  const double h = 6e-6;
  Eigen::VectorXd zp = z, zm = z;
  const double scale = std::max(1.0, grad.cwiseAbs().maxCoeff());
  for (int j = 0; j < n; ++j) {
    double fp = 0, fm = 0;
    zp(j) = z(j) + h;
    zm(j) = z(j) - h;
    ASSERT_TRUE(problem->objective(zp.data(), fp));
    ASSERT_TRUE(problem->objective(zm.data(), fm));
    zp(j) = zm(j) = z(j);
    EXPECT_NEAR((fp - fm) / (2 * h), grad(j), 1e-5 * scale) << "variable " << j;
  }
}

TEST(MotionProblem, StandingStillSolves) {
  const Scenario s = legs_scenario(MCPC_CONFIG_DIR, {{0, 1}});
  auto problem = MotionProblem::create(s, {});
  const Eigen::VectorXd z0 =
      problem->variables(test::standing_guess(s, test::half_sitting_coordinates(s.robot)));
  SolveSettings settings;
  const SolveResult result = solve(*problem, z0, settings);
  std::printf("%s in %d iterations, %.2f s, cost %.3f\n", result.status.c_str(), result.iterations,
              result.seconds, result.cost);
  EXPECT_TRUE(result.success) << result.status;
}

TEST(MotionProblem, WeightShiftToOneFootSolves) {
  const Scenario s = legs_scenario(MCPC_CONFIG_DIR, {{0, 1}, {1}});
  auto problem = MotionProblem::create(s, {});
  const Eigen::VectorXd z0 =
      problem->variables(test::standing_guess(s, test::half_sitting_coordinates(s.robot)));
  SolveSettings settings;
  settings.progress = [](const SolveProgress& p) {
    if (p.iteration % 20 == 0)
      std::printf("round %d iteration %d cost %.4g violation %.3g %.1f s\n", p.round, p.iteration,
                  p.cost, p.violation, p.elapsed_s);
  };
  const SolveResult result = solve(*problem, z0, settings);
  std::printf(
      "%s in %d iterations (%d rounds), %.2f s (intervals %.2f s, rest %.2f s), cost %.3f\n",
      result.status.c_str(), result.iterations, result.rounds, result.seconds,
      result.times.intervals, result.times.rest, result.cost);
  for (const Violation& v : result.worst)
    std::printf("  %s phase %d interval %d %s: %.3g\n", v.info.family.c_str(), v.info.phase,
                v.info.interval, v.info.what.c_str(), v.amount);
  EXPECT_TRUE(result.success) << result.status;
}

}  // namespace
}  // namespace mcpc::planner
