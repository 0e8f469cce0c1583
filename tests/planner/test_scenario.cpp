// Scenario files: the shipped ones load; every error names the file, the line, the field path and
// what was expected; scenario-defined contacts become model frames at the right place.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cmath>

#include <Eigen/Dense>
#include <algorithm>
#include <filesystem>
#include <string>

#include "mcpc/model/algorithms.hpp"
#include "mcpc/model/config.hpp"
#include "mcpc/model/error.hpp"
#include "mcpc/planner/scenario.hpp"

namespace {

using mcpc::model::ConfigError;
using namespace mcpc::planner;
using ::testing::HasSubstr;

const std::string kScenarios = std::string(MCPC_CONFIG_DIR) + "/scenarios";
// A file name beside the shipped scenarios, so `robot:` resolves the same way.
const std::string kFile = kScenarios + "/test.yaml";

const std::string kBase = R"(name: test
robot: ../robots/hrp2/hrp2.yaml
contacts: [right_foot, left_foot]
placements:
  - {name: rf, body: right_foot, position: [0.00949, -0.095, 0]}
  - {name: lf, body: left_foot, position: [0.00949, 0.095, 0]}
phases:
  - placements: [rf, lf]
  - placements: [lf]
)";

// kBase with `from` replaced by `to` (which must occur).
std::string edited(const std::string& from, const std::string& to, std::string text = kBase) {
  const auto at = text.find(from);
  EXPECT_NE(at, std::string::npos) << from;
  if (at != std::string::npos) text.replace(at, from.size(), to);
  return text;
}

std::string error_of(const std::string& text) {
  try {
    load_scenario_text(text, kFile);
  } catch (const ConfigError& error) {
    return error.what();
  }
  ADD_FAILURE() << "no ConfigError for:\n" << text;
  return {};
}

int free_joints(const Scenario& s) {
  int count = 0;
  for (const bool locked : s.locked) count += locked ? 0 : 1;
  return count;
}

TEST(Scenario, BaseReadsWithDefaults) {
  const Scenario s = load_scenario_text(kBase, kFile);
  EXPECT_EQ(s.name, "test");
  EXPECT_EQ(s.text, kBase);
  EXPECT_EQ(s.joint_count(), 30);
  EXPECT_EQ(s.coordinate_count(), 36);
  EXPECT_EQ(s.initial_joints, s.robot.half_sitting);
  EXPECT_EQ(free_joints(s), 30);
  ASSERT_EQ(s.contacts.size(), 2u);
  EXPECT_EQ(s.contacts[0].name, "right_foot");
  EXPECT_EQ(s.contacts[0].points.size(), 4u);
  EXPECT_TRUE(s.contacts[0].planar);
  EXPECT_DOUBLE_EQ(s.contacts[0].friction, 0.7);
  ASSERT_EQ(s.placements.size(), 2u);
  EXPECT_DOUBLE_EQ(s.placements[0].friction, 0.7);  // the body's
  EXPECT_EQ(s.placements[0].kappa, (std::array<bool, 6>{true, true, true, true, true, true}));
  EXPECT_DOUBLE_EQ(s.cost.torque, 1e-2);
  EXPECT_DOUBLE_EQ(s.cost.jerk, 1e-5);
  EXPECT_DOUBLE_EQ(s.cost.time, 4.0);
  EXPECT_DOUBLE_EQ(s.cost.posture, 1e-3);
  EXPECT_DOUBLE_EQ(s.cost.final_posture, 1.0);
  EXPECT_DOUBLE_EQ(s.max_swing_height_m, 0.1);
  EXPECT_EQ(s.final_joints, s.initial_joints);  // the final-posture cost's target
  EXPECT_EQ(std::count(s.final_imposed.begin(), s.final_imposed.end(), true), 0);
  EXPECT_DOUBLE_EQ(s.position_tolerance_m, 1e-3);
  EXPECT_DOUBLE_EQ(s.orientation_tolerance_rad, 1e-2);
  EXPECT_EQ(s.discretisation, Discretisation::taylor);
  EXPECT_EQ(s.hessian, Hessian::limited_memory);
  EXPECT_EQ(s.taylor_order, 5);
  ASSERT_EQ(s.phases.size(), 2u);
  EXPECT_DOUBLE_EQ(s.phases[0].duration_min_s, 0.3);
  EXPECT_DOUBLE_EQ(s.phases[0].duration_max_s, 5.0);
  EXPECT_DOUBLE_EQ(s.phases[0].duration_initial_s, 1.0);
}

TEST(Scenario, PhaseRunsAndActive) {
  const Scenario s = load_scenario_text(kBase, kFile);
  EXPECT_EQ(s.placements[0].first_phase, 0);
  EXPECT_EQ(s.placements[0].last_phase, 0);
  EXPECT_EQ(s.placements[1].first_phase, 0);
  EXPECT_EQ(s.placements[1].last_phase, 1);
  EXPECT_TRUE(s.active(0, 0));
  EXPECT_FALSE(s.active(0, 1));
  EXPECT_TRUE(s.active(1, 0));
  EXPECT_TRUE(s.active(1, 1));
  EXPECT_EQ(s.phases[1].placements, std::vector<int>{1});
}

