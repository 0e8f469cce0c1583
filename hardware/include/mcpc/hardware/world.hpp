// The world a simulated robot stands in: the scenario's obstacles (beside the floor, which every
// simulated world has) and its contact bodies, for the mock robot's geometry and its fall rule.
// Plain values, no dependency on the planner: app/scenario_world.hpp fills one from a scenario.
#pragma once

#include <array>
#include <cstdint>
#include <string>
#include <utility>
#include <vector>

namespace mcpc::hardware {

struct WorldObstacle {
  enum class Type : std::uint8_t { box, cylinder };
  std::string name;  // table, platform, desk, chair, ...
  Type type = Type::box;
  // box: full extents along its local x, y, z; cylinder: radius, length along local z, unused.
  std::array<double, 3> size{};
  std::array<double, 3> position_m{};                  // centre, world frame
  std::array<double, 4> orientation_wxyz{1, 0, 0, 0};  // local frame in the world
};

struct WorldContact {
  std::string name;  // the scenario's contact body (right_foot, right_hand, ...)
  std::string link;  // the URDF link it is fixed to
};

struct World {
  std::string source;  // the scenario file, for messages
  std::vector<WorldObstacle> obstacles;
  // The scenario's contact bodies in its `contacts:` order: bit i of an active-contact mask
  // (JointReference.active_contacts, HardwareBackend::set_active_contacts) is contacts[i].
  std::vector<WorldContact> contacts;
  // The posture the simulated robot starts in (joint name, rad), where it differs from
  // half-sitting: the scenario's initial posture (the kick's raised forearm, which a blend from
  // half-sitting could only reach through the table).
  std::vector<std::pair<std::string, double>> initial_joints;
};

}  // namespace mcpc::hardware
