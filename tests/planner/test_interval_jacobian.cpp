// The exact Jacobian of the interval control points ρ (torques and contact forces of HRP-2 in
// two-foot contact) with respect to the 4 local control points of every coordinate, the phase
// duration and the force weights β, against finite differences on seeded random intervals; and the
// structural sparsity derived from the kinematic tree.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <limits>
#include <tuple>
#include <vector>

#include "mcpc/planner/interval_dynamics.hpp"
#include "mcpc/planner/interval_jacobian.hpp"
#include "planner_test_support.hpp"

namespace mcpc::planner {
namespace {

IntervalParameters parameters_of(const test::RandomInterval& r) {
  return {r.interval, r.phase_s, r.local, r.beta_start, r.beta_end};
}

// Perturbs parameter `column` of `p` by `delta` (layout of IntervalEvaluator).
template <typename E>
IntervalParameters perturbed(const E& evaluator, IntervalParameters p, int column, double delta) {
  if (column < evaluator.duration_column()) {
    p.local(column / 4, column % 4) += delta;
  } else if (column == evaluator.duration_column()) {
    p.phase_s += delta;
  } else {
    const int s = (column - evaluator.duration_column() - 1) / 2;
    auto& beta = (column - evaluator.duration_column() - 1) % 2 == 0 ? p.beta_start : p.beta_end;
    beta[static_cast<std::size_t>(s)] += delta;
  }
  return p;
}

// K: directions per dual pass; 12 cuts every group of directions into several passes, 36 is the
// production setting (three passes).
template <int N, int K = 12>
void check_jacobian(std::uint64_t seed,
                    TaylorExpansion expansion = TaylorExpansion::interval_start) {
  const test::Hrp2Fixture& hrp2 = test::hrp2();
  IntervalEvaluator<N, K> evaluator(hrp2.robot.model, hrp2.feet, expansion);
  const test::RandomInterval interval = test::random_interval(hrp2, seed, 0.8 + 0.1 * seed);
  const IntervalParameters p = parameters_of(interval);
  Eigen::MatrixXd a, rho, jacobian, a_check, rho_check;
  ASSERT_TRUE(evaluator.evaluate_with_jacobian(p, a, rho, jacobian));
  ASSERT_TRUE(evaluator.evaluate(p, a_check, rho_check));
  // The dual pass's values are the plain Taylor pass's values (same operations on the values).
  EXPECT_LT((a - a_check).cwiseAbs().maxCoeff(), 1e-12 * (1 + a.cwiseAbs().maxCoeff()));

  // Fourth-order central differences, f' ≈ (8(f₊ − f₋) − (f₊₊ − f₋₋)) / 12δ: truncation
  // δ⁴ |f⁽⁵⁾| / 30 and rounding ~ 1.5 e_f / δ, where e_f is the evaluation's rounding level, set by
  // the LDLᵀ of Ω (κ ε ≲ 1e-10 relative, see test_interval_dynamics). With δ = 1e-3 (rad, s, or
  // unit weight): rounding ≲ 1.5e-10 |ρ| / 1e-3 = 1.5e-7 |ρ|; truncation ≲ 1e-12/30 · |f⁽⁵⁾|
  // with |f⁽⁵⁾| ≲ 5!/T⁵ |ρ| ≈ 10³ |ρ| for T ≥ 0.9 s (ρ ∝ T⁻² through ẍ), i.e. ≲ 4e-11 |ρ|.
  // Tolerance: 1e-6 of the output's largest |ρ| plus 1e-6 of the row's largest entry.
  const double delta = 1e-3;
  Eigen::MatrixXd fd(evaluator.row_count(), evaluator.parameter_count());
  for (int column = 0; column < evaluator.parameter_count(); ++column) {
    Eigen::MatrixXd rho_p, rho_m, rho_pp, rho_mm, unused;
    ASSERT_TRUE(evaluator.evaluate(perturbed(evaluator, p, column, delta), unused, rho_p));
    ASSERT_TRUE(evaluator.evaluate(perturbed(evaluator, p, column, -delta), unused, rho_m));
    ASSERT_TRUE(evaluator.evaluate(perturbed(evaluator, p, column, 2 * delta), unused, rho_pp));
    ASSERT_TRUE(evaluator.evaluate(perturbed(evaluator, p, column, -2 * delta), unused, rho_mm));
    const Eigen::MatrixXd d = (8.0 * (rho_p - rho_m) - (rho_pp - rho_mm)) / (12.0 * delta);
    for (int o = 0; o < evaluator.output_count(); ++o)
      for (int m = 0; m <= N; ++m) fd(o * (N + 1) + m, column) = d(o, m);
  }
  int checked = 0, structural_zeros = 0;
  double worst = 0.0;  // largest |error| / tolerance, reported
  for (int o = 0; o < evaluator.output_count(); ++o) {
    const double output_scale = rho.row(o).cwiseAbs().maxCoeff();
    for (int m = 0; m <= N; ++m) {
      const int row = o * (N + 1) + m;
      const double row_scale = jacobian.row(row).cwiseAbs().maxCoeff();
      const double tol = 1e-6 * (1.0 + output_scale) + 1e-6 * row_scale;
      for (int column = 0; column < evaluator.parameter_count(); ++column) {
        ++checked;
        if (!evaluator.dependence()(o, column)) {
          ++structural_zeros;
          EXPECT_EQ(jacobian(row, column), 0.0)
              << "structural zero, output " << o << " column " << column;
        }
        worst = std::fmax(worst, std::fabs(jacobian(row, column) - fd(row, column)) / tol);
        ASSERT_NEAR(jacobian(row, column), fd(row, column), tol)
            << "seed " << seed << " order " << N << " output " << o << " rho " << m << " column "
            << column << " (duration column " << evaluator.duration_column() << ")";
      }
    }
  }
  EXPECT_GT(structural_zeros, 0);
  // The tolerance is tight enough to see a wrong derivative: a 0.1 % error in the largest entry of
  // each row block of an output is outside it.
  for (int o = 0; o < evaluator.output_count(); ++o) {
    const double output_scale = rho.row(o).cwiseAbs().maxCoeff();
    Eigen::Index row_in_block = 0, column = 0;
    jacobian.middleRows(o * (N + 1), N + 1).cwiseAbs().maxCoeff(&row_in_block, &column);
    const int row = o * (N + 1) + static_cast<int>(row_in_block);
    const double row_scale = jacobian.row(row).cwiseAbs().maxCoeff();
    const double tol = 1e-6 * (1.0 + output_scale) + 1e-6 * row_scale;
    const double wrong = jacobian(row, column) * 1.001;
    EXPECT_GT(std::fabs(wrong - fd(row, column)), tol) << "output " << o;
  }
  std::printf("order %d seed %llu: %d entries, %d structural zeros, worst |error|/tolerance %.3g\n",
              N, static_cast<unsigned long long>(seed), checked, structural_zeros, worst);
  EXPECT_EQ(checked, evaluator.row_count() * evaluator.parameter_count());
}

TEST(IntervalJacobian, Order5MatchesFiniteDifferences) {
  for (std::uint64_t seed = 1; seed <= 3; ++seed) check_jacobian<5>(seed);
}

TEST(IntervalJacobian, Orders3And7MatchFiniteDifferences) {
  check_jacobian<3>(4);
  check_jacobian<7>(5);
}

TEST(IntervalJacobian, MidpointExpansionMatchesFiniteDifferences) {
  check_jacobian<5>(6, TaylorExpansion::interval_midpoint);
}

TEST(IntervalJacobian, ProductionChunkingMatchesFiniteDifferences) {
  check_jacobian<5, 36>(7, TaylorExpansion::interval_midpoint);
}

TEST(IntervalJacobian, EndExpansionMatchesFiniteDifferences) {
  check_jacobian<3>(11, TaylorExpansion::interval_end);
}

// The series is exact at its expansion point: the first control point of an interval expanded at
// its start and the last of one expanded at its end are the plain double model's values there
// (the grid discretisation's knots).
TEST(IntervalJacobian, ExpansionPointValuesAreThePlainDoubleModel) {
  const test::Hrp2Fixture& hrp2 = test::hrp2();
  IntervalDynamicsTpl<double> plain(hrp2.robot.model, hrp2.feet);
  const int nc = plain.coordinate_count();
  for (std::uint64_t seed = 12; seed <= 14; ++seed) {
    const test::RandomInterval interval = test::random_interval(hrp2, seed, 1.0);
    for (const auto& [expansion, s, column] : {std::tuple{TaylorExpansion::interval_start, 0.0, 0},
                                               std::tuple{TaylorExpansion::interval_end, 1.0, 3}}) {
      IntervalEvaluator<3> evaluator(hrp2.robot.model, hrp2.feet, expansion);
      Eigen::MatrixXd a, rho;
      ASSERT_TRUE(evaluator.evaluate(parameters_of(interval), a, rho));
      Eigen::VectorXd x(nc), dx(nc), ddx(nc);
      interval.sample(s, x, dx, ddx);
      std::vector<double> beta;
      for (const auto& b : interval.beta) beta.push_back(b[0] + s * b[1]);
      ASSERT_TRUE(plain.evaluate(x, dx, ddx, beta));
      ASSERT_EQ(plain.output_count(), evaluator.output_count());
      double scale = 1.0;
      for (int o = 0; o < plain.output_count(); ++o)
        scale = std::fmax(scale, std::fabs(plain.output(o)));
      for (int o = 0; o < plain.output_count(); ++o)
        EXPECT_NEAR(rho(o, column), plain.output(o), 1e-10 * scale)
            << "seed " << seed << " s " << s << " output " << o;
    }
  }
}

// The closed-form path (model::rnea_derivatives, duals only for the contact part) against the
// forward-mode reference through the whole model: the same derivatives computed along different
// roundings, so they agree to rounding (≈ 1e-15 relative per operation, amplified by the LDLᵀ of Ω
// with κ ≲ 1e6 as in test_interval_dynamics): 1e-9 of the output's largest |ρ| plus 1e-9 of the
// row's largest entry, a thousand times below the finite-difference tolerance.
template <int N, int K>
void check_against_forward_mode(std::uint64_t seed, TaylorExpansion expansion) {
  const test::Hrp2Fixture& hrp2 = test::hrp2();
  IntervalEvaluator<N, K> evaluator(hrp2.robot.model, hrp2.feet, expansion);
  const test::RandomInterval interval = test::random_interval(hrp2, seed, 0.8 + 0.1 * seed);
  const IntervalParameters p = parameters_of(interval);
  Eigen::MatrixXd a, rho, jacobian, a_ref, rho_ref, jacobian_ref;
  ASSERT_TRUE(evaluator.evaluate_with_jacobian(p, a, rho, jacobian));
  ASSERT_TRUE(evaluator.evaluate_with_jacobian_forward_mode(p, a_ref, rho_ref, jacobian_ref));
  EXPECT_LT((a - a_ref).cwiseAbs().maxCoeff(), 1e-12 * (1 + a.cwiseAbs().maxCoeff()));
  double worst = 0.0;
  for (int o = 0; o < evaluator.output_count(); ++o) {
    const double output_scale = rho.row(o).cwiseAbs().maxCoeff();
    for (int m = 0; m <= N; ++m) {
      const int row = o * (N + 1) + m;
      const double row_scale = jacobian_ref.row(row).cwiseAbs().maxCoeff();
      const double tol = 1e-9 * (1.0 + output_scale) + 1e-9 * row_scale;
      for (int column = 0; column < evaluator.parameter_count(); ++column) {
        worst =
            std::fmax(worst, std::fabs(jacobian(row, column) - jacobian_ref(row, column)) / tol);
        ASSERT_NEAR(jacobian(row, column), jacobian_ref(row, column), tol)
            << "seed " << seed << " output " << o << " rho " << m << " column " << column;
      }
    }
  }
  std::printf(
      "order %d seed %llu: closed form vs forward mode, worst |difference|/tolerance %.3g\n", N,
      static_cast<unsigned long long>(seed), worst);
}

TEST(IntervalJacobian, ClosedFormMatchesForwardMode) {
  check_against_forward_mode<5, 36>(8, TaylorExpansion::interval_midpoint);
  check_against_forward_mode<5, 12>(9, TaylorExpansion::interval_start);
  check_against_forward_mode<3, 36>(10, TaylorExpansion::interval_midpoint);
}

TEST(IntervalJacobian, SparsityFollowsTheKinematicTree) {
  const test::Hrp2Fixture& hrp2 = test::hrp2();
  const IntervalEvaluator<5, 12> evaluator(hrp2.robot.model, hrp2.feet);
  const model::Model& model = hrp2.robot.model;
  const int head = model.joint_index("HEAD_JOINT1");
  const int rarm = model.joint_index("RARM_JOINT3");
  const int rleg = model.joint_index("RLEG_JOINT3");
  const int larm = model.joint_index("LARM_JOINT0");
  ASSERT_GE(head, 0);
  ASSERT_GE(rarm, 0);
  auto column = [&](int joint) {
    return IntervalEvaluator<5, 12>::control_point_column(kBaseCoordinates + joint, 0);
  };
  // An arm torque does not depend on the other arm or the legs, nor on β; a foot is below a leg
  // joint, so leg torques depend on everything through the contact forces.
  EXPECT_FALSE(evaluator.dependence()(rarm, column(larm)));
  EXPECT_FALSE(evaluator.dependence()(rarm, column(rleg)));
  EXPECT_FALSE(evaluator.dependence()(rarm, evaluator.beta_start_column(0)));
  EXPECT_TRUE(evaluator.dependence()(rarm, column(model.joint_index("RARM_JOINT0"))));
  EXPECT_TRUE(evaluator.dependence()(rarm, column(model.joint_index("CHEST_JOINT1"))));
  EXPECT_FALSE(evaluator.dependence()(head, column(rarm)));
  EXPECT_TRUE(evaluator.dependence()(rleg, column(larm)));
  EXPECT_TRUE(evaluator.dependence()(rleg, evaluator.beta_end_column(1)));
  const int force = model.joint_count();  // first contact-force output
  EXPECT_TRUE(evaluator.dependence().row(force).all());
}

}  // namespace
}  // namespace mcpc::planner