TEST(Scenario, ShippedScenariosLoad) {
  struct Expected {
    const char* file;
    int free_joints, phases, placements, contacts;
  };
  for (const Expected& e :
       {Expected{"stand_both_feet.yaml", 12, 1, 2, 2}, Expected{"weight_shift.yaml", 12, 2, 2, 2},
        Expected{"walk_4_steps.yaml", 12, 9, 6, 2},
        Expected{"kick_hand_on_table.yaml", 21, 5, 4, 3}}) {
    SCOPED_TRACE(e.file);
    const Scenario s = load_scenario(kScenarios + "/" + e.file);
    EXPECT_EQ(free_joints(s), e.free_joints);
    EXPECT_EQ(static_cast<int>(s.phases.size()), e.phases);
    EXPECT_EQ(static_cast<int>(s.placements.size()), e.placements);
    EXPECT_EQ(static_cast<int>(s.contacts.size()), e.contacts);
    EXPECT_FALSE(s.text.empty());
  }
  // Every shipped file is in the list above.
  int files = 0;
  for (const auto& entry : std::filesystem::directory_iterator(kScenarios)) {
    files += entry.path().extension() == ".yaml" ? 1 : 0;
  }
  EXPECT_EQ(files, 4);
}

// The initial posture puts every imposed placement's points on its target (half-sitting, base
// as in the robot file): the shipped targets are the model's, not guesses.
TEST(Scenario, ShippedFootTargetsMatchHalfSitting) {
  for (const char* file : {"weight_shift.yaml", "walk_4_steps.yaml", "kick_hand_on_table.yaml"}) {
    SCOPED_TRACE(file);
    const Scenario s = load_scenario(kScenarios + "/" + file);
    mcpc::model::Data data(s.robot.model);
    mcpc::model::forward_kinematics(s.robot.model, data, s.robot.half_sitting_base,
                                    s.initial_joints);
    for (const Placement& p : s.placements) {
      if (p.first_phase != 0) continue;
      Eigen::Matrix3d R;
      Eigen::Vector3d position;
      mcpc::model::frame_pose(s.robot.model, data, s.contacts[p.body].frame, R, position);
      EXPECT_LT((position - p.target.head<3>()).norm(), 1e-4) << p.name;
      EXPECT_LT((R - Eigen::Matrix3d::Identity()).norm(), 1e-6) << p.name;
    }
  }
}

TEST(Scenario, KickHandPlacementIsPartlyFree) {
  const Scenario s = load_scenario(kScenarios + "/kick_hand_on_table.yaml");
  const Placement& hand = s.placements[2];
  EXPECT_EQ(hand.name, "right_hand_on_table");
  EXPECT_EQ(hand.kappa, (std::array<bool, 6>{false, false, true, true, true, false}));
  EXPECT_EQ(hand.first_phase, 1);
  EXPECT_EQ(hand.last_phase, 3);
  EXPECT_FALSE(s.contacts[hand.body].planar);
  ASSERT_EQ(s.obstacles.size(), 2u);
  EXPECT_EQ(s.obstacles[1].type, ObstacleType::box);
  // The hand's target is on the table's top face.
  EXPECT_NEAR(s.obstacles[1].p_world.z() + 0.5 * s.obstacles[1].size.z(), hand.target(pz), 1e-12);
}

// The hand's target (and its orientation: the hand frame's z axis vertical) is reachable by the
// right arm alone from the initial posture, the legs, chest and base in half-sitting: damped least
// squares over the 7 arm joints within their limits converges to it.
TEST(Scenario, KickHandTargetIsReachableFromHalfSitting) {
  const Scenario s = load_scenario(kScenarios + "/kick_hand_on_table.yaml");
  const auto& model = s.robot.model;
  const Placement& hand = s.placements[2];
  const int frame = s.contacts[hand.body].frame;
  std::vector<int> arm;
  for (int k = 0; k < 7; ++k) arm.push_back(model.joint_index("RARM_JOINT" + std::to_string(k)));
  mcpc::model::Data data(model);
  Eigen::VectorXd q = s.initial_joints;
  Eigen::MatrixXd J(6, model.velocity_dimension());
  double error_norm = 1.0;
  for (int iteration = 0; iteration < 200 && error_norm > 1e-9; ++iteration) {
    mcpc::model::forward_kinematics(model, data, s.robot.half_sitting_base, q);
    Eigen::Matrix3d R;
    Eigen::Vector3d p;
    mcpc::model::frame_pose(model, data, frame, R, p);
    mcpc::model::frame_jacobian(model, data, frame, J);
    // Position error and the tilt of the frame's z axis from the world's (roll and pitch).
    Eigen::Matrix<double, 5, 1> error;
    error.head<3>() = hand.target.head<3>() - p;
    error.tail<2>() = R.col(2).cross(Eigen::Vector3d::UnitZ()).head<2>();
    error_norm = error.norm();
    Eigen::Matrix<double, 5, 7> A;
    for (int k = 0; k < 7; ++k) {
      A.block<3, 1>(0, k) = J.block<3, 1>(0, 6 + arm[k]);
      A.block<2, 1>(3, k) = J.block<2, 1>(3, 6 + arm[k]);
    }
    const Eigen::Matrix<double, 5, 5> AAt =
        A * A.transpose() + 1e-4 * Eigen::Matrix<double, 5, 5>::Identity();
    const Eigen::Matrix<double, 7, 1> step = A.transpose() * AAt.ldlt().solve(error);
    for (int k = 0; k < 7; ++k) {
      const auto& limit = model.limits[arm[k]];
      q(arm[k]) = std::clamp(q(arm[k]) + 0.5 * step(k), limit.position_min, limit.position_max);
    }
  }
  EXPECT_LT(error_norm, 1e-6);
}

