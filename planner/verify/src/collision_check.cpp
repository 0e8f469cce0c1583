#include "mcpc/planner/collision_check.hpp"

#include <fcl/narrowphase/collision.h>
#include <fcl/narrowphase/distance.h>

#include <algorithm>
#include <limits>

namespace mcpc::planner {
namespace {

// A plane obstacle as a box this large whose top face is the plane: FCL's half-space has no
// distance query for every shape.
constexpr double kPlaneBox_m = 100.0;

std::shared_ptr<fcl::CollisionGeometryd> geometry(const collision::Shape& s) {
  switch (s.kind) {
    case collision::ShapeKind::sphere:
      return std::make_shared<fcl::Sphered>(s.radius);
    case collision::ShapeKind::capsule:
      return std::make_shared<fcl::Capsuled>(s.radius, 2.0 * s.half_length);
    case collision::ShapeKind::box:
      return std::make_shared<fcl::Boxd>(2.0 * s.half_extents);
    case collision::ShapeKind::plane:
      return std::make_shared<fcl::Boxd>(kPlaneBox_m, kPlaneBox_m, kPlaneBox_m);
  }
  return nullptr;
}

fcl::Transform3d transform(const Eigen::Matrix3d& R, const Eigen::Vector3d& p) {
  fcl::Transform3d T = fcl::Transform3d::Identity();
  T.linear() = R;
  T.translation() = p;
  return T;
}

}  // namespace

struct FclCollisionCheck::Impl {
  const Scenario* scenario;
  collision::ScenarioPairs pairs;
  std::vector<std::unique_ptr<fcl::CollisionObjectd>> robot;      // per body shape
  std::vector<std::unique_ptr<fcl::CollisionObjectd>> obstacles;  // per obstacle (or null)

  explicit Impl(const Scenario& s) : scenario(&s), pairs(s) {
    for (const collision::BodyShape& shape : pairs.shapes())
      robot.push_back(std::make_unique<fcl::CollisionObjectd>(geometry(shape.shape)));
    obstacles.resize(s.obstacles.size());
    for (const CollisionPair& pair : s.collision_pairs) {
      if (pair.self()) continue;
      const auto o = static_cast<std::size_t>(pair.obstacle);
      if (obstacles[o]) continue;
      const collision::ObstacleShape& shape = pairs.obstacles()[o];
      Eigen::Vector3d p = shape.placement.p;
      if (shape.shape.kind == collision::ShapeKind::plane)
        p -= shape.placement.R.col(2) * (0.5 * kPlaneBox_m);
      obstacles[o] = std::make_unique<fcl::CollisionObjectd>(geometry(shape.shape),
                                                             transform(shape.placement.R, p));
    }
  }

  // Apart: FCL's distance through libccd's GJK (FCL's own solver, GST_INDEP, misses some box-box
  // distances by millimetres). Overlapping: minus the depth of FCL's collision test through
  // libccd (MPR), the depth along MPR's portal direction, never less than the least depth (up to
  // twice it for a capsule against a box); 0 when the test finds them only touching. FCL's signed
  // distance (EPA) is not used: on a foot box resting on the floor it aborts on an assertion in
  // libccd's polytope expansion (FCL 0.7).
  static double signed_distance(const fcl::CollisionObjectd& a, const fcl::CollisionObjectd& b) {
    fcl::DistanceRequestd request;
    request.gjk_solver_type = fcl::GST_LIBCCD;
    request.distance_tolerance = 1e-9;
    fcl::DistanceResultd result;
    fcl::distance(&a, &b, request, result);
    if (result.min_distance > 0.0) return result.min_distance;
    fcl::CollisionRequestd crequest(16, true);
    crequest.gjk_solver_type = fcl::GST_LIBCCD;
    fcl::CollisionResultd cresult;
    fcl::collide(&a, &b, crequest, cresult);
    double depth = 0.0;
    for (std::size_t k = 0; k < cresult.numContacts(); ++k)
      depth = std::max(depth, cresult.getContact(k).penetration_depth);
    return -depth;
  }
};

FclCollisionCheck::FclCollisionCheck(const Scenario& scenario)
    : impl_(std::make_unique<Impl>(scenario)) {}
FclCollisionCheck::~FclCollisionCheck() = default;

std::size_t FclCollisionCheck::size() const {
  return impl_->pairs.size();
}

void FclCollisionCheck::distances(const std::vector<Eigen::Matrix3d>& oR,
                                  const std::vector<Eigen::Vector3d>& oP, std::vector<double>& out,
                                  const std::vector<bool>* wanted) {
  Impl& m = *impl_;
  const std::vector<collision::BodyShape>& shapes = m.pairs.shapes();
  for (std::size_t i = 0; i < shapes.size(); ++i) {
    const collision::BodyShape& s = shapes[i];
    const auto b = static_cast<std::size_t>(s.body);
    m.robot[i]->setTransform(transform(oR[b] * s.body_R_shape, oP[b] + oR[b] * s.body_p_shape));
  }
  out.assign(m.pairs.size(), std::numeric_limits<double>::infinity());
  for (std::size_t i = 0; i < m.pairs.size(); ++i) {
    if (wanted && !(*wanted)[i]) {
      out[i] = std::numeric_limits<double>::quiet_NaN();
      continue;
    }
    const bool self = m.scenario->collision_pairs[i].self();
    for (const auto& [a, b] : m.pairs.members(i)) {
      const fcl::CollisionObjectd& first = *m.robot[static_cast<std::size_t>(a)];
      const fcl::CollisionObjectd& second =
          self ? *m.robot[static_cast<std::size_t>(b)] : *m.obstacles[static_cast<std::size_t>(b)];
      out[i] = std::min(out[i], Impl::signed_distance(first, second));
    }
  }
}

}  // namespace mcpc::planner
