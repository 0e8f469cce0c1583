// Clamped uniform cubic B-splines per phase: basis against an independent pointwise Cox–de Boor
// evaluation, C² inside and across phases of different durations, derivatives with respect to the
// durations against finite differences, and the convex-hull limits of appendix B on dense samples.
#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <random>

#include "mcpc/planner/bspline.hpp"

namespace mcpc::planner {
namespace {

constexpr double kEps = std::numeric_limits<double>::epsilon();

// Pointwise Cox–de Boor (de Boor 1978) on the phase knots, in interval units: N_{j,3}(x).
double cox_de_boor(int j, int p, double x) {
  static const double u[13] = {0, 0, 0, 0, 1, 2, 3, 4, 5, 6, 6, 6, 6};
  if (p == 0) {
    // Half-open spans, except the last non-empty one which is closed at the right end.
    if (u[j] < u[j + 1] && ((x >= u[j] && x < u[j + 1]) || (x == 6.0 && u[j + 1] == 6.0)))
      return 1.0;
    return 0.0;
  }
  double value = 0.0;
  if (u[j + p] > u[j]) value += (x - u[j]) / (u[j + p] - u[j]) * cox_de_boor(j, p - 1, x);
  if (u[j + p + 1] > u[j + 1])
    value += (u[j + p + 1] - x) / (u[j + p + 1] - u[j + 1]) * cox_de_boor(j + 1, p - 1, x);
  return value;
}

double horner(const Eigen::Vector4d& c, double s) {
  return c(0) + s * (c(1) + s * (c(2) + s * c(3)));
}

TEST(Bspline, IntervalBasisMatchesPointwiseCoxDeBoor) {
  std::mt19937_64 rng(1);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  for (int i = 0; i < kIntervalsPerPhase; ++i) {
    const Eigen::Matrix4d& basis = interval_basis(i);
    // Partition of unity: the basis polynomials sum to 1.
    const Eigen::Vector4d sum = basis.colwise().sum().transpose();
    EXPECT_NEAR(sum(0), 1.0, 1e-15);
    EXPECT_NEAR(sum.tail<3>().norm(), 0.0, 1e-14);
    for (int n = 0; n < 100; ++n) {
      const double s = u(rng);
      for (int k = 0; k < 4; ++k)
        EXPECT_NEAR(horner(basis.row(k).transpose(), s), cox_de_boor(i + k, 3, i + s), 1e-14)
            << "interval " << i << " k " << k << " s " << s;
    }
  }
}

// q, q̇, q̈ from segment() on interval i at s.
Eigen::Vector3d state(const Eigen::Matrix<double, 9, 1>& p, double T, int i, double s) {
  const SegmentPolynomials seg = segment(i, p.segment<4>(i), T / kIntervalsPerPhase);
  return {horner(seg.q, s), horner(seg.dq, s), horner(seg.ddq, s)};
}

TEST(Bspline, SecondOrderContinuousInsideAndAcrossPhasesOfDifferentDurations) {
  for (std::uint64_t seed = 1; seed <= 100; ++seed) {
    std::mt19937_64 rng(seed);
    std::uniform_real_distribution<double> u(-1.0, 1.0), duration(0.3, 3.0);
    const double T0 = duration(rng), T1 = duration(rng);
    Eigen::Matrix<double, 9, 1> p0, p1;
    for (int k = 0; k < 9; ++k) p0(k) = u(rng);
    for (int k = 0; k < 9; ++k) p1(k) = u(rng);
    p1.head<3>() = continuity_map(T0, T1).C * p0.tail<3>();
    // Scale of q̈ ~ |p| / h^2: compare relative to it.
    const double scale = 1.0 / std::pow(std::fmin(T0, T1) / 6, 2);
    for (int i = 0; i + 1 < kIntervalsPerPhase; ++i) {
      const Eigen::Vector3d left = state(p0, T0, i, 1.0), right = state(p0, T0, i + 1, 0.0);
      EXPECT_NEAR((left - right).norm(), 0.0, 1e-12 * scale) << "seed " << seed << " knot " << i;
    }
    const Eigen::Vector3d end = state(p0, T0, 5, 1.0), start = state(p1, T1, 0, 0.0);
    EXPECT_NEAR((end - start).norm(), 0.0, 1e-12 * scale)
        << "seed " << seed << " T0 " << T0 << " T1 " << T1 << "\n"
        << end << "\n"
        << start;
    // Clamped ends interpolate: q(0) = p_0, q(T) = p_8.
    EXPECT_NEAR(start(0), p1(0), 1e-14);
    EXPECT_NEAR(end(0), p0(8), 1e-14);
  }
}

TEST(Bspline, DurationDerivativesMatchFiniteDifferences) {
  for (std::uint64_t seed = 1; seed <= 50; ++seed) {
    std::mt19937_64 rng(seed);
    std::uniform_real_distribution<double> duration(0.3, 3.0);
    const double T0 = duration(rng), T1 = duration(rng);
    const ContinuityMap map = continuity_map(T0, T1);
    // C is a rational function of smooth (T0, T1); central differences with δ = ε^(1/3) T have
    // error ~ ε^(2/3) relative to the entries (here O(1)).
    const double d0 = std::cbrt(kEps) * T0, d1 = std::cbrt(kEps) * T1;
    const Eigen::Matrix3d fd_prev =
        (continuity_map(T0 + d0, T1).C - continuity_map(T0 - d0, T1).C) / (2 * d0);
    const Eigen::Matrix3d fd_next =
        (continuity_map(T0, T1 + d1).C - continuity_map(T0, T1 - d1).C) / (2 * d1);
    const double tol = 1e-8 * (1.0 + map.C.cwiseAbs().maxCoeff()) / std::fmin(T0, T1);
    EXPECT_LT((map.dC_dT_prev - fd_prev).cwiseAbs().maxCoeff(), tol) << "seed " << seed;
    EXPECT_LT((map.dC_dT_next - fd_next).cwiseAbs().maxCoeff(), tol) << "seed " << seed;

    // Segment polynomials: ∂q̇/∂h = −q̇/h, ∂q̈/∂h = −2q̈/h, ∂jerk/∂h = −3 jerk/h; linear in p.
    std::uniform_real_distribution<double> u(-1.0, 1.0);
    const Eigen::Vector4d local(u(rng), u(rng), u(rng), u(rng));
    const int interval = static_cast<int>(seed % kIntervalsPerPhase);
    const double h = T0 / 6, dh = std::cbrt(kEps) * h;
    const SegmentPolynomials seg = segment(interval, local, h);
    const SegmentPolynomials plus = segment(interval, local, h + dh),
                             minus = segment(interval, local, h - dh);
    const double scale = local.cwiseAbs().maxCoeff() / std::pow(h, 4);
    EXPECT_LT(((plus.dq - minus.dq) / (2 * dh) + seg.dq / h).norm(), 1e-8 * scale);
    EXPECT_LT(((plus.ddq - minus.ddq) / (2 * dh) + 2 * seg.ddq / h).norm(), 1e-8 * scale);
    EXPECT_LT(((plus.jerk - minus.jerk) / (2 * dh) + 3 * seg.jerk / h).norm(), 1e-8 * scale);
    for (int r = 0; r <= 3; ++r) {
      const Eigen::Matrix4d basis = segment_basis(interval, r, h);
      const Cubic expected = r == 0 ? seg.q : r == 1 ? seg.dq : r == 2 ? seg.ddq : seg.jerk;
      EXPECT_LT((basis.transpose() * local - expected).norm(), 1e-12 * (1 + expected.norm()));
    }
  }
}

TEST(Bspline, ControlPointBoundsHoldEverywhereOnDenseSamples) {
  constexpr int kSamples = 10000;
  for (std::uint64_t seed = 1; seed <= 50; ++seed) {
    std::mt19937_64 rng(seed);
    std::uniform_real_distribution<double> u(-1.0, 1.0), duration(0.3, 3.0);
    const double T = duration(rng);
    Eigen::Matrix<double, 9, 1> p;
    for (int k = 0; k < 9; ++k) p(k) = u(rng);
    const Eigen::Matrix<double, 8, 1> r = velocity_control_points(p, T);
    const double slack = 1e-12 * (1.0 + r.cwiseAbs().maxCoeff());
    for (int n = 0; n < kSamples; ++n) {
      const double x = 6.0 * n / (kSamples - 1);
      const int i = std::min(5, static_cast<int>(x));
      const Eigen::Vector3d v = state(p, T, i, x - i);
      ASSERT_GE(v(0), p.minCoeff() - 1e-14) << "seed " << seed << " x " << x;
      ASSERT_LE(v(0), p.maxCoeff() + 1e-14) << "seed " << seed << " x " << x;
      ASSERT_GE(v(1), r.minCoeff() - slack) << "seed " << seed << " x " << x;
      ASSERT_LE(v(1), r.maxCoeff() + slack) << "seed " << seed << " x " << x;
    }
    // Velocity ends: q̇(0) = r_0, q̇(T) = r_7 (the quadratic spline is clamped too).
    EXPECT_NEAR(state(p, T, 0, 0.0)(1), r(0), slack);
    EXPECT_NEAR(state(p, T, 5, 1.0)(1), r(7), slack);
    // The linear form of eq. (.13): g_j = (T/6)(r_j − bound).
    for (int j = 0; j < 8; ++j)
      EXPECT_NEAR(velocity_constraint(p, T, j, 0.5), T / 6 * (r(j) - 0.5),
                  1e-13 * (1 + std::fabs(r(j))));
  }
}

TEST(Bspline, TrajectoryJoinsPhasesAndEvaluatesLikeItsSegments) {
  std::mt19937_64 rng(3);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  const int n = 3;
  const std::vector<double> durations = {0.9, 1.7, 0.5};
  std::vector<Eigen::MatrixXd> blocks = {Eigen::MatrixXd(n, 9), Eigen::MatrixXd(n, 6),
                                         Eigen::MatrixXd(n, 6)};
  for (auto& b : blocks) b = b.unaryExpr([&](double) { return u(rng); });
  const SplineTrajectory trajectory(n, durations, blocks);
  EXPECT_DOUBLE_EQ(trajectory.total_duration(), 3.1);
  Eigen::VectorXd q_a, dq_a, ddq_a, q_b, dq_b, ddq_b;
  for (int phase = 1; phase < 3; ++phase) {
    const double t = trajectory.start_time(phase);
    trajectory.evaluate(t - 1e-9, q_a, dq_a, ddq_a);
    trajectory.evaluate(t + 1e-9, q_b, dq_b, ddq_b);
    // Across a C² joint the jump over 2e-9 s is bounded by jerk · (2e-9)²... and q̈ by jerk·2e-9.
    EXPECT_LT((q_a - q_b).norm(), 1e-6);
    EXPECT_LT((dq_a - dq_b).norm(), 1e-5);
    EXPECT_LT((ddq_a - ddq_b).norm(), 1e-3);
  }
  // A sample in phase 1, interval 4, matches segment().
  const double h = trajectory.interval_duration(1);
  const double t = trajectory.start_time(1) + 4.25 * h;
  trajectory.evaluate(t, q_a, dq_a, ddq_a);
  for (int c = 0; c < n; ++c) {
    const Eigen::Vector4d local = trajectory.local_control_points(1, 4).row(c).transpose();
    const SegmentPolynomials seg = segment(4, local, h);
    EXPECT_NEAR(q_a(c), horner(seg.q, 0.25), 1e-13);
    EXPECT_NEAR(dq_a(c), horner(seg.dq, 0.25), 1e-12);
    EXPECT_NEAR(ddq_a(c), horner(seg.ddq, 0.25), 1e-10);
  }
  EXPECT_THROW(SplineTrajectory(n, {1.0}, {Eigen::MatrixXd(n, 6)}), std::invalid_argument);
  EXPECT_THROW(SplineTrajectory(n, {0.0}, {Eigen::MatrixXd(n, 9)}), std::invalid_argument);
}

TEST(Bspline, ControlPointSourcesReproduceSharedPointsAndTheirDurationDerivatives) {
  std::mt19937_64 rng(5);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  const int n = 2;
  const std::vector<double> durations = {0.9, 1.7, 0.6};
  std::vector<Eigen::MatrixXd> blocks = {Eigen::MatrixXd(n, 9), Eigen::MatrixXd(n, 6),
                                         Eigen::MatrixXd(n, 6)};
  for (auto& b : blocks) b = b.unaryExpr([&](double) { return u(rng); });
  const SplineTrajectory trajectory(n, durations, blocks);
  const double d = std::cbrt(kEps);  // central differences in T: error ~ ε^(2/3)
  for (int phase = 0; phase < 3; ++phase)
    for (int index = 0; index < 9; ++index) {
      const ControlPointSources sources = trajectory.control_point_sources(phase, index);
      for (int c = 0; c < n; ++c) {
        double value = 0.0, d_prev = 0.0, d_next = 0.0;
        for (int k = 0; k < sources.count; ++k) {
          const auto& src = sources.sources[static_cast<std::size_t>(k)];
          const double p = trajectory.control_points(src.phase)(c, src.index);
          value += src.weight * p;
          d_prev += src.d_weight_d_T_prev * p;
          d_next += src.d_weight_d_T_next * p;
        }
        EXPECT_NEAR(value, trajectory.control_points(phase)(c, index), 1e-14);
        if (phase == 0) continue;
        auto with = [&](int which, double delta) {
          std::vector<double> t = durations;
          t[static_cast<std::size_t>(which)] += delta;
          return SplineTrajectory(n, t, blocks).control_points(phase)(c, index);
        };
        EXPECT_NEAR(d_prev, (with(phase - 1, d) - with(phase - 1, -d)) / (2 * d), 1e-8)
            << phase << " " << index;
        EXPECT_NEAR(d_next, (with(phase, d) - with(phase, -d)) / (2 * d), 1e-8)
            << phase << " " << index;
      }
    }
}

}  // namespace
}  // namespace mcpc::planner
