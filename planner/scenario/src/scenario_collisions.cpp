#include "scenario_collisions.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <string>
#include <utility>
#include <vector>

#include "mcpc/model/spatial.hpp"

namespace mcpc::planner {
namespace {

using model::config::Node;

// A contact point this close to an obstacle's surface (m) at its placement's target touches it.
constexpr double kTouchDistance_m = 0.01;

// Signed distance of a world point to a box or plane obstacle (negative inside).
double point_obstacle_distance(const Obstacle& obstacle, const Eigen::Vector3d& x) {
  const Eigen::Vector3d local = obstacle.R_world.transpose() * (x - obstacle.p_world);
  if (obstacle.type == ObstacleType::plane) return local.z();
  const Eigen::Vector3d half = 0.5 * obstacle.size;
  const Eigen::Vector3d outside = (local.cwiseAbs() - half).cwiseMax(0.0);
  if (outside.squaredNorm() > 0.0) return outside.norm();
  return -(half - local.cwiseAbs()).minCoeff();
}

// Bodies carrying collision primitives.
std::vector<int> shaped_bodies(const model::Model& model) {
  std::vector<int> bodies;
  for (const auto& shape : model.shapes) {
    if (std::find(bodies.begin(), bodies.end(), shape.body) == bodies.end())
      bodies.push_back(shape.body);
  }
  std::sort(bodies.begin(), bodies.end());
  return bodies;
}

struct LinkRef {
  std::string name;
  int body = -1;
};

// A list of links (`all`: every link with collision primitives), each checked.
std::vector<LinkRef> links_of(const Node& node, const model::Model& model) {
  const std::vector<int> shaped = shaped_bodies(model);
  std::vector<LinkRef> out;
  if (node.is_scalar()) {
    if (node.as<std::string>() != "all") node.fail("a list of links, or `all`");
    for (const int b : shaped)
      out.push_back({model.bodies[static_cast<std::size_t>(b)].link_name, b});
    return out;
  }
  const std::vector<Node> items = node.items();
  if (items.empty()) node.fail("an empty list of links");
  for (const Node& item : items) {
    const std::string name = item.as<std::string>();
    const int frame = model.frame_index(name);
    if (frame < 0) item.fail("unknown link '" + name + "'");
    const int body = model.frames[static_cast<std::size_t>(frame)].body;
    if (std::find(shaped.begin(), shaped.end(), body) == shaped.end())
      item.fail("link '" + name + "' has no collision primitives (nor has its body '" +
                model.bodies[static_cast<std::size_t>(body)].link_name + "')");
    out.push_back({name, body});
  }
  return out;
}

std::vector<int> obstacles_of(const Node& node, const Scenario& scenario) {
  std::vector<int> out;
  const auto check = [&](int o, const Node& where) {
    const Obstacle& obstacle = scenario.obstacles[static_cast<std::size_t>(o)];
    if (obstacle.type == ObstacleType::cylinder)
      where.fail("obstacle '" + obstacle.name +
                 "' is a cylinder: collision pairs take boxes and planes (closed-form distances)");
    out.push_back(o);
  };
  if (node.is_scalar()) {
    if (node.as<std::string>() != "all") node.fail("a list of obstacles, or `all`");
    if (scenario.obstacles.empty()) node.fail("`all`, but the scenario has no obstacles");
    for (std::size_t o = 0; o < scenario.obstacles.size(); ++o) check(static_cast<int>(o), node);
    return out;
  }
  const std::vector<Node> items = node.items();
  if (items.empty()) node.fail("an empty list of obstacles");
  for (const Node& item : items) {
    const std::string name = item.as<std::string>();
    int found = -1;
    for (std::size_t o = 0; o < scenario.obstacles.size(); ++o)
      if (scenario.obstacles[o].name == name) found = static_cast<int>(o);
    if (found < 0) {
      std::string names;
      for (const auto& o : scenario.obstacles) names += (names.empty() ? "" : ", ") + o.name;
      item.fail("unknown obstacle '" + name +
                "' (the environment's obstacles: " + (names.empty() ? "none" : names) + ")");
    }
    check(found, item);
  }
  return out;
}

double safety_of(const Node& entry, double fallback) {
  const auto node = entry.optional("safety_distance");
  if (!node) return fallback;
  const double value = node->as<double>();
  if (!(value >= 0.0)) node->fail("safety_distance must be >= 0 (m)");
  return value;
}

bool adjacent(const model::Model& model, int a, int b) {
  return model.bodies[static_cast<std::size_t>(b)].parent == a ||
         model.bodies[static_cast<std::size_t>(a)].parent == b;
}

bool excluded(const model::Robot& robot, int a, int b) {
  const model::Model& model = robot.model;
  for (const auto& [first, second] : robot.self_collision_exclude) {
    const int x = model.frames[static_cast<std::size_t>(model.require_frame(first))].body;
    const int y = model.frames[static_cast<std::size_t>(model.require_frame(second))].body;
    if ((x == a && y == b) || (x == b && y == a)) return true;
  }
  return false;
}

// Adds or updates the self pair of bodies (a, b).
void put_self_pair(std::vector<CollisionPair>& pairs, const LinkRef& a, const LinkRef& b,
                   double safety) {
  for (CollisionPair& pair : pairs) {
    if ((pair.body == a.body && pair.other_body == b.body) ||
        (pair.body == b.body && pair.other_body == a.body)) {
      pair.safety_distance_m = safety;
      return;
    }
  }
  CollisionPair pair;
  pair.link = a.name;
  pair.other = b.name;
  pair.body = a.body;
  pair.other_body = b.body;
  pair.safety_distance_m = safety;
  pairs.push_back(pair);
}

// Contact points of placement p at its target, in the world.
std::vector<Eigen::Vector3d> target_points(const Scenario& scenario, const Placement& placement) {
  const model::Model& model = scenario.robot.model;
  const ContactBody& body = scenario.contacts[static_cast<std::size_t>(placement.body)];
  const model::Frame& frame = model.frames[static_cast<std::size_t>(body.frame)];
  const Eigen::Matrix3d R =
      model::rpy_to_matrix(placement.target(roll), placement.target(pitch), placement.target(yaw));
  std::vector<Eigen::Vector3d> out;
  for (const int point : body.points) {
    const model::Frame& f = model.frames[static_cast<std::size_t>(point)];
    const Eigen::Vector3d in_frame =
        frame.body_R_frame.transpose() * (f.body_p_frame - frame.body_p_frame);
    out.push_back(R * in_frame + placement.target.head<3>());
  }
  return out;
}

}  // namespace

double collision_bound(const CollisionPair& pair, int phase, double tau, int intervals_per_phase) {
  const int phases = static_cast<int>(pair.touching.size());
  const auto touching = [&](int k) {
    return k >= 0 && k < phases && pair.touching[static_cast<std::size_t>(k)];
  };
  if (touching(phase)) return std::numeric_limits<double>::quiet_NaN();
  const double interval = 1.0 / intervals_per_phase;
  if ((touching(phase - 1) && tau <= interval) || (touching(phase + 1) && tau >= 1.0 - interval))
    return 0.0;
  return pair.safety_distance_m;
}

void read_collisions(const std::optional<Node>& section, Scenario& scenario) {
  if (!section) return;
  const Node& node = *section;
  node.expect_keys({"self_collision", "self_safety_distance", "self", "environment"});
  const model::Robot& robot = scenario.robot;
  const model::Model& model = robot.model;
  std::vector<CollisionPair> self_pairs, environment_pairs;

  double default_self = robot.self_collision_safety_distance;
  if (const auto self_node = node.optional("self_safety_distance")) {
    default_self = self_node->as<double>();
    if (!(default_self >= 0.0)) self_node->fail("self_safety_distance must be >= 0 (m)");
  }
  if (const auto mode = node.optional("self_collision")) {
    const std::string value = mode->as<std::string>();
    if (value == "adjacent") {
      const std::vector<int> shaped = shaped_bodies(model);
      for (std::size_t i = 0; i < shaped.size(); ++i) {
        for (std::size_t j = i + 1; j < shaped.size(); ++j) {
          const int a = shaped[i], b = shaped[j];
          if (adjacent(model, a, b) || excluded(robot, a, b)) continue;
          put_self_pair(self_pairs, {model.bodies[static_cast<std::size_t>(a)].link_name, a},
                        {model.bodies[static_cast<std::size_t>(b)].link_name, b}, default_self);
        }
      }
    } else if (value != "none") {
      mode->fail("unknown self_collision '" + value +
                 "', expected adjacent (every pair of links except parent and child and the "
                 "robot's self_collision_exclude) or none (only the pairs listed under self)");
    }
  }
  if (const auto entries = node.optional("self")) {
    for (const Node& entry : entries->items()) {
      entry.expect_keys({"links", "with", "safety_distance"});
      const std::vector<LinkRef> links = links_of(entry.require("links"), model);
      const auto with_node = entry.optional("with");
      const std::vector<LinkRef> with = with_node ? links_of(*with_node, model) : links;
      const double safety = safety_of(entry, default_self);
      for (std::size_t i = 0; i < links.size(); ++i) {
        for (std::size_t j = 0; j < with.size(); ++j) {
          const LinkRef &a = links[i], &b = with[j];
          if (a.body == b.body) {
            if (!with_node) continue;  // a link with itself, within one list
            entry.fail("links '" + a.name + "' and '" + b.name + "' are one body");
          }
          if (!with_node && j < i) continue;  // each unordered pair once
          if (adjacent(model, a.body, b.body))
            entry.fail("links '" + a.name + "' and '" + b.name +
                       "' are parent and child: their primitives meet at the joint");
          if (excluded(robot, a.body, b.body))
            entry.fail("links '" + a.name + "' and '" + b.name +
                       "' are excluded in the robot YAML (self_collision_exclude): they always "
                       "overlap");
          put_self_pair(self_pairs, a, b, safety);
        }
      }
    }
  }
  if (const auto entries = node.optional("environment")) {
    for (const Node& entry : entries->items()) {
      entry.expect_keys({"links", "obstacles", "safety_distance"});
      const std::vector<LinkRef> links = links_of(entry.require("links"), model);
      const std::vector<int> obstacles = obstacles_of(entry.require("obstacles"), scenario);
      const double safety = safety_of(entry, 0.0);
      for (const LinkRef& link : links) {
        for (const int o : obstacles) {
          auto existing = std::find_if(
              environment_pairs.begin(), environment_pairs.end(),
              [&](const CollisionPair& p) { return p.body == link.body && p.obstacle == o; });
          if (existing != environment_pairs.end()) {
            existing->safety_distance_m = safety;
            continue;
          }
          CollisionPair pair;
          pair.link = link.name;
          pair.other = scenario.obstacles[static_cast<std::size_t>(o)].name;
          pair.body = link.body;
          pair.obstacle = o;
          pair.safety_distance_m = safety;
          environment_pairs.push_back(pair);
        }
      }
    }
  }
  // Touching phases of the robot–environment pairs: an active placement of a contact body on the
  // pair's link body whose contact points lie on the obstacle.
  const std::size_t phases = scenario.phases.size();
  for (CollisionPair& pair : environment_pairs) {
    pair.touching.assign(phases, false);
    const Obstacle& obstacle = scenario.obstacles[static_cast<std::size_t>(pair.obstacle)];
    for (std::size_t k = 0; k < phases; ++k) {
      for (const int p : scenario.phases[k].placements) {
        const Placement& placement = scenario.placements[static_cast<std::size_t>(p)];
        const ContactBody& body = scenario.contacts[static_cast<std::size_t>(placement.body)];
        if (model.frames[static_cast<std::size_t>(body.frame)].body != pair.body) continue;
        for (const Eigen::Vector3d& x : target_points(scenario, placement)) {
          if (std::abs(point_obstacle_distance(obstacle, x)) <= kTouchDistance_m)
            pair.touching[k] = true;
        }
      }
    }
  }
  for (CollisionPair& pair : self_pairs) pair.touching.assign(phases, false);
  scenario.collision_pairs = std::move(self_pairs);
  scenario.collision_pairs.insert(scenario.collision_pairs.end(), environment_pairs.begin(),
                                  environment_pairs.end());
}

}  // namespace mcpc::planner