// In the initial posture the hand is over the table's top, higher than its swing clearance there
// by more than the allowance the swing rows need to count the table from phase 0's first interval
// (docs/planner.md): it never has to pass the table's side, which height bounds cannot forbid.
TEST(Scenario, KickHandStartsOverTheTableAboveItsClearance) {
  const Scenario s = load_scenario(kScenarios + "/kick_hand_on_table.yaml");
  const auto& model = s.robot.model;
  mcpc::model::Data data(model);
  mcpc::model::forward_kinematics(model, data, s.robot.half_sitting_base, s.initial_joints);
  const Obstacle& table = s.obstacles[1];
  const double top = table.p_world.z() + 0.5 * table.size.z();
  for (const int point : s.contacts[s.placements[2].body].points) {
    Eigen::Matrix3d R;
    Eigen::Vector3d p;
    mcpc::model::frame_pose(model, data, point, R, p);
    EXPECT_GT(p.x(), table.p_world.x() - 0.5 * table.size.x());
    EXPECT_LT(p.y(), table.p_world.y() + 0.5 * table.size.y());
    EXPECT_NEAR(s.ground_height(p), top, 1e-12);
    EXPECT_GT(p.z(), top + s.swing_clearance_m + 0.01);
  }
}

TEST(Scenario, OptionsLimitsLocksAndForces) {
  std::string text = kBase;
  text = edited("contacts: [right_foot, left_foot]",
                "contacts:\n  - right_foot\n  - {name: left_foot, max_normal_force: 150, "
                "friction: 0.4}",
                text);
  text += R"(initial_posture: {RLEG_JOINT3: 1.0}
limits:
  LLEG_JOINT3: {lower: 0.8, upper: 0.8}
  RLEG_JOINT0: {velocity: 2.5, effort: 90}
locked_joints: [HEAD_JOINT0]
cost: {torque: 0.1, jerk: 0, time: 1}
tolerances: {position: 0.002, orientation: 0.02}
swing_clearance: 0.05
discretisation: grid
taylor_order: 6
hessian: gauss-newton
ipopt:
  max_iter: 300
  tol: 1.0e-6
  mu_strategy: adaptive
  quoted: "12"
environment:
  - {name: floor, type: plane}
  - {name: post, type: cylinder, radius: 0.1, length: 1.0, position: [1, 0, 0.5], rpy: [0, 0, 1]}
)";
  const Scenario s = load_scenario_text(text, kFile);
  const int rleg3 = s.robot.model.joint_index("RLEG_JOINT3");
  const int lleg3 = s.robot.model.joint_index("LLEG_JOINT3");
  const int rleg0 = s.robot.model.joint_index("RLEG_JOINT0");
  const int head0 = s.robot.model.joint_index("HEAD_JOINT0");
  EXPECT_DOUBLE_EQ(s.initial_joints(rleg3), 1.0);
  EXPECT_DOUBLE_EQ(s.initial_joints(lleg3), 0.8);  // locked by lower == upper
  EXPECT_TRUE(s.locked[lleg3]);
  EXPECT_TRUE(s.locked[head0]);
  EXPECT_FALSE(s.locked[rleg3]);
  EXPECT_EQ(free_joints(s), 28);
  EXPECT_DOUBLE_EQ(s.robot.model.limits[rleg0].velocity_max, 2.5);
  EXPECT_DOUBLE_EQ(s.robot.model.limits[rleg0].effort_max, 90.0);
  EXPECT_DOUBLE_EQ(s.contacts[1].max_normal_force_N, 150.0);
  EXPECT_DOUBLE_EQ(s.contacts[1].friction, 0.4);
  EXPECT_DOUBLE_EQ(s.placements[1].friction, 0.4);
  EXPECT_DOUBLE_EQ(s.cost.torque, 0.1);
  EXPECT_DOUBLE_EQ(s.cost.jerk, 0.0);
  EXPECT_DOUBLE_EQ(s.position_tolerance_m, 0.002);
  EXPECT_DOUBLE_EQ(s.swing_clearance_m, 0.05);
  EXPECT_EQ(s.discretisation, Discretisation::grid);
  EXPECT_EQ(s.taylor_order, 6);
  EXPECT_EQ(s.hessian, Hessian::gauss_newton);
  ASSERT_EQ(s.solver_options.size(), 4u);
  EXPECT_EQ(s.solver_options[0].first, "max_iter");
  EXPECT_EQ(std::get<int>(s.solver_options[0].second), 300);
  EXPECT_DOUBLE_EQ(std::get<double>(s.solver_options[1].second), 1e-6);
  EXPECT_EQ(std::get<std::string>(s.solver_options[2].second), "adaptive");
  EXPECT_EQ(std::get<std::string>(s.solver_options[3].second), "12");
  ASSERT_EQ(s.obstacles.size(), 2u);
  EXPECT_EQ(s.obstacles[1].type, ObstacleType::cylinder);
  EXPECT_DOUBLE_EQ(s.obstacles[1].size(0), 0.1);
  EXPECT_NEAR(s.obstacles[1].R_world(1, 0), std::sin(1.0), 1e-12);
}

