// Truncation-error study (docs/taylor.md): on realistic HRP-2 intervals (smooth random motions
// around half-sitting, both feet in contact), the largest gap between the order-N Taylor
// polynomial and the true double-precision model over the interval (1000 samples), as a function
// of the order N and of the interval length h; and whether the a-posteriori margin of
// IntervalEvaluator::truncation_margin covers that gap. Prints the table.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <vector>

#include "mcpc/planner/interval_jacobian.hpp"
#include "planner_test_support.hpp"

namespace mcpc::planner {
namespace {

constexpr int kSamples = 1000;
constexpr int kIntervals = 8;
const std::vector<double> kPhases = {0.6, 1.2, 2.4, 4.8};  // h = T/6 = 0.1 .. 0.8 s

// True outputs on kSamples+1 points of s in [0, 1], for one interval.
struct DenseTruth {
  test::RandomInterval interval;
  Eigen::MatrixXd outputs;  // samples × outputs
};

// Consecutive control points differ by ≤ v·h with v = 0.5 rad/s (joints; the base a tenth in m/s
// and a third in rad/s), so the joint speeds are ≲ 0.5 rad/s whatever h, as in a deliberate
// multi-contact transition, and a longer interval means a larger change of posture in it.
// `contact_consistent`: base and legs still, feet fixed (what the planner's contact equalities
// enforce); otherwise every coordinate moves and the feet slide and tilt (a stress case the
// contacts forbid).
DenseTruth dense_truth(const test::Hrp2Fixture& hrp2, std::uint64_t seed, double phase_s,
                       bool contact_consistent) {
  DenseTruth d{test::random_interval(hrp2, seed, phase_s, 0.5 * phase_s / kIntervalsPerPhase, true,
                                     contact_consistent),
               {}};
  IntervalDynamicsTpl<double> model(hrp2.robot.model, hrp2.feet);
  const int nc = model.coordinate_count();
  Eigen::VectorXd x(nc), dx(nc), ddx(nc);
  d.outputs.resize(kSamples + 1, model.output_count());
  for (int i = 0; i <= kSamples; ++i) {
    const double s = static_cast<double>(i) / kSamples;
    d.interval.sample(s, x, dx, ddx);
    std::vector<double> beta;
    for (const auto& b : d.interval.beta) beta.push_back(b(s));
    EXPECT_TRUE(model.evaluate(x, dx, ddx, beta));
    for (int o = 0; o < model.output_count(); ++o) d.outputs(i, o) = model.output(o);
  }
  return d;
}

struct Cell {
  double torque_gap = 0.0;      // N·m, max over intervals, samples, joints
  double force_gap = 0.0;       // N
  double worst_coverage = 0.0;  // max over outputs of gap / margin (≤ 1: covered)
};

template <int N>
Cell study(const test::Hrp2Fixture& hrp2, const std::vector<DenseTruth>& truths,
           TaylorExpansion expansion) {
  IntervalEvaluator<N, 12> evaluator(hrp2.robot.model, hrp2.feet, expansion);
  const int joints = hrp2.robot.model.joint_count();
  Cell cell;
  for (const DenseTruth& d : truths) {
    const auto& r = d.interval;
    const IntervalParameters p{r.interval, r.phase_s, r.local, r.beta_start, r.beta_end};
    Eigen::MatrixXd a, rho;
    Eigen::VectorXd margin;
    EXPECT_TRUE(evaluator.evaluate(p, a, rho));
    EXPECT_TRUE(evaluator.truncation_margin(p, a, margin));
    for (int o = 0; o < evaluator.output_count(); ++o) {
      double gap = 0.0;
      for (int i = 0; i <= kSamples; ++i) {
        const double s = static_cast<double>(i) / kSamples;
        double poly = a(o, N);
        for (int m = N - 1; m >= 0; --m) poly = poly * s + a(o, m);
        gap = std::fmax(gap, std::fabs(d.outputs(i, o) - poly));
      }
      (o < joints ? cell.torque_gap : cell.force_gap) =
          std::fmax(o < joints ? cell.torque_gap : cell.force_gap, gap);
      // Rounding floor: outputs are computed to ~1e-10 relative (Ω's LDLᵀ).
      const double floor = 1e-9 * (1.0 + d.outputs.col(o).cwiseAbs().maxCoeff());
      cell.worst_coverage = std::fmax(cell.worst_coverage, gap / (margin(o) + floor));
    }
  }
  return cell;
}

std::vector<std::vector<Cell>> run_study(bool contact_consistent) {
  const test::Hrp2Fixture& hrp2 = test::hrp2();
  std::vector<std::vector<DenseTruth>> truths;
  for (double phase : kPhases) {
    std::vector<DenseTruth> set;
    for (int k = 0; k < kIntervals; ++k)
      set.push_back(dense_truth(hrp2, 100 + k, phase, contact_consistent));
    truths.push_back(std::move(set));
  }
  std::printf(
      "%s motions: truncation gap max|true - polynomial| over %d intervals x %d samples "
      "(torque N·m / force N); coverage = max gap/margin (<= 1 covered)\n",
      contact_consistent ? "contact-consistent (upper body)" : "stress (feet sliding)", kIntervals,
      kSamples + 1);
  std::printf(
      "                expanded at start s = 0              expanded at midpoint s = 1/2\n");
  std::printf("  N  h[s]   torque gap   force gap  coverage    torque gap   force gap  coverage\n");
  std::vector<std::vector<Cell>> table(6);  // midpoint expansion, by order then h
  auto run = [&]<int N>() {
    for (std::size_t j = 0; j < kPhases.size(); ++j) {
      const Cell start = study<N>(hrp2, truths[j], TaylorExpansion::interval_start);
      const Cell mid = study<N>(hrp2, truths[j], TaylorExpansion::interval_midpoint);
      std::printf("  %d  %.2f   %10.3e  %10.3e  %8.3f    %10.3e  %10.3e  %8.3f\n", N,
                  kPhases[j] / 6, start.torque_gap, start.force_gap, start.worst_coverage,
                  mid.torque_gap, mid.force_gap, mid.worst_coverage);
      table[static_cast<std::size_t>(N - 3)].push_back(mid);
    }
  };
  run.template operator()<3>();
  run.template operator()<4>();
  run.template operator()<5>();
  run.template operator()<6>();
  run.template operator()<7>();
  run.template operator()<8>();
  return table;
}

TEST(TruncationStudy, ContactConsistentMotionsGapShrinksWithOrderAndTheMarginCoversIt) {
  const auto table = run_study(true);
  // Behaviour that matters, with the midpoint expansion: the margin covers the gap on every
  // interval at every order and length studied, and raising the order from 3 to 8 shrinks it.
  for (std::size_t n = 0; n < table.size(); ++n)
    for (std::size_t j = 0; j < kPhases.size(); ++j)
      EXPECT_LE(table[n][j].worst_coverage, 1.0) << "N " << n + 3 << " h " << kPhases[j] / 6;
  for (std::size_t j = 0; j < kPhases.size(); ++j)
    EXPECT_LT(table[5][j].torque_gap, table[0][j].torque_gap) << "h " << kPhases[j] / 6;
}

TEST(TruncationStudy, StressMotionsAreReported) {
  // Sliding, tilting feet make Ω(s) vary fast against its 1/α = 1e-3 tangential scale, and the
  // Taylor series of Ω⁻¹ converges slowly or not at all on [0, 1]: reported, not asserted.
  const auto table = run_study(false);
  EXPECT_EQ(table.size(), 6u);
}

}  // namespace
}  // namespace mcpc::planner

