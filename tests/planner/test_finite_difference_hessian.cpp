// The finite-difference Hessian of the Lagrangian (FiniteDifferenceHessian, docs/convergence.md):
// its coloured forward differences against a dense reference made column by column with central
// differences of the same analytic gradient, the structure holding every non-zero of the exact
// Hessian, and the colouring's saving.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <limits>
#include <random>
#include <string>

#include "mcpc/planner/finite_difference_hessian.hpp"
#include "mcpc/planner/motion_problem.hpp"
#include "nlp_test_support.hpp"

namespace mcpc::planner {
namespace {

using test::legs_scenario;

struct Reference {
  Eigen::MatrixXd H;     // the Lagrangian's Hessian, column j from central differences along e_j
  double gradient = 0;   // max |∇L| at z
  double asymmetry = 0;  // max |H − Hᵀ| of the reference
};

Reference central_differences(FiniteDifferenceHessian& fd, const Eigen::VectorXd& z, double sigma,
                              const Eigen::VectorXd& lambda) {
  const Eigen::Index n = z.size();
  Reference out;
  out.H.resize(n, n);
  Eigen::VectorXd g(n), gp(n), gm(n), zp = z, zm = z;
  EXPECT_TRUE(fd.lagrangian_gradient(z.data(), sigma, lambda.data(), g.data()));
  out.gradient = g.cwiseAbs().maxCoeff();
  // Central differences: truncation O(h²) and rounding O(ε/h) balance at h ≈ ε^(1/3).
  const double root3 = std::cbrt(std::numeric_limits<double>::epsilon());
  for (Eigen::Index j = 0; j < n; ++j) {
    const double h = root3 * std::max(1.0, std::abs(z(j)));
    zp(j) = z(j) + h;
    zm(j) = z(j) - h;
    EXPECT_TRUE(fd.lagrangian_gradient(zp.data(), sigma, lambda.data(), gp.data()));
    EXPECT_TRUE(fd.lagrangian_gradient(zm.data(), sigma, lambda.data(), gm.data()));
    out.H.col(j) = (gp - gm) / (zp(j) - zm(j));
    zp(j) = zm(j) = z(j);
  }
  out.asymmetry = (out.H - out.H.transpose()).cwiseAbs().maxCoeff();
  return out;
}

// gauss_newton_cost: the Hessian is σ H_GN + the constraints' part by differences, and so is the
// reference (σ H_GN from MotionProblem::hessian, checked against its residuals elsewhere).
void expect_matches_central_differences(Discretisation discretisation,
                                        bool gauss_newton_cost = false) {
  const Scenario s = legs_scenario(MCPC_CONFIG_DIR, {{0, 1}, {1}});
  ProblemOptions options;
  options.discretisation = discretisation;
  options.threads = 2;
  auto problem = MotionProblem::create(s, options);
  const int n = problem->variable_count(), m = problem->constraint_count();
  const Eigen::VectorXd z = test::perturbed_within_bounds(
      *problem,
      problem->variables(test::standing_guess(s, test::half_sitting_coordinates(s.robot))), 17);
  std::mt19937 random(23);
  std::uniform_real_distribution<double> uniform(-1.0, 1.0);
  Eigen::VectorXd lambda(m);
  for (int i = 0; i < m; ++i) lambda(i) = uniform(random);
  const double sigma = 0.7;

  FiniteDifferenceHessian fd(*problem, gauss_newton_cost);
  std::vector<int> rows(static_cast<std::size_t>(problem->hessian_nonzeros())), cols(rows.size());
  problem->hessian_structure(rows.data(), cols.data());
  Eigen::VectorXd values(rows.size());
  ASSERT_TRUE(fd.evaluate(z.data(), sigma, lambda.data(), values.data()));
  const test::DenseMatrix coloured = test::dense(rows, cols, values, n, n);
  Reference ref = central_differences(fd, z, gauss_newton_cost ? 0.0 : sigma, lambda);
  if (gauss_newton_cost) {
    Eigen::VectorXd gauss_newton(rows.size());
    ASSERT_TRUE(problem->hessian(z.data(), gauss_newton.data()));
    const Eigen::MatrixXd H = test::dense(rows, cols, gauss_newton, n, n).values;
    ref.H += sigma * Eigen::MatrixXd(H.selfadjointView<Eigen::Lower>());
  }

  // Forward differences of an exact gradient with h = √ε max(1, |z_j|): truncation h/2 |∇³L| and
  // rounding about ε |∇L| / h, both √ε times the derivatives' scale; the reference is far more
  // accurate (ε^(2/3)). 1e3 √ε ≈ 1.5e-5 of the scale leaves room for the rounding of gradients
  // summed from hundreds of terms, and is still 70 times below a 0.1 % error of the largest
  // entry.
  const double scale = std::max({1.0, ref.gradient, ref.H.cwiseAbs().maxCoeff()});
  const double tolerance = 1e3 * std::sqrt(std::numeric_limits<double>::epsilon()) * scale;
  ASSERT_LT(tolerance, 1e-3 * ref.H.cwiseAbs().maxCoeff() / 50.0);
  EXPECT_LT(ref.asymmetry, tolerance) << "the reference is not symmetric";
  double worst = 0.0;
  int outside = 0, wrong = 0;
  for (int a = 0; a < n; ++a)
    for (int b = 0; b <= a; ++b) {
      const double exact = 0.5 * (ref.H(a, b) + ref.H(b, a));
      if (!coloured.structural(a, b)) {
        if (std::abs(exact) > tolerance) {
          ++outside;
          if (outside <= 5)
            ADD_FAILURE() << "entry (" << a << ", " << b << ") = " << exact
                          << " is outside the Hessian structure";
        }
        continue;
      }
      const double error = std::abs(coloured.values(a, b) - exact);
      worst = std::max(worst, error);
      if (error > tolerance && ++wrong <= 5)
        ADD_FAILURE() << "entry (" << a << ", " << b << "): coloured " << coloured.values(a, b)
                      << ", central differences " << exact;
    }
  std::printf(
      "%d variables, %d rows, %d Hessian entries; %d colours (%d for %d dense variables); "
      "scale %.3g, worst error %.2e (%.2e relative)\n",
      n, m, problem->hessian_nonzeros(), fd.colours(), fd.dense_colours(), fd.dense_variables(),
      scale, worst, worst / scale);
  EXPECT_EQ(outside, 0) << "non-zeros outside the structure";
  EXPECT_EQ(wrong, 0);
  EXPECT_LE(fd.colours(), n);
}

TEST(FiniteDifferenceHessian, TaylorHessianMatchesCentralDifferencesOfTheLagrangianGradient) {
  expect_matches_central_differences(Discretisation::taylor);
}

TEST(FiniteDifferenceHessian, GridHessianMatchesCentralDifferencesOfTheLagrangianGradient) {
  expect_matches_central_differences(Discretisation::grid);
}

TEST(FiniteDifferenceHessian, GaussNewtonCostPlusTheConstraintsHessianMatchesCentralDifferences) {
  expect_matches_central_differences(Discretisation::taylor, true);
}

// The colouring's point: on the walk (9 phases), far fewer gradient evaluations than variables:
// each phase's duration and shares, adjacent to all of the phase, are coloured apart as dense,
// and the control points of distant intervals share colours. (The weight shift's two phases are
// too short for much saving: 170 colours for 224 variables.)
TEST(FiniteDifferenceHessian, TheWalksHessianNeedsFarFewerGradientsThanVariables) {
  const Scenario s = load_scenario(std::string(MCPC_CONFIG_DIR) + "/scenarios/walk_4_steps.yaml");
  auto problem = MotionProblem::create(s, {});
  const FiniteDifferenceHessian fd(*problem);
  std::printf("walk: %d variables, %d Hessian entries; %d colours (%d for %d dense variables)\n",
              problem->variable_count(), problem->hessian_nonzeros(), fd.colours(),
              fd.dense_colours(), fd.dense_variables());
  EXPECT_LT(fd.colours(), problem->variable_count() / 4);
  EXPECT_GT(fd.dense_variables(), 0);
}

}  // namespace
}  // namespace mcpc::planner