// A contact defined in the scenario: its points become frames <name>_<k> on the link, its body
// frame <name> at their centroid, and forward kinematics puts them where the link frame says.
TEST(Scenario, ScenarioContactFramesAreOnTheirLink) {
  std::string text = edited("contacts: [right_foot, left_foot]", R"(contacts:
  - right_foot
  - left_foot
  - name: right_knee
    link: RLEG_LINK3
    points: [[0.06, 0.03, 0.0], [0.06, -0.03, 0.0], [0.06, 0.0, -0.05]]
    friction: 0.6)");
  const Scenario s = load_scenario_text(text, kFile);
  ASSERT_EQ(s.contacts.size(), 3u);
  const ContactBody& knee = s.contacts[2];
  EXPECT_TRUE(knee.planar);  // 3 points: planar by default
  ASSERT_EQ(knee.points.size(), 3u);
  const auto& model = s.robot.model;
  EXPECT_EQ(model.frames[knee.frame].name, "right_knee");
  EXPECT_EQ(model.frames[knee.points[1]].name, "right_knee_1");
  mcpc::model::Data data(model);
  mcpc::model::forward_kinematics(model, data, s.robot.half_sitting_base, s.initial_joints);
  Eigen::Matrix3d oR_link, oR;
  Eigen::Vector3d oP_link, oP;
  mcpc::model::frame_pose(model, data, model.frame_index("RLEG_LINK3"), oR_link, oP_link);
  const Eigen::Vector3d link_points[3] = {
      {0.06, 0.03, 0.0}, {0.06, -0.03, 0.0}, {0.06, 0.0, -0.05}};
  for (int k = 0; k < 3; ++k) {
    mcpc::model::frame_pose(model, data, knee.points[k], oR, oP);
    EXPECT_LT((oP - (oR_link * link_points[k] + oP_link)).norm(), 1e-12) << k;
    EXPECT_LT((oR - oR_link).norm(), 1e-12);
  }
  mcpc::model::frame_pose(model, data, knee.frame, oR, oP);
  const Eigen::Vector3d centroid = (link_points[0] + link_points[1] + link_points[2]) / 3.0;
  EXPECT_LT((oP - (oR_link * centroid + oP_link)).norm(), 1e-12);
}

// The full example of docs/scenarios.md is a valid scenario (read as if it sat beside the shipped
// ones, as its relative robot path assumes).
TEST(Scenario, DocumentationExampleLoads) {
  const std::string doc =
      mcpc::model::config::read_text_file(std::string(MCPC_CONFIG_DIR) + "/../docs/scenarios.md");
  const auto section = doc.find("## A full example");
  ASSERT_NE(section, std::string::npos);
  const auto begin = doc.find("```yaml\n", section);
  ASSERT_NE(begin, std::string::npos);
  const auto end = doc.find("```", begin + 8);
  ASSERT_NE(end, std::string::npos);
  const Scenario s = load_scenario_text(doc.substr(begin + 8, end - begin - 8), kFile);
  EXPECT_EQ(s.name, "example");
  EXPECT_EQ(s.contacts.size(), 4u);
  EXPECT_EQ(s.phases.size(), 3u);
  EXPECT_DOUBLE_EQ(s.contacts[1].max_normal_force_N, 60.0);
}

TEST(Scenario, RegularisationSwingHeightAndFinalPosture) {
  const Scenario s =
      load_scenario_text(kBase +
                             "cost: {posture: 0.5, final_posture: 2}\nmax_swing_height: 0.15\n"
                             "initial_posture: {RARM_JOINT3: -1.0}\n"
                             "final_posture: {RLEG_JOINT3: 0.6, RARM_JOINT0: 0.1}\n",
                         kFile);
  EXPECT_DOUBLE_EQ(s.cost.posture, 0.5);
  EXPECT_DOUBLE_EQ(s.cost.final_posture, 2.0);
  EXPECT_DOUBLE_EQ(s.max_swing_height_m, 0.15);
  const auto& m = s.robot.model;
  for (int j = 0; j < s.joint_count(); ++j) {
    const std::string& name = m.bodies[static_cast<std::size_t>(j + 1)].joint_name;
    const bool named = name == "RLEG_JOINT3" || name == "RARM_JOINT0";
    EXPECT_EQ(s.final_imposed[static_cast<std::size_t>(j)], named) << name;
    // Not named: the cost pulls toward the initial posture (RARM_JOINT3 at -1 included).
    const double expected = name == "RLEG_JOINT3"   ? 0.6
                            : name == "RARM_JOINT0" ? 0.1
                                                    : s.initial_joints(j);
    EXPECT_DOUBLE_EQ(s.final_joints(j), expected) << name;
  }
  // half_sitting imposes every free joint at half-sitting; locked joints keep their value.
  const Scenario h =
      load_scenario_text(kBase +
                             "initial_posture: {RARM_JOINT3: -1.0}\nlocked_joints: [RARM_JOINT3]\n"
                             "final_posture: half_sitting\n",
                         kFile);
  for (int j = 0; j < h.joint_count(); ++j) {
    EXPECT_EQ(h.final_imposed[static_cast<std::size_t>(j)], !h.locked[static_cast<std::size_t>(j)]);
    EXPECT_DOUBLE_EQ(h.final_joints(j), h.locked[static_cast<std::size_t>(j)]
                                            ? h.initial_joints(j)
                                            : h.robot.half_sitting(j));
  }
}

