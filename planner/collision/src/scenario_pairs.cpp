#include "mcpc/collision/scenario_pairs.hpp"

#include <algorithm>
#include <limits>
#include <stdexcept>

namespace mcpc::collision {

ObstacleShape obstacle_shape(const planner::Obstacle& obstacle) {
  ObstacleShape out;
  out.placement.R = obstacle.R_world;
  out.placement.p = obstacle.p_world;
  switch (obstacle.type) {
    case planner::ObstacleType::box:
      out.shape = Shape::box(obstacle.size);
      break;
    case planner::ObstacleType::plane:
      out.shape = Shape::plane();
      break;
    case planner::ObstacleType::cylinder:
      throw std::invalid_argument("obstacle '" + obstacle.name +
                                  "' is a cylinder: no closed-form distance (use a box)");
  }
  return out;
}

ScenarioPairs::ScenarioPairs(const planner::Scenario& scenario)
    : scenario_(&scenario), shapes_(body_shapes(scenario.robot.model)) {
  obstacles_.resize(scenario.obstacles.size(), ObstacleShape{Shape::plane(), {}});
  for (const planner::CollisionPair& pair : scenario.collision_pairs) {
    if (!pair.self()) {
      obstacles_[static_cast<std::size_t>(pair.obstacle)] =
          obstacle_shape(scenario.obstacles[static_cast<std::size_t>(pair.obstacle)]);
    }
    std::vector<std::pair<int, int>> members;
    for (std::size_t i = 0; i < shapes_.size(); ++i) {
      if (shapes_[i].body != pair.body) continue;
      if (!pair.self()) {
        members.emplace_back(static_cast<int>(i), pair.obstacle);
        continue;
      }
      for (std::size_t j = 0; j < shapes_.size(); ++j)
        if (shapes_[j].body == pair.other_body)
          members.emplace_back(static_cast<int>(i), static_cast<int>(j));
    }
    members_.push_back(std::move(members));
  }
}

void ScenarioPairs::distances(const std::vector<Eigen::Matrix3d>& oR,
                              const std::vector<Eigen::Vector3d>& oP,
                              std::vector<double>& out) const {
  out.assign(members_.size(), std::numeric_limits<double>::infinity());
  const auto placed = [&](int shape) {
    const BodyShape& s = shapes_[static_cast<std::size_t>(shape)];
    const auto b = static_cast<std::size_t>(s.body);
    return place(s, oR[b], oP[b]);
  };
  for (std::size_t i = 0; i < members_.size(); ++i) {
    const bool self = scenario_->collision_pairs[i].self();
    for (const auto& [a, b] : members_[i]) {
      const BodyShape& sa = shapes_[static_cast<std::size_t>(a)];
      const Proximity<double> r =
          self ? signed_distance(sa.shape, placed(a), shapes_[static_cast<std::size_t>(b)].shape,
                                 placed(b))
               : signed_distance(sa.shape, placed(a), obstacles_[static_cast<std::size_t>(b)].shape,
                                 obstacles_[static_cast<std::size_t>(b)].placement);
      out[i] = std::min(out[i], r.distance);
    }
  }
}

}  // namespace mcpc::collision
