// The simulated robot's world from a scenario: its obstacles (the floor plane is every simulated
// world's own) and its contact bodies, for hardware::make_backend (mock, hrp2-sim).
#pragma once

#include <Eigen/Geometry>
#include <stdexcept>

#include "mcpc/hardware/world.hpp"
#include "mcpc/planner/scenario.hpp"

namespace mcpc::app {

inline hardware::World world_from_scenario(const planner::Scenario& scenario) {
  hardware::World world;
  world.source = scenario.file;
  for (const planner::Obstacle& o : scenario.obstacles) {
    if (o.type == planner::ObstacleType::plane) {
      // The floor is z = 0 in every simulated world; another plane cannot be simulated here.
      if (o.p_world.z() != 0.0 || !o.R_world.isIdentity(1e-12)) {
        throw std::runtime_error(scenario.file + ": obstacle '" + o.name +
                                 "': the simulated world has one plane, the floor z = 0");
      }
      continue;
    }
    hardware::WorldObstacle w;
    w.name = o.name;
    w.type = o.type == planner::ObstacleType::box ? hardware::WorldObstacle::Type::box
                                                  : hardware::WorldObstacle::Type::cylinder;
    w.size = {o.size.x(), o.size.y(), o.size.z()};
    w.position_m = {o.p_world.x(), o.p_world.y(), o.p_world.z()};
    const Eigen::Quaterniond q(o.R_world);
    w.orientation_wxyz = {q.w(), q.x(), q.y(), q.z()};
    world.obstacles.push_back(w);
  }
  for (const planner::ContactBody& c : scenario.contacts) {
    world.contacts.push_back({c.name, c.link});
  }
  const std::vector<std::string> names = scenario.robot.model.joint_names();
  for (std::size_t j = 0; j < names.size(); ++j) {
    const double q = scenario.initial_joints(static_cast<Eigen::Index>(j));
    if (q != scenario.robot.half_sitting(static_cast<Eigen::Index>(j))) {
      world.initial_joints.emplace_back(names[j], q);
    }
  }
  if (world.contacts.size() > 32) {
    throw std::runtime_error(scenario.file +
                             ": more than 32 contact bodies (the active-contact "
                             "mask has 32 bits)");
  }
  return world;
}

}  // namespace mcpc::app