namespace mcpc::planner {
namespace {

// The promise the planner relies on: 10⁴ samples of the TRUE model's torques and contact forces
// over an interval lie within the Bernstein bounds [min ρ, max ρ] widened by the truncation margin.
TEST(TruncationMargin, TrueModelLiesWithinControlPointBoundsWidenedByTheMargin) {
  const test::Hrp2Fixture& hrp2 = test::hrp2();
  IntervalEvaluator<5, 12> evaluator(hrp2.robot.model, hrp2.feet);
  IntervalDynamicsTpl<double> truth(hrp2.robot.model, hrp2.feet);
  const int nc = truth.coordinate_count();
  Eigen::VectorXd x(nc), dx(nc), ddx(nc);
  constexpr int kDense = 10000;
  for (std::uint64_t seed = 200; seed < 204; ++seed) {
    const double phase_s = 1.2;  // h = 0.2 s
    const test::RandomInterval r =
        test::random_interval(hrp2, seed, phase_s, 0.5 * phase_s / kIntervalsPerPhase, true, true);
    const IntervalParameters p{r.interval, r.phase_s, r.local, r.beta_start, r.beta_end};
    Eigen::MatrixXd a, rho;
    Eigen::VectorXd margin;
    ASSERT_TRUE(evaluator.evaluate(p, a, rho));
    ASSERT_TRUE(evaluator.truncation_margin(p, a, margin));
    for (int i = 0; i <= kDense; ++i) {
      const double s = static_cast<double>(i) / kDense;
      r.sample(s, x, dx, ddx);
      std::vector<double> beta;
      for (const auto& b : r.beta) beta.push_back(b(s));
      ASSERT_TRUE(truth.evaluate(x, dx, ddx, beta));
      for (int o = 0; o < truth.output_count(); ++o) {
        const double floor = 1e-9 * (1.0 + rho.row(o).cwiseAbs().maxCoeff());  // rounding
        ASSERT_GE(truth.output(o), rho.row(o).minCoeff() - margin(o) - floor)
            << "seed " << seed << " output " << o << " s " << s;
        ASSERT_LE(truth.output(o), rho.row(o).maxCoeff() + margin(o) + floor)
            << "seed " << seed << " output " << o << " s " << s;
      }
    }
  }
}

}  // namespace
}  // namespace mcpc::planner