TEST(Scenario, ShippedScenariosBoundTheSwingAndEndNearTheStart) {
  for (const char* name : {"walk_4_steps", "kick_hand_on_table", "weight_shift"}) {
    const Scenario s = load_scenario(kScenarios + "/" + name + ".yaml");
    EXPECT_LE(s.max_swing_height_m, 0.12) << name;
    EXPECT_GT(s.cost.final_posture, 0.0) << name;
    EXPECT_GT(s.cost.posture, 0.0) << name;
  }
}

TEST(ScenarioErrors, MissingFile) {
  try {
    load_scenario(kScenarios + "/no_such_scenario.yaml");
    FAIL();
  } catch (const ConfigError& error) {
    EXPECT_THAT(error.what(), HasSubstr("no_such_scenario.yaml: no such file"));
  }
}

TEST(ScenarioErrors, MissingRobot) {
  // The message names what the path resolved to and the scenario file it is relative to.
  const std::string error = error_of(edited("../robots/hrp2/hrp2.yaml", "robots/hrp2.yaml"));
  EXPECT_THAT(error, HasSubstr(kFile + ":2: robot: the robot 'robots/hrp2.yaml' resolves to " +
                               kScenarios + "/robots/hrp2.yaml, no such file"));
  EXPECT_THAT(error, HasSubstr("resolved against the scenario file's directory (" + kFile + ")"));
}

TEST(ScenarioErrors, AnglesBeyondTwoPiAreProbablyDegrees) {
  EXPECT_THAT(error_of(edited("position: [0.00949, 0.095, 0]}",
                              "position: [0.00949, 0.095, 0], rpy: [0, 0, 90]}")),
              HasSubstr(":6: placements[1].rpy: yaw 90 is beyond 2π: angles are in radians "
                        "(degrees? 90° is 1.5708 rad)"));
  EXPECT_THAT(error_of(kBase + "environment:\n  - {name: ramp, type: plane, rpy: [0, -10, 0]}\n"),
              HasSubstr("environment[0].rpy: pitch -10 is beyond 2π"));
  EXPECT_THAT(error_of(kBase + "initial_posture: {RARM_JOINT0: 30}\n"),
              HasSubstr("initial_posture.RARM_JOINT0: RARM_JOINT0 30 is beyond 2π"));
  // 2π itself and everything within reads.
  EXPECT_NO_THROW(
      load_scenario_text(edited("position: [0.00949, 0.095, 0]}",
                                "position: [0.00949, 0.095, 0], rpy: [0, 0, 6.283185307179586]}"),
                         kFile));
}

TEST(ScenarioErrors, PlacementInsideAnObstacle) {
  // A foot 5 cm into a box on the floor: refused, naming the placement and the obstacle.
  const std::string box =
      "environment:\n  - {name: floor, type: plane}\n"
      "  - {name: crate, type: box, size: [0.4, 0.4, 0.2], position: [0, 0.1, "
      "0.1]}\n";
  const std::string sunk = edited("[0.00949, 0.095, 0]", "[0.00949, 0.095, 0.15]", kBase + box);
  const std::string error = error_of(sunk);
  EXPECT_THAT(error, HasSubstr(":6: placements[1]: the placement 'lf' puts its contact point"));
  EXPECT_THAT(error, HasSubstr("m inside the obstacle 'crate' (environment[1]): a contact rests on "
                               "a surface, not in it"));
  // Below the floor plane.
  EXPECT_THAT(error_of(edited("[0.00949, -0.095, 0]", "[0.00949, -0.095, -0.05]",
                              kBase + "environment:\n  - {name: floor, type: plane}\n")),
              HasSubstr("the placement 'rf' puts its contact point 0 at"));
  // On top of the box (its surface, within the position tolerance) is fine.
  EXPECT_NO_THROW(load_scenario_text(
      edited("[0.00949, 0.095, 0]", "[0.00949, 0.095, 0.2005]", kBase + box), kFile));
}

