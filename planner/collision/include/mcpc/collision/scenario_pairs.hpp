// The scenario's collision pairs (Scenario::collision_pairs, link level) resolved into pairs of
// primitives: a link pair's distance is the smallest over the pairs of their bodies' primitives
// (robot–environment: the link's primitives against the obstacle). Built once at configuration
// time; `distances` evaluates the closed-form distances in double (the CSV columns, the plots),
// the verifier evaluates the same members with FCL.
#pragma once

#include <Eigen/Core>
#include <utility>
#include <vector>

#include "mcpc/collision/distance.hpp"
#include "mcpc/collision/geometry.hpp"
#include "mcpc/planner/scenario.hpp"

namespace mcpc::collision {

// An obstacle as a shape placed in the world (box or plane).
struct ObstacleShape {
  Shape shape;
  Placement<double> placement;
};

// A box or plane obstacle as a shape; std::invalid_argument naming a cylinder obstacle.
ObstacleShape obstacle_shape(const planner::Obstacle& obstacle);

class ScenarioPairs {
 public:
  explicit ScenarioPairs(const planner::Scenario& scenario);

  const std::vector<BodyShape>& shapes() const { return shapes_; }
  // Per obstacle used by a pair, its shape (the others are left as planes, unused).
  const std::vector<ObstacleShape>& obstacles() const { return obstacles_; }
  std::size_t size() const { return members_.size(); }
  // Pair i's members: (robot shape, robot shape) for self-collision, (robot shape, obstacle) for
  // robot–environment (Scenario::collision_pairs[i].self() tells which).
  const std::vector<std::pair<int, int>>& members(std::size_t i) const { return members_[i]; }

  // Closed-form distance of every pair, m (negative: penetration), given the bodies' world poses
  // (DataTpl<double>::oRi, oPi after forward kinematics). `out` is resized to size().
  void distances(const std::vector<Eigen::Matrix3d>& oR, const std::vector<Eigen::Vector3d>& oP,
                 std::vector<double>& out) const;

 private:
  const planner::Scenario* scenario_;
  std::vector<BodyShape> shapes_;
  std::vector<ObstacleShape> obstacles_;
  std::vector<std::vector<std::pair<int, int>>> members_;
};

}  // namespace mcpc::collision
