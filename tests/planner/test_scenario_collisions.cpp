// The scenario's `collisions:` section (planner/scenario, docs/scenarios.md): pairs by link and
// obstacle with their safety distances, `self_collision: adjacent`, the phases where a pair
// touches (dropped, bound 0 in the interval before and after), every error; and the pairs resolved
// into primitives (collision::ScenarioPairs).
#include <gtest/gtest.h>

#include <cmath>
#include <set>
#include <string>
#include <utility>

#include "mcpc/collision/geometry.hpp"
#include "mcpc/collision/scenario_pairs.hpp"
#include "mcpc/model/algorithms.hpp"
#include "mcpc/model/error.hpp"
#include "mcpc/planner/scenario.hpp"

namespace mcpc::planner {
namespace {

const std::string kFile = MCPC_CONFIG_DIR "/scenarios/test.yaml";

// Standing, then the right foot steps onto a 15 cm platform in front of it (phase 2), the right
// hand resting on a table in phase 1 only.
const std::string kBase = R"(name: collisions_test
robot: ../robots/hrp2/hrp2.yaml
contacts: [right_foot, left_foot, right_hand]
environment:
  - {name: floor, type: plane}
  - {name: platform, type: box, size: [0.4, 0.4, 0.15], position: [0.4, -0.095, 0.075]}
  - {name: table, type: box, size: [0.5, 0.5, 0.7], position: [0.3, -0.6, 0.35]}
  - {name: post, type: cylinder, radius: 0.05, length: 1.0, position: [1, 1, 0.5]}
placements:
  - {name: rf, body: right_foot, position: [0.00949, -0.095, 0]}
  - {name: lf, body: left_foot, position: [0.00949, 0.095, 0]}
  - {name: hand, body: right_hand, position: [0.3, -0.5, 0.7], rpy: [3.14159265, 0, 0]}
  - {name: rf_up, body: right_foot, position: [0.4, -0.095, 0.15]}
phases:
  - placements: [rf, lf]
  - placements: [lf, hand]
  - placements: [rf_up, lf]
collisions:
  self_collision: adjacent
  self:
    - {links: [RARM_LINK5, LARM_LINK5], with: [CHEST_LINK1], safety_distance: 0.03}
  environment:
    - {links: [RLEG_LINK5, RLEG_LINK3, RARM_LINK5], obstacles: [floor, platform, table], safety_distance: 0.02}
)";

std::string edited(const std::string& from, const std::string& to) {
  std::string text = kBase;
  const auto at = text.find(from);
  EXPECT_NE(at, std::string::npos) << from;
  if (at != std::string::npos) text.replace(at, from.size(), to);
  return text;
}

std::string error_of(const std::string& text) {
  try {
    load_scenario_text(text, kFile);
  } catch (const model::ConfigError& error) {
    return error.what();
  }
  ADD_FAILURE() << "no ConfigError for:\n" << text;
  return {};
}

const CollisionPair& find(const Scenario& s, const std::string& link, const std::string& other) {
  for (const CollisionPair& p : s.collision_pairs)
    if ((p.link == link && p.other == other) || (p.link == other && p.other == link)) return p;
  ADD_FAILURE() << "no pair " << link << " - " << other;
  return s.collision_pairs.front();
}

TEST(ScenarioCollisions, AdjacentGivesEveryBodyPairButParentChildAndExcluded) {
  const Scenario s = load_scenario_text(kBase, kFile);
  const model::Model& m = s.robot.model;
  // The shape-level self pairs of the robot (collision::self_collision_pairs) grouped by body pair
  // are exactly the scenario's self pairs.
  const auto shapes = collision::body_shapes(m);
  std::set<std::pair<int, int>> expected;
  for (const auto& pair : collision::self_collision_pairs(s.robot, shapes)) {
    const int a = shapes[static_cast<std::size_t>(pair.a)].body;
    const int b = shapes[static_cast<std::size_t>(pair.b)].body;
    expected.insert({std::min(a, b), std::max(a, b)});
  }
  std::set<std::pair<int, int>> got;
  int self = 0;
  for (const CollisionPair& p : s.collision_pairs) {
    if (!p.self()) continue;
    ++self;
    got.insert({std::min(p.body, p.other_body), std::max(p.body, p.other_body)});
    EXPECT_NE(m.bodies[static_cast<std::size_t>(std::max(p.body, p.other_body))].parent,
              std::min(p.body, p.other_body))
        << p.link << " - " << p.other;
  }
  EXPECT_EQ(got, expected);
  EXPECT_EQ(self, static_cast<int>(expected.size())) << "each body pair once";
  // Defaults from the robot, the listed ones their own.
  EXPECT_DOUBLE_EQ(find(s, "RLEG_LINK3", "LLEG_LINK3").safety_distance_m,
                   s.robot.self_collision_safety_distance);
  EXPECT_DOUBLE_EQ(find(s, "RARM_LINK5", "CHEST_LINK1").safety_distance_m, 0.03);
  EXPECT_DOUBLE_EQ(find(s, "LARM_LINK5", "CHEST_LINK1").safety_distance_m, 0.03);
}

TEST(ScenarioCollisions, EnvironmentPairsAndTheirTouchingPhases) {
  const Scenario s = load_scenario_text(kBase, kFile);
  int environment = 0;
  for (const CollisionPair& p : s.collision_pairs) environment += p.self() ? 0 : 1;
  EXPECT_EQ(environment, 9);
  const CollisionPair& foot_floor = find(s, "RLEG_LINK5", "floor");
  const CollisionPair& foot_platform = find(s, "RLEG_LINK5", "platform");
  const CollisionPair& shin_platform = find(s, "RLEG_LINK3", "platform");
  const CollisionPair& hand_table = find(s, "RARM_LINK5", "table");
  EXPECT_EQ(foot_floor.touching, (std::vector<bool>{true, false, false}));
  EXPECT_EQ(foot_platform.touching, (std::vector<bool>{false, false, true}));
  EXPECT_EQ(shin_platform.touching, (std::vector<bool>{false, false, false}));
  EXPECT_EQ(hand_table.touching, (std::vector<bool>{false, true, false}));
  EXPECT_DOUBLE_EQ(foot_floor.safety_distance_m, 0.02);
  // Bounds: not checked while touching; 0 in the first interval after the contact is broken and
  // in the last one before it is made; the safety distance elsewhere.
  const int k = 6;
  EXPECT_TRUE(std::isnan(collision_bound(foot_floor, 0, 0.5, k)));
  EXPECT_EQ(collision_bound(foot_floor, 1, 0.1, k), 0.0);
  EXPECT_EQ(collision_bound(foot_floor, 1, 0.5, k), 0.02);
  EXPECT_EQ(collision_bound(foot_platform, 1, 0.9, k), 0.0);
  EXPECT_EQ(collision_bound(foot_platform, 1, 0.5, k), 0.02);
  EXPECT_EQ(collision_bound(foot_floor, 2, 0.1, k), 0.02);
  EXPECT_EQ(collision_bound(hand_table, 0, 0.9, k), 0.0);
  EXPECT_EQ(collision_bound(hand_table, 2, 0.1, k), 0.0);
  EXPECT_EQ(collision_bound(hand_table, 2, 0.5, k), 0.02);
}

TEST(ScenarioCollisions, NoSectionNoPairs) {
  const std::string text = kBase.substr(0, kBase.find("collisions:"));
  const Scenario s = load_scenario_text(text, kFile);
  EXPECT_TRUE(s.collision_pairs.empty());
}

TEST(ScenarioCollisions, ErrorsNameTheEntry) {
  EXPECT_NE(error_of(edited("with: [CHEST_LINK1]", "with: [CHEST_LNK1]"))
                .find("self[0].with[0]: unknown link 'CHEST_LNK1'"),
            std::string::npos);
  EXPECT_NE(error_of(edited("with: [CHEST_LINK1]", "with: [RLEG_LINK0]"))
                .find("link 'RLEG_LINK0' has no collision primitives"),
            std::string::npos);
  EXPECT_NE(error_of(edited("obstacles: [floor, platform, table]", "obstacles: [floor, chair]"))
                .find("environment[0].obstacles[1]: unknown obstacle 'chair' (the environment's "
                      "obstacles: floor, platform, table, post)"),
            std::string::npos);
  EXPECT_NE(error_of(edited("obstacles: [floor, platform, table]", "obstacles: [post]"))
                .find("obstacle 'post' is a cylinder"),
            std::string::npos);
  EXPECT_NE(error_of(edited("{links: [RARM_LINK5, LARM_LINK5], with: [CHEST_LINK1]",
                            "{links: [RLEG_LINK2], with: [RLEG_LINK3]"))
                .find("are parent and child"),
            std::string::npos);
  EXPECT_NE(error_of(edited("{links: [RARM_LINK5, LARM_LINK5], with: [CHEST_LINK1]",
                            "{links: [RLEG_LINK3], with: [RLEG_LINK5]"))
                .find("excluded in the robot YAML"),
            std::string::npos);
  EXPECT_NE(error_of(edited("self_collision: adjacent", "self_collision: all"))
                .find("unknown self_collision 'all'"),
            std::string::npos);
  EXPECT_NE(error_of(edited("safety_distance: 0.02", "safety_distance: -0.02"))
                .find("safety_distance must be >= 0"),
            std::string::npos);
  EXPECT_NE(error_of(edited("self_collision: adjacent", "self_colision: adjacent"))
                .find("unknown key 'self_colision'"),
            std::string::npos);
}

// The pairs resolved into primitives: in half-sitting the foot's two boxes touch the floor
// (distance 0: the sole plate's bottom face lies on it), the shin is its height above the floor
// minus its radius, and a link pair's distance is the smallest over its members.
TEST(ScenarioCollisions, ResolvedPairsGiveTheClosedFormDistances) {
  const Scenario s = load_scenario_text(kBase, kFile);
  const collision::ScenarioPairs pairs(s);
  ASSERT_EQ(pairs.size(), s.collision_pairs.size());
  model::Data data(s.robot.model);
  model::forward_kinematics<double>(s.robot.model, data, s.robot.half_sitting_base,
                                    s.robot.half_sitting);
  std::vector<double> d;
  pairs.distances(data.oRi, data.oPi, d);
  std::size_t foot_floor = 0, shin_floor = 0;
  for (std::size_t i = 0; i < s.collision_pairs.size(); ++i) {
    if (s.collision_pairs[i].link == "RLEG_LINK5" && s.collision_pairs[i].other == "floor")
      foot_floor = i;
    if (s.collision_pairs[i].link == "RLEG_LINK3" && s.collision_pairs[i].other == "floor")
      shin_floor = i;
  }
  EXPECT_EQ(pairs.members(foot_floor).size(), 2u) << "sole plate and ankle block";
  // 0 up to the generator's rounding of the ankle-to-sole height to 1e-6 m.
  EXPECT_NEAR(d[foot_floor], 0.0, 1e-6);
  // The shank capsule's lowest point is the ankle's sphere: the ankle is 0.104998 m above the
  // flat sole, the capsule's radius 0.05 m.
  EXPECT_NEAR(d[shin_floor], 0.104998 - 0.05, 1e-6);
}

}  // namespace
}  // namespace mcpc::planner