TEST(ScenarioErrors, UnknownKeysAnywhere) {
  EXPECT_EQ(error_of(kBase + "swing_clearence: 0.1\n"),
            kFile +
                ":10: unknown key 'swing_clearence' (expected one of: name, description, "
                "robot, initial_posture, locked_joints, limits, contacts, environment, "
                "placements, phases, cost, tolerances, swing_clearance, max_swing_height, "
                "final_posture, discretisation, taylor_order, hessian, ipopt, collisions)");
  EXPECT_THAT(error_of(edited("  - placements: [lf]", "  - placements: [lf]\n    duraton: 1")),
              HasSubstr(kFile + ":10: phases[1]: unknown key 'duraton'"));
  EXPECT_THAT(error_of(edited("body: right_foot,", "bdy: right_foot,")),
              HasSubstr(kFile + ":5: placements[0]: unknown key 'bdy'"));
  EXPECT_THAT(error_of(kBase + "cost: {torque: 1, jerc: 2}\n"),
              HasSubstr(":10: cost: unknown key 'jerc' (expected one of: torque, jerk, time, "
                        "posture, final_posture)"));
}

TEST(ScenarioErrors, WrongTypes) {
  EXPECT_EQ(error_of(edited("[0.00949, -0.095, 0]", "[0.00949, left, 0]")),
            kFile + ":5: placements[0].position[1]: expected a number, got 'left'");
  EXPECT_THAT(error_of(kBase + "taylor_order: five\n"),
              HasSubstr(":10: taylor_order: expected an integer, got 'five'"));
  EXPECT_THAT(error_of(kBase + "phases2: 1\n"), HasSubstr("unknown key 'phases2'"));
  EXPECT_THAT(error_of(edited("  - placements: [lf]", "  - placements: lf")),
              HasSubstr(":9: phases[1].placements: expected a list, got 'lf'"));
}

TEST(ScenarioErrors, UnknownBodyFrameJointPlacement) {
  EXPECT_THAT(error_of(edited("body: right_foot,", "body: rigth_foot,")),
              HasSubstr(":5: placements[0].body: unknown contact body 'rigth_foot' (the "
                        "scenario's contacts: right_foot, left_foot)"));
  EXPECT_THAT(error_of(edited("[right_foot, left_foot]", "[right_foot, left_foot, nose]")),
              HasSubstr(":3: contacts[2]: unknown contact body 'nose'"));
  EXPECT_THAT(error_of(edited("[right_foot, left_foot]",
                              "[right_foot, left_foot, {name: x, link: NOSE, points: [[0,0,0]]}]")),
              HasSubstr(":3: contacts[2].link: unknown link 'NOSE'"));
  EXPECT_THAT(error_of(kBase + "locked_joints: [HEAD_JOINT0, NECK]\n"),
              HasSubstr(":10: locked_joints[1]: unknown joint 'NECK'"));
  EXPECT_THAT(error_of(kBase + "limits:\n  KNEE: {lower: 0}\n"),
              HasSubstr(":11: limits.KNEE: unknown joint 'KNEE'"));
  EXPECT_THAT(error_of(kBase + "initial_posture: {RLEG_JOINT9: 0}\n"),
              HasSubstr(":10: initial_posture.RLEG_JOINT9: unknown joint 'RLEG_JOINT9'"));
  EXPECT_THAT(error_of(kBase + "initial_posture: crouching\n"),
              HasSubstr(":10: initial_posture: unknown posture 'crouching'"));
  EXPECT_EQ(error_of(edited("  - placements: [lf]", "  - placements: [lf, rh]")),
            kFile + ":9: phases[1].placements[1]: unknown placement 'rh' (the scenario's: rf, lf)");
}

TEST(ScenarioErrors, ContactPointOffItsBody) {
  EXPECT_THAT(
      error_of(edited("[right_foot, left_foot]",
                      "[right_foot, left_foot, {name: x, link: RARM_LINK5, points: [[0, 0, 0], "
                      "[0, 0, -0.9]]}]")),
      HasSubstr(":3: contacts[2].points[1]: contact point off its body"));
}

TEST(ScenarioErrors, PlanarContactNeedsThreeNonCollinearPoints) {
  EXPECT_THAT(error_of(edited("[right_foot, left_foot]",
                              "[right_foot, left_foot, {name: x, link: RARM_LINK5, type: planar, "
                              "points: [[0, 0, 0], [0, 0, -0.05], [0, 0, -0.1]]}]")),
              HasSubstr("contacts[2].type: a planar contact needs at least 3 non-collinear"));
}

TEST(ScenarioErrors, PhaseWithNoSupport) {
  // Only a point contact (the right hand) in the second phase.
  std::string text = edited("[right_foot, left_foot]", "[right_foot, left_foot, right_hand]");
  text = edited("  - {name: lf,",
                "  - {name: rh, body: right_hand, position: [0.2, -0.3, 0.7]}\n"
                "  - {name: lf,",
                text);
  text = edited("  - placements: [lf]", "  - placements: [rf, lf, rh]\n  - placements: [rh]", text);
  EXPECT_THAT(error_of(text), HasSubstr(":11: phases[2].placements: a phase with no support"));
  EXPECT_THAT(error_of(edited("  - placements: [lf]", "  - placements: []")),
              HasSubstr(":9: phases[1].placements: a phase with no support"));
}

