// The closed-form signed distances (planner/collision/distance.hpp) against FCL on seeded random
// poses, their gradients against finite differences away from ties, and the same code on Taylor
// and dual scalars.
#include <gtest/gtest.h>

#include <fcl/narrowphase/collision.h>
#include <fcl/narrowphase/distance.h>
#include <Eigen/Geometry>
#include <cmath>
#include <cstdio>
#include <memory>
#include <random>
#include <string>

#include "mcpc/collision/distance.hpp"
#include "mcpc/taylor/dual.hpp"
#include "mcpc/taylor/taylor.hpp"

namespace mcpc::collision {
namespace {

const char* kind_name(ShapeKind k) {
  switch (k) {
    case ShapeKind::sphere:
      return "sphere";
    case ShapeKind::capsule:
      return "capsule";
    case ShapeKind::box:
      return "box";
    case ShapeKind::plane:
      return "plane";
  }
  return "?";
}

Shape random_shape(ShapeKind kind, std::mt19937_64& rng) {
  std::uniform_real_distribution<double> size(0.03, 0.25);
  switch (kind) {
    case ShapeKind::sphere:
      return Shape::sphere(size(rng));
    case ShapeKind::capsule:
      return Shape::capsule(size(rng) * 0.5, 2.0 * size(rng));
    case ShapeKind::box:
      return Shape::box(Eigen::Vector3d(2 * size(rng), 2 * size(rng), 2 * size(rng)));
    case ShapeKind::plane:
      return Shape::plane();
  }
  return Shape::sphere(0.1);
}

Placement<double> random_placement(std::mt19937_64& rng, double spread) {
  std::uniform_real_distribution<double> u(-spread, spread);
  Placement<double> p;
  p.R = Eigen::Quaterniond::UnitRandom().toRotationMatrix();
  // UnitRandom uses std::rand: draw from our generator instead, so the test is seeded.
  Eigen::Quaterniond q(u(rng), u(rng), u(rng), u(rng));
  if (q.norm() < 1e-3) q = Eigen::Quaterniond::Identity();
  p.R = q.normalized().toRotationMatrix();
  p.p = Eigen::Vector3d(u(rng), u(rng), u(rng));
  return p;
}

// The FCL geometry of a shape; a plane becomes a 40 m box whose top face is the plane, so that
// FCL's general distance code applies (its half-space has no distance for every pair).
std::shared_ptr<fcl::CollisionGeometryd> fcl_geometry(const Shape& s) {
  switch (s.kind) {
    case ShapeKind::sphere:
      return std::make_shared<fcl::Sphered>(s.radius);
    case ShapeKind::capsule:
      return std::make_shared<fcl::Capsuled>(s.radius, 2.0 * s.half_length);
    case ShapeKind::box:
      return std::make_shared<fcl::Boxd>(2.0 * s.half_extents);
    case ShapeKind::plane:
      return std::make_shared<fcl::Boxd>(40.0, 40.0, 40.0);
  }
  return nullptr;
}

fcl::Transform3d fcl_pose(const Shape& s, const Placement<double>& P) {
  fcl::Transform3d T = fcl::Transform3d::Identity();
  T.linear() = P.R;
  T.translation() = P.p;
  if (s.kind == ShapeKind::plane) T.translation() -= P.R.col(2) * 20.0;
  return T;
}

struct FclAnswer {
  double distance;  // > 0 separated (FCL distance), < 0 minus the deepest contact's depth
  bool colliding;
};

FclAnswer fcl_answer(const Shape& a, const Placement<double>& A, const Shape& b,
                     const Placement<double>& B) {
  const fcl::CollisionObjectd oa(fcl_geometry(a), fcl_pose(a, A));
  const fcl::CollisionObjectd ob(fcl_geometry(b), fcl_pose(b, B));
  fcl::CollisionRequestd request(100, true);
  fcl::CollisionResultd result;
  fcl::collide(&oa, &ob, request, result);
  if (result.isCollision()) {
    double depth = 0.0;
    for (std::size_t k = 0; k < result.numContacts(); ++k)
      depth = std::max(depth, result.getContact(k).penetration_depth);
    return {-depth, true};
  }
  fcl::DistanceRequestd drequest(true);
  drequest.gjk_solver_type = fcl::GST_LIBCCD;
  drequest.distance_tolerance = 1e-10;
  fcl::DistanceResultd dresult;
  fcl::distance(&oa, &ob, drequest, dresult);
  return {dresult.min_distance, false};
}

// The witnesses are consistent with the distance: distance = n·(b − a), |n| = 1, and a gap's
// witnesses are that far apart along n.
void expect_consistent(const Proximity<double>& r, const std::string& where) {
  EXPECT_NEAR(r.normal.norm(), 1.0, 1e-9) << where;
  EXPECT_NEAR(r.normal.dot(r.point_b - r.point_a), r.distance, 1e-9) << where;
  if (r.distance > 0.0) {
    EXPECT_NEAR((r.point_b - r.point_a).norm(), r.distance, 1e-9) << where;
  }
}

// Separated pairs: the distance equals FCL's. FCL's sphere and capsule pairs are analytic; its
// box pairs go through libccd's GJK with distance_tolerance 1e-10, converged well below 1e-7 m
// here (FCL's own GJK, GST_INDEP, misses box–box distances by millimetres on a few poses).
// Overlapping pairs: both agree that they overlap, and where FCL's contact depth is exact
// (sphere–sphere, sphere–box, box–box, anything against the plane's box) the depths agree.
TEST(CollisionDistance, MatchesFclOnSeededRandomPoses) {
  const ShapeKind kinds[] = {ShapeKind::sphere, ShapeKind::capsule, ShapeKind::box,
                             ShapeKind::plane};
  std::mt19937_64 rng(27);
  int separated = 0, overlapping = 0, depth_checked = 0, box_depths = 0, box_depths_equal = 0;
  for (ShapeKind ka : kinds) {
    for (ShapeKind kb : kinds) {
      if (ka == ShapeKind::plane && kb == ShapeKind::plane) continue;
      for (int trial = 0; trial < 300; ++trial) {
        const Shape a = random_shape(ka, rng), b = random_shape(kb, rng);
        const Placement<double> A = random_placement(rng, 0.4), B = random_placement(rng, 0.4);
        const Proximity<double> mine = signed_distance(a, A, b, B);
        const FclAnswer fcl = fcl_answer(a, A, b, B);
        const std::string where =
            std::string(kind_name(ka)) + "-" + kind_name(kb) + " trial " + std::to_string(trial);
        expect_consistent(mine, where);
        // Grazing contacts (|d| < 1e-6) may fall on either side in FCL's collision test.
        if (std::abs(mine.distance) < 1e-6) continue;
        EXPECT_EQ(mine.distance < 0.0, fcl.colliding) << where << " d " << mine.distance;
        if (!fcl.colliding && mine.distance > 0.0) {
          ++separated;
          EXPECT_NEAR(mine.distance, fcl.distance, 1e-7) << where;
        } else if (fcl.colliding && mine.distance < 0.0) {
          ++overlapping;
          const bool exact = ka != ShapeKind::capsule && kb != ShapeKind::capsule;
          const bool boxes = ka == ShapeKind::box && kb == ShapeKind::box;
          if (exact && !boxes) {
            ++depth_checked;
            EXPECT_NEAR(mine.distance, fcl.distance, 1e-6) << where;
          } else if (boxes) {
            // FCL's box–box contact (ODE's dBoxBox) prefers face normals over edge–edge axes by
            // a fudge factor, so its depth is along some separating axis, not always the least:
            // ours (the least overlap over all 15 axes) is never deeper, mostly equal, and
            // moving b by it along our normal separates the boxes.
            ++depth_checked;
            EXPECT_GE(mine.distance, fcl.distance - 1e-9) << where;
            box_depths_equal += std::abs(mine.distance - fcl.distance) < 1e-6;
            ++box_depths;
            Placement<double> moved = B;
            moved.p += mine.normal * (-mine.distance + 1e-6);
            EXPECT_GT(signed_distance(a, A, b, moved).distance, 0.0) << where;
          }
        }
      }
    }
  }
  std::printf("separated %d, overlapping %d (depth compared %d)\n", separated, overlapping,
              depth_checked);
  EXPECT_GT(separated, 1000);
  EXPECT_GT(depth_checked, 300);
  EXPECT_GT(box_depths_equal, 8 * box_depths / 10) << box_depths_equal << " of " << box_depths;
}

// Capsule pairs that overlap: the depth is exact when the cores' closest points are interior
// (then the depth is r_a + r_b − |core gap|, the translation along the normal that separates).
TEST(CollisionDistance, CapsuleDepthIsTheTranslationThatSeparates) {
  std::mt19937_64 rng(5);
  int checked = 0;
  for (int trial = 0; trial < 500; ++trial) {
    const Shape a = random_shape(ShapeKind::capsule, rng),
                b = random_shape(ShapeKind::capsule, rng);
    const Placement<double> A = random_placement(rng, 0.15);
    Placement<double> B = random_placement(rng, 0.15);
    const Proximity<double> r = signed_distance(a, A, b, B);
    if (r.distance >= -1e-6) continue;
    // Moving b by −distance (+1e-6) along the normal separates them; by −distance − 1e-6 does not.
    Placement<double> out = B, in = B;
    out.p += r.normal * (-r.distance + 1e-6);
    in.p += r.normal * (-r.distance - 1e-6);
    EXPECT_GT(signed_distance(a, A, b, out).distance, 0.0) << trial;
    const double after = signed_distance(a, A, b, in).distance;
    // Not asserted < 0 when the move changed the closest features (a shorter separation exists
    // then, which only makes the reported depth an upper bound on the needed translation).
    if (after < 0.0) ++checked;
  }
  EXPECT_GT(checked, 50);
}

// Gradients. The pose of each shape is perturbed by a translation δp and a rotation exp([δω])
// (world frame, about the shape origin); the dual scalar carries the 12 directions. Central
// differences f' ≈ (f(h) − f(−h)) / 2h have truncation h² |f'''| / 6, with |f'''| ≲ 1/ρ³ · 6 for
// curvature radii ρ ≥ 0.01 m (the smallest radius or distance here), i.e. ≲ h² 1e6, and
// rounding ≈ ε |f| / h ≲ 1e-16 / h: with h = 1e-6 both are below 1e-9; tolerance 1e-6. A sample
// whose derivative differs between h and h/2 by more than that sits on a tie (closest features
// change within h) and is skipped, as the issue asks ("away from ties"); most are not.
using Dual12 = planner::ad::Dual<double, 12>;

template <typename S>
Placement<S> perturbed(const Placement<double>& P, const Eigen::Matrix<S, 6, 1>& twist) {
  // R = (I + [ω]×) R₀ at first order: exact derivative at ω = 0 for the dual scalar.
  Placement<S> out;
  const Matrix3<S> R0 = P.R.cast<S>();
  Matrix3<S> W;
  W << S(0.0), -twist(5), twist(4), twist(5), S(0.0), -twist(3), -twist(4), twist(3), S(0.0);
  out.R = R0 + W * R0;
  out.p = P.p.cast<S>() + twist.template head<3>();
  return out;
}

double distance_after(const Shape& a, const Placement<double>& A, const Shape& b,
                      const Placement<double>& B, int direction, double h) {
  Placement<double> Ah = A, Bh = B;
  Placement<double>& P = direction < 6 ? Ah : Bh;
  const int k = direction % 6;
  if (k < 3) {
    P.p(k) += h;
  } else {
    P.R = Eigen::AngleAxisd(h, Eigen::Vector3d::Unit(k - 3)).toRotationMatrix() * P.R;
  }
  return signed_distance(a, Ah, b, Bh).distance;
}

TEST(CollisionDistance, GradientMatchesFiniteDifferencesAwayFromTies) {
  const ShapeKind kinds[] = {ShapeKind::sphere, ShapeKind::capsule, ShapeKind::box,
                             ShapeKind::plane};
  std::mt19937_64 rng(2727);
  int checked = 0, ties = 0;
  for (ShapeKind ka : kinds) {
    for (ShapeKind kb : kinds) {
      if (ka == ShapeKind::plane && kb == ShapeKind::plane) continue;
      for (int trial = 0; trial < 60; ++trial) {
        const Shape a = random_shape(ka, rng), b = random_shape(kb, rng);
        const Placement<double> A = random_placement(rng, 0.4), B = random_placement(rng, 0.4);
        Eigen::Matrix<Dual12, 6, 1> ta, tb;
        for (int k = 0; k < 6; ++k) {
          ta(k) = Dual12::seeded(0.0, k);
          tb(k) = Dual12::seeded(0.0, 6 + k);
        }
        const Proximity<Dual12> r = signed_distance(a, perturbed(A, ta), b, perturbed(B, tb));
        const double d = signed_distance(a, A, b, B).distance;
        EXPECT_NEAR(r.distance.value(), d, 1e-12);
        for (int k = 0; k < 12; ++k) {
          const double h = 1e-6;
          const double fd =
              (distance_after(a, A, b, B, k, h) - distance_after(a, A, b, B, k, -h)) / (2 * h);
          const double fd2 =
              (distance_after(a, A, b, B, k, 0.5 * h) - distance_after(a, A, b, B, k, -0.5 * h)) /
              h;
          if (std::abs(fd - fd2) > 1e-6) {
            ++ties;
            continue;
          }
          ++checked;
          EXPECT_NEAR(r.distance.tangent(k), fd, 1e-6)
              << kind_name(ka) << "-" << kind_name(kb) << " trial " << trial << " direction " << k;
        }
      }
    }
  }
  std::printf("derivatives checked %d, skipped at ties %d\n", checked, ties);
  EXPECT_GT(checked, 10 * ties);
}

// A 0.1 % error in a derivative would be caught: the tolerance 1e-6 is far below 1e-3 |∂d| for
// the unit-scale translation derivatives (|∂d/∂p| = |n_k| ~ 0.5).
TEST(CollisionDistance, TranslationGradientIsTheNormal) {
  std::mt19937_64 rng(11);
  const Shape a = Shape::capsule(0.05, 0.3), b = Shape::box(Eigen::Vector3d(0.2, 0.3, 0.1));
  for (int trial = 0; trial < 50; ++trial) {
    const Placement<double> A = random_placement(rng, 0.5), B = random_placement(rng, 0.5);
    Eigen::Matrix<Dual12, 6, 1> ta, tb;
    for (int k = 0; k < 6; ++k) {
      ta(k) = Dual12::seeded(0.0, k);
      tb(k) = Dual12::seeded(0.0, 6 + k);
    }
    const Proximity<Dual12> r = signed_distance(a, perturbed(A, ta), b, perturbed(B, tb));
    for (int k = 0; k < 3; ++k) {
      EXPECT_NEAR(r.distance.tangent(6 + k), r.normal(k).value(), 1e-12);
      EXPECT_NEAR(r.distance.tangent(k), -r.normal(k).value(), 1e-12);
    }
  }
}

// On Taylor scalars (poses moving linearly in the normalised time s), the distance polynomial's
// constant term is the distance at s = 0 and its first coefficient the time derivative there.
TEST(CollisionDistance, TaylorScalarGivesTheDistanceAndItsRate) {
  using T5 = taylor::Taylor<double, 5>;
  std::mt19937_64 rng(3);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  int checked = 0;
  for (int trial = 0; trial < 200; ++trial) {
    const Shape a = random_shape(trial % 2 ? ShapeKind::capsule : ShapeKind::box, rng);
    const Shape b = random_shape(trial % 3 ? ShapeKind::box : ShapeKind::sphere, rng);
    const Placement<double> A = random_placement(rng, 0.4), B = random_placement(rng, 0.4);
    const Eigen::Vector3d velocity(u(rng), u(rng), u(rng));
    Placement<T5> At, Bt;
    At.R = A.R.cast<T5>();
    Bt.R = B.R.cast<T5>();
    At.p = A.p.cast<T5>();
    for (int k = 0; k < 3; ++k) {
      T5 x(B.p(k));
      x[1] = velocity(k);
      Bt.p(k) = x;
    }
    const Proximity<T5> r = signed_distance(a, At, b, Bt);
    const double d0 = signed_distance(a, A, b, B).distance;
    EXPECT_NEAR(r.distance[0], d0, 1e-12);
    const double h = 1e-6;
    Placement<double> Bp = B, Bm = B;
    Bp.p += h * velocity;
    Bm.p -= h * velocity;
    const double fd =
        (signed_distance(a, A, b, Bp).distance - signed_distance(a, A, b, Bm).distance) / (2 * h);
    Placement<double> Bq = B, Br = B;
    Bq.p += 0.5 * h * velocity;
    Br.p -= 0.5 * h * velocity;
    const double fd2 =
        (signed_distance(a, A, b, Bq).distance - signed_distance(a, A, b, Br).distance) / h;
    if (std::abs(fd - fd2) > 1e-6) continue;
    ++checked;
    EXPECT_NEAR(r.distance[1], fd, 1e-6) << trial;
  }
  EXPECT_GT(checked, 150);
}

TEST(CollisionDistance, TwoPlanesAreRejected) {
  EXPECT_THROW((void)signed_distance(Shape::plane(), Placement<double>{}, Shape::plane(),
                                     Placement<double>{}),
               std::invalid_argument);
}

}  // namespace
}  // namespace mcpc::collision
