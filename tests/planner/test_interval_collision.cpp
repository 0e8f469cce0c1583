// The minimum distance over an interval (planner/interval_collision.hpp): the sample-seeded
// golden-section search finds the deeper of two wells that a single search misses, agrees with a
// dense brute-force minimum on seeded random motions, its Lipschitz lower bound is never above the
// true minimum, and its gradient (closest features held fixed at the minimiser) matches finite
// differences of the minimum itself.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <random>

#include "mcpc/planner/interval_collision.hpp"
#include "mcpc/taylor/dual.hpp"

namespace mcpc::planner {
namespace {

constexpr int N = 5;
using Pose = PosePolynomial<double, N>;

Pose constant(const Eigen::Matrix3d& R, const Eigen::Vector3d& p) {
  Pose X;
  X.R[0] = R;
  X.p[0] = p;
  return X;
}

// Sphere B passes sphere A twice: y(s) = 0.12 + 8 (s − 0.3)² (s − 0.9)² − 0.05 s, so the gap is
// 0.005 m near s = 0.3 and −0.025 m (overlap) near s = 0.9.
Pose two_wells() {
  Pose B = constant(Eigen::Matrix3d::Identity(), Eigen::Vector3d::Zero());
  const double c[] = {0.7032, -5.234, 15.84, -19.2, 8.0};
  for (int k = 0; k < 5; ++k) B.p[static_cast<std::size_t>(k)](1) = c[k];
  return B;
}

double brute_minimum(const Shape& a, const Pose& A, const Shape& b, const Pose& B, double& at,
                     int samples = 100000) {
  double best = 1e9;
  for (int i = 0; i <= samples; ++i) {
    const double s = static_cast<double>(i) / samples;
    const double d = distance_at(a, A, b, B, s).distance;
    if (d < best) {
      best = d;
      at = s;
    }
  }
  return best;
}

TEST(IntervalCollision, SeededSearchFindsTheDeeperOfTwoWells) {
  const Shape ball = Shape::sphere(0.05);
  const Pose A = constant(Eigen::Matrix3d::Identity(), Eigen::Vector3d::Zero());
  const Pose B = two_wells();
  double at = 0.0;
  const double truth = brute_minimum(ball, A, ball, B, at);
  const IntervalMinimum r = interval_minimum(ball, A, ball, B);
  EXPECT_LE(r.distance, truth + 1e-12);
  EXPECT_NEAR(r.distance, truth, 1e-8);
  EXPECT_NEAR(r.s, at, 1e-4);
  EXPECT_GT(r.s, 0.8);
  EXPECT_EQ(r.searches, 2) << "one search per sampled well";
  EXPECT_LE(r.lower_bound, truth);
  // A single golden-section search over the whole interval, as without the seeding, lands in the
  // other well: the seeding is what finds the minimum.
  taylor::GoldenSectionOptions single;
  single.check_samples = 2;
  single.max_restarts = 0;
  const auto plain = taylor::golden_section_minimum(
      [&](double s) { return distance_at(ball, A, ball, B, s).distance; }, 0.0, 1.0, single);
  EXPECT_GT(plain.value, truth + 0.02) << "the unseeded search at s = " << plain.t;
}

// Random shapes, random polynomial translations (rotations constant): the found minimum is at or
// below the 20,001-sample dense one (within 1e-7 m) on most motions, and the certificate
// lower_bound is never above either.
TEST(IntervalCollision, MatchesDenseMinimumAndItsBoundHolds) {
  std::mt19937_64 rng(527);
  std::uniform_real_distribution<double> u(-1.0, 1.0), size(0.03, 0.2);
  const ShapeKind kinds[] = {ShapeKind::sphere, ShapeKind::capsule, ShapeKind::box};
  int agree = 0, every_agree = 0, total = 0;
  for (int trial = 0; trial < 90; ++trial) {
    const auto make = [&](ShapeKind k) {
      if (k == ShapeKind::sphere) return Shape::sphere(size(rng));
      if (k == ShapeKind::capsule) return Shape::capsule(0.5 * size(rng), 2 * size(rng));
      return Shape::box(Eigen::Vector3d(2 * size(rng), 2 * size(rng), 2 * size(rng)));
    };
    // Box–box pairs (the costliest, 160 candidate features) are left to the two-well test's kind.
    const Shape a = make(kinds[trial % 3]), b = make(kinds[(trial / 3) % 2]);
    const Eigen::Matrix3d Ra =
        Eigen::Quaterniond(u(rng), u(rng), u(rng), u(rng)).normalized().toRotationMatrix();
    const Eigen::Matrix3d Rb =
        Eigen::Quaterniond(u(rng), u(rng), u(rng), u(rng)).normalized().toRotationMatrix();
    const Pose A = constant(Ra, Eigen::Vector3d(u(rng), u(rng), u(rng)) * 0.2);
    Pose B = constant(Rb, Eigen::Vector3d(u(rng), u(rng), u(rng)) * 0.2);
    for (int k = 1; k <= N; ++k)
      B.p[static_cast<std::size_t>(k)] = Eigen::Vector3d(u(rng), u(rng), u(rng)) * (0.6 / k);
    double at = 0.0;
    const double truth = brute_minimum(a, A, b, B, at, 20000);
    const IntervalMinimum r = interval_minimum(a, A, b, B);
    // Every bracket searched (the collision family's mode): never above the seeded search, and
    // a stop_above at the seeded result changes nothing below it.
    IntervalMinimumOptions all;
    all.every_bracket = true;
    const IntervalMinimum e = interval_minimum(a, A, b, B, all);
    EXPECT_LE(e.distance, r.distance + 1e-9) << trial;
    all.stop_above = e.distance + 1e-3;
    EXPECT_EQ(interval_minimum(a, A, b, B, all).distance, e.distance) << trial;
    every_agree += e.distance <= truth + 1e-7;
    // The dense minimum is itself a sample, at most the true minimum's value plus its own grid
    // error: the search must reach it (or go below), and the certificate must stay below both.
    EXPECT_LE(r.lower_bound, std::min(truth, r.distance) + 1e-12) << trial;
    ++total;
    agree += r.distance <= truth + 1e-7;
  }
  std::printf("interval minimum equal to the dense one on %d of %d motions (every bracket: %d)\n",
              agree, total, every_agree);
  EXPECT_GE(agree, 95 * total / 100);
  EXPECT_GE(every_agree, agree);
}

// d/dθ of the interval minimum, B's coefficients moving with θ along u_k: the pair evaluated at
// the found s* on a dual scalar (features held fixed) against central differences of the whole
// search, h = 1e-5: truncation h² |f'''| / 6 ≲ 1e-9 here, the search's own error (s within 1e-7 at
// a minimum, so f within |f''| 1e-14) far below; tolerance 1e-6.
TEST(IntervalCollision, GradientAtTheMinimiserMatchesFiniteDifferences) {
  using D = ad::Dual<double, 1>;
  const Shape capsule = Shape::capsule(0.04, 0.3), box = Shape::box(Eigen::Vector3d(0.2, 0.1, 0.3));
  const Pose A = constant(Eigen::Matrix3d::Identity(), Eigen::Vector3d::Zero());
  Pose B = two_wells();
  B.p[0](0) = 0.05;
  const Eigen::Vector3d u0(0.3, -0.2, 0.1), u1(-0.1, 0.4, 0.2);
  const auto moved = [&](double theta) {
    Pose X = B;
    X.p[0] += theta * u0;
    X.p[1] += theta * u1;
    return X;
  };
  const IntervalMinimum r = interval_minimum(capsule, A, box, B);
  ASSERT_GT(r.s, 0.0);
  ASSERT_LT(r.s, 1.0);
  PosePolynomial<D, N> Ad, Bd;
  for (int k = 0; k <= N; ++k) {
    const auto i = static_cast<std::size_t>(k);
    Ad.R[i] = A.R[i].cast<D>();
    Ad.p[i] = A.p[i].cast<D>();
    Bd.R[i] = B.R[i].cast<D>();
    Bd.p[i] = B.p[i].cast<D>();
  }
  const D theta = D::seeded(0.0, 0);
  for (int j = 0; j < 3; ++j) {
    Bd.p[0](j) = Bd.p[0](j) + theta * u0(j);
    Bd.p[1](j) = Bd.p[1](j) + theta * u1(j);
  }
  const D d = distance_at(capsule, Ad, box, Bd, r.s).distance;
  EXPECT_NEAR(d.value(), r.distance, 1e-12);
  const double h = 1e-5;
  const double fd = (interval_minimum(capsule, A, box, moved(h)).distance -
                     interval_minimum(capsule, A, box, moved(-h)).distance) /
                    (2 * h);
  EXPECT_NEAR(d.tangent(0), fd, 1e-6);
  EXPECT_GT(std::abs(fd), 0.05) << "a derivative worth checking";
}

}  // namespace
}  // namespace mcpc::planner