TEST(ScenarioErrors, KappaMask) {
  EXPECT_EQ(error_of(edited("position: [0.00949, 0.095, 0]}",
                            "position: [0.00949, 0.095, 0], kappa: [1, 1, 1, 1, 1]}")),
            kFile +
                ":6: placements[1].kappa: expected a κ mask of 6 entries of 0 or 1 (x, y, z, "
                "roll, pitch, yaw), got a list of 5");
  EXPECT_THAT(error_of(edited("position: [0.00949, 0.095, 0]}",
                              "position: [0.00949, 0.095, 0], kappa: [1, 1, 2, 1, 1, 1]}")),
              HasSubstr(":6: placements[1].kappa[2]: a κ entry is 0 (free) or 1 (imposed)"));
}

// Ranges of free placement components (`bounds:`), read and refused where they make no sense.
TEST(Scenario, FreeComponentsTakeTheirBounds) {
  const Scenario s =
      load_scenario_text(edited("position: [0.00949, 0.095, 0]}",
                                "position: [0.00949, 0.095, 0], kappa: [0, 0, 1, 1, 1, 1], "
                                "bounds: {x: [-0.05, 0.1], y: [0.05, 0.2]}}"),
                         kFile);
  const Placement& lf = s.placements[1];
  EXPECT_DOUBLE_EQ(lf.free_lower(px), -0.05);
  EXPECT_DOUBLE_EQ(lf.free_upper(px), 0.1);
  EXPECT_DOUBLE_EQ(lf.free_lower(py), 0.05);
  EXPECT_DOUBLE_EQ(lf.free_upper(py), 0.2);
  EXPECT_TRUE(std::isinf(lf.free_lower(pz)));
  EXPECT_TRUE(std::isinf(s.placements[0].free_upper(px)));
}

TEST(ScenarioErrors, FreeComponentBounds) {
  // kBase with the left foot's placement given `extra` (its κ mask and bounds).
  const auto lf_with = [](const std::string& extra) {
    return error_of(
        edited("position: [0.00949, 0.095, 0]}", "position: [0.00949, 0.095, 0], " + extra + "}"));
  };
  const std::string x_free = "kappa: [0, 1, 1, 1, 1, 1], ";
  EXPECT_THAT(lf_with("bounds: {x: [-0.1, 0.1]}"),
              HasSubstr(":6: placements[1].bounds.x: bounds on x, an imposed component (κ = 1)"));
  EXPECT_THAT(lf_with(x_free + "bounds: {x: [0.1, -0.1]}"),
              HasSubstr("placements[1].bounds.x: an empty range: min 0.1 is above max -0.1"));
  EXPECT_THAT(lf_with(x_free + "bounds: {x: [0.1, 0.2]}"),
              HasSubstr("placements[1].bounds.x: the placement's initial x 0.00949 lies outside"));
  EXPECT_THAT(lf_with(x_free + "bounds: {x: 0.1}"),
              HasSubstr("placements[1].bounds.x: expected a range [min, max]"));
  EXPECT_THAT(lf_with(x_free + "bounds: {width: [0, 1]}"), HasSubstr("width"));
}

TEST(ScenarioErrors, DurationRanges) {
  EXPECT_THAT(error_of(edited("  - placements: [lf]",
                              "  - placements: [lf]\n    duration: {min: 2, max: 1}")),
              HasSubstr(":10: phases[1].duration: an empty duration range: min 2"));
  EXPECT_THAT(error_of(edited("  - placements: [lf]",
                              "  - placements: [lf]\n    duration: {min: 1, max: 2, initial: 3}")),
              HasSubstr(":10: phases[1].duration.initial: the initial duration is outside"));
  EXPECT_THAT(error_of(edited("  - placements: [lf]",
                              "  - placements: [lf]\n    duration: {min: 0, max: 2}")),
              HasSubstr("phases[1].duration.min: min must be > 0"));
  // Only min given: the initial guess is clamped into the range.
  const Scenario s = load_scenario_text(
      edited("  - placements: [lf]", "  - placements: [lf]\n    duration: {min: 1.5}"), kFile);
  EXPECT_DOUBLE_EQ(s.phases[1].duration_initial_s, 1.5);
}

TEST(ScenarioErrors, PlacementRuns) {
  // rf in phases 0 and 2 but not 1.
  EXPECT_THAT(error_of(kBase + "  - placements: [rf, lf]\n"),
              HasSubstr(":10: phases[2].placements[0]: the placement 'rf' is active in phases "
                        "0..0 and again here"));
  EXPECT_THAT(error_of(edited("  - placements: [rf, lf]\n  - placements: [lf]\n",
                              "  - placements: [lf]\n")),
              HasSubstr(":5: placements[0]: the placement 'rf' is active in no phase"));
  EXPECT_THAT(error_of(edited("  - placements: [lf]", "  - placements: [lf, lf]")),
              HasSubstr("phases[1].placements[1]: the placement 'lf' is listed twice"));
  EXPECT_THAT(error_of(edited(
                  "  - {name: lf,",
                  "  - {name: rf2, body: right_foot, position: [0.2, -0.095, 0]}\n  - {name: lf,",
                  edited("  - placements: [lf]", "  - placements: [lf, rf, rf2]"))),
              HasSubstr("put the same body 'right_foot' in two places at once"));
  EXPECT_THAT(error_of(edited("  - {name: lf, body: left_foot", "  - {name: rf, body: left_foot")),
              HasSubstr(":6: placements[1].name: the placement 'rf' is given twice"));
}

TEST(ScenarioErrors, SettingsOutOfRange) {
  EXPECT_THAT(
      error_of(kBase + "taylor_order: 7\n"),
      HasSubstr(":10: taylor_order: taylor_order 7 is not compiled, expected one of 4, 5, 6"));
  EXPECT_THAT(error_of(kBase + "discretisation: collocation\n"),
              HasSubstr(":10: discretisation: unknown discretisation 'collocation'"));
  EXPECT_THAT(error_of(kBase + "hessian: exact\n"),
              HasSubstr(":10: hessian: unknown hessian 'exact', expected limited-memory, "
                        "gauss-newton or partitioned-quasi-newton"));
  EXPECT_THAT(error_of(kBase + "hessian: finite-difference\n"),
              HasSubstr(":10: hessian: hessian finite-difference is a measurement tool"));
  EXPECT_THAT(error_of(kBase + "ipopt:\n  hessian_approximation: exact\n"),
              HasSubstr(":11: ipopt.hessian_approximation: set the Hessian with the scenario's "
                        "`hessian`"));
  EXPECT_THAT(error_of(kBase + "ipopt:\n  linear_solver: ma57\n"),
              HasSubstr(":11: ipopt.linear_solver: the KKT systems' solver is chosen with `mcpc "
                        "plan --linear-solver`"));
  EXPECT_THAT(error_of(kBase + "max_swing_height: 0\n"),
              HasSubstr(":10: max_swing_height: max_swing_height must be > 0"));
  EXPECT_THAT(error_of(kBase + "swing_clearance: 0.05\nmax_swing_height: 0.04\n"),
              HasSubstr(":11: max_swing_height: max_swing_height 0.04 m is below swing_clearance "
                        "0.05 m"));
  EXPECT_THAT(error_of(kBase + "cost: {posture: -1}\n"),
              HasSubstr("cost.posture: posture must be >= 0"));
  EXPECT_THAT(error_of(kBase + "final_posture: standing\n"),
              HasSubstr(":10: final_posture: unknown final posture 'standing', expected "
                        "half_sitting, initial or a map"));
  EXPECT_THAT(error_of(kBase + "final_posture: {RLEG_JOINT3: -1}\n"),
              HasSubstr("final_posture.RLEG_JOINT3: final_posture puts RLEG_JOINT3 at -1 rad, "
                        "outside its limits"));
  EXPECT_THAT(error_of(kBase + "locked_joints: [RARM_JOINT0]\nfinal_posture: {RARM_JOINT0: 0.5}\n"),
              HasSubstr("final_posture puts the locked joint RARM_JOINT0 at 0.5 rad"));
  EXPECT_THAT(error_of(kBase + "final_posture: {NO_JOINT: 0}\n"), HasSubstr("NO_JOINT"));
  EXPECT_THAT(error_of(kBase + "tolerances: {position: -1}\n"),
              HasSubstr("tolerances.position: position must be > 0"));
  EXPECT_THAT(error_of(kBase + "limits:\n  RLEG_JOINT0: {lower: 1, upper: 0}\n"),
              HasSubstr(":11: limits.RLEG_JOINT0: lower is above upper"));
  EXPECT_THAT(
      error_of(kBase + "initial_posture: {RLEG_JOINT3: -1}\n"),
      HasSubstr("initial_posture: the initial posture puts RLEG_JOINT3 at -1 rad, outside"));
  // Locking does not hide an initial value outside the robot's limits.
  EXPECT_THAT(
      error_of(kBase + "initial_posture: {RLEG_JOINT3: -1}\nlocked_joints: [RLEG_JOINT3]\n"),
      HasSubstr("the initial posture puts RLEG_JOINT3 at -1 rad, outside its limits [0, "));
  EXPECT_THAT(
      error_of(kBase + "limits:\n  RLEG_JOINT0: {lower: 0.1}\n  RLEG_JOINT0: {upper: 0.2}\n"),
      HasSubstr(":12: limits: the key 'RLEG_JOINT0' is given twice"));
  EXPECT_THAT(error_of(kBase + "environment:\n  - {name: t, type: box, size: [1, 0, 1]}\n"),
              HasSubstr(":11: environment[0].size: a box's extents must be > 0"));
  EXPECT_THAT(error_of(kBase + "environment:\n  - {name: t, type: cone}\n"),
              HasSubstr("environment[0].type: unknown obstacle type 'cone'"));
  EXPECT_THAT(
      error_of(edited("[right_foot, left_foot]",
                      "[right_foot, {name: left_foot, link: LLEG_LINK5, points: [[0,0,0]]}]")),
      HasSubstr("contacts[1].name: 'left_foot' is a contact of the robot"));
  EXPECT_THAT(error_of(edited("[right_foot, left_foot]", "[right_foot, left_foot, left_foot]")),
              HasSubstr("contacts[2]: the contact 'left_foot' is given twice"));
}

}  // namespace
