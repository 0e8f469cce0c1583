// The mock's world from a scenario: obstacles that collide, the fall rule with the phase's active
// contacts, and the push.
#include <gtest/gtest.h>

#include <cmath>
#include <memory>

#include "mcpc/hardware/mock/mujoco_robot.hpp"
#include "mcpc/hardware/motion.hpp"
#include "mcpc/model/algorithms.hpp"
#include "mcpc/model/robot.hpp"
#include "mock_rig.hpp"

namespace mcpc::hardware::mock {
namespace {

const std::string kRobot = std::string(MCPC_CONFIG_DIR) + "/robots/hrp2/hrp2.yaml";

MockOptions options(const World& world) {
  MockOptions o = load_mock_options(std::string(MCPC_CONFIG_DIR) + "/hardware/mock.yaml");
  o.noise.enabled = false;
  o.crane_release_after_s = 1.2;
  o.world = world;
  return o;
}

World feet_and_right_hand() {
  World w;
  w.source = "test";
  w.contacts = {
      {"right_foot", "RLEG_LINK5"}, {"left_foot", "LLEG_LINK5"}, {"right_hand", "RARM_LINK5"}};
  return w;
}

using Rig = test::MockRig;

// Half-sitting: the right palm hangs at about (0.03, -0.32, 0.61). A box 3 cm under it, beside
// the right foot; the robot squats (slow_squat.csv) until the hand presses on it with 60 N, then
// holds. Returns the rig after 1 s of holding.
std::unique_ptr<Rig> hand_on_box(std::uint32_t active, double unplanned_force_n,
                                 double grace_s = 0.1) {
  World world = feet_and_right_hand();
  MockOptions probe = options(world);
  const MujocoRobot robot(probe);
  const auto palm = robot.ground_truth().feet[2].position;
  WorldObstacle box;
  box.name = "box";
  box.size = {0.2, 0.2, palm[2] - 0.03};
  box.position_m = {palm[0], palm[1], box.size[2] / 2};
  world.obstacles.push_back(box);
  MockOptions o = options(world);
  o.unplanned_contact_force_n = unplanned_force_n;
  o.unplanned_contact_grace_s = grace_s;
  auto rig = std::make_unique<Rig>(o);
  rig->backend->set_active_contacts(active);
  EXPECT_EQ(rig->run(3.0), Result::ok);  // ramp, crane, rest
  EXPECT_EQ(rig->backend->ground_truth().feet[2].force_world[2], 0.0) << "the hand is clear";
  const Motion squat = load_motion(std::string(MCPC_CONFIG_DIR) + "/motions/slow_squat.csv",
                                   rig->iface->joint_names());
  const std::vector<double> hold = rig->command.position_rad;
  double t = 0.0;
  while (t < 3.0 && rig->backend->ground_truth().feet[2].force_world[2] < 60.0) {
    rig->command.position_rad = hold;
    sample_motion(squat, t, rig->command.position_rad, rig->command.velocity_rad_s,
                  rig->command.torque_ff_nm);
    EXPECT_EQ(rig->cycle(), Result::ok);
    t += rig->iface->period_s();
  }
  std::fill(rig->command.velocity_rad_s.begin(), rig->command.velocity_rad_s.end(), 0.0);
  EXPECT_EQ(rig->run(1.0), Result::ok);
  return rig;
}

TEST(MockWorld, TheHandRestsOnABoxAndCarriesForceWhereItsPhaseSaysSo) {
  const auto rig = hand_on_box(0b111u, 100.0);
  const GroundTruth& truth = rig->backend->ground_truth();
  EXPECT_TRUE(truth.feet[2].in_contact);
  EXPECT_GT(truth.feet[2].force_world[2], 20.0) << "the box holds part of the robot up";
  EXPECT_FALSE(truth.other_contact);
  EXPECT_FALSE(truth.fallen) << truth.fall_reason;
}

TEST(MockWorld, AHandPressingWhereItsPhaseHasNoneIsAFall) {
  const auto rig = hand_on_box(0b011u, 20.0);
  const GroundTruth& truth = rig->backend->ground_truth();
  EXPECT_GT(truth.feet[2].force_world[2], 20.0);
  EXPECT_TRUE(truth.fallen);
  EXPECT_NE(truth.fall_reason.find("right_hand"), std::string::npos) << truth.fall_reason;
  EXPECT_TRUE(rig->backend->fallen());
}

// The same press (about 1 s) within a longer grace: a contact body that touches down a little
// before its phase (a foot landing early) is not a fall.
TEST(MockWorld, AnUnplannedPressShorterThanTheGraceIsNoFall) {
  const auto rig = hand_on_box(0b011u, 20.0, 5.0);
  const GroundTruth& truth = rig->backend->ground_truth();
  EXPECT_GT(truth.feet[2].force_world[2], 20.0);
  EXPECT_FALSE(truth.fallen) << truth.fall_reason;
}

TEST(MockWorld, AShinOnAnObstacleIsAFall) {
  // A block 1 cm in front of the right shank (RLEG_LINK3, a capsule of radius 0.05 m around its
  // axis, centred 0.15 m below the knee); once the crane is gone, a long push forward brings the
  // shin onto it: a link that is no contact body touching the world.
  const model::Robot robot = model::load_robot(kRobot);
  model::Data data(robot.model);
  model::forward_kinematics(robot.model, data, robot.half_sitting_base,
                            Eigen::VectorXd(robot.half_sitting));
  Eigen::Matrix3d R;
  Eigen::Vector3d p;
  model::frame_pose(robot.model, data, robot.model.frame_index("RLEG_LINK3"), R, p);
  const Eigen::Vector3d shin = p + R * Eigen::Vector3d(0, 0, -0.15) + Eigen::Vector3d(0.08, 0, 0);
  World world = feet_and_right_hand();
  WorldObstacle box;
  box.name = "block";
  box.size = {0.04, 0.1, 0.1};
  box.position_m = {shin.x(), shin.y(), shin.z()};
  world.obstacles.push_back(box);
  Rig rig(options(world));
  ASSERT_EQ(rig.run(3.0), Result::ok);
  EXPECT_FALSE(rig.backend->ground_truth().other_contact);
  EXPECT_FALSE(rig.backend->fallen()) << rig.backend->ground_truth().fall_reason;
  ASSERT_EQ(rig.backend->push_base({150.0, 0.0, 0.0}, 0.6), Result::ok);
  for (int k = 0; k < 200 && !rig.backend->fallen(); ++k) static_cast<void>(rig.cycle());
  EXPECT_TRUE(rig.backend->fallen());
  EXPECT_NE(rig.backend->ground_truth().fall_reason.find("RLEG_LINK3"), std::string::npos)
      << rig.backend->ground_truth().fall_reason;
}

TEST(MockWorld, AnObstacleOfBadSizeIsRefusedByName) {
  World world = feet_and_right_hand();
  WorldObstacle box;
  box.name = "flat";
  box.size = {0.2, 0.0, 0.1};
  world.obstacles.push_back(box);
  try {
    MujocoRobot robot(options(world));
    FAIL() << "accepted";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("'flat'"), std::string::npos) << e.what();
  }
}

TEST(MockWorld, APushMovesTheBaseAlongItsDirection) {
  // 60 N for 0.1 s on 58.5 kg: 0.10 m/s of momentum, which the stance resists: the base must
  // reach at least a third of it in the pushed direction and none of it across.
  Rig rig(options(feet_and_right_hand()));
  ASSERT_EQ(rig.run(3.0), Result::ok);
  const auto before = rig.backend->ground_truth().base_linear_velocity;
  EXPECT_TRUE(rig.backend->ready_for_motion());
  ASSERT_EQ(rig.backend->push_base({0.0, -60.0, 0.0}, 0.1), Result::ok);
  double vy_min = 0.0;
  for (int k = 0; k < 30; ++k) {
    ASSERT_EQ(rig.cycle(), Result::ok);
    vy_min = std::min(vy_min, rig.backend->ground_truth().base_linear_velocity[1]);
    if (k < 19) {
      EXPECT_NEAR(rig.backend->ground_truth().push_force_n, k < 19 ? 60.0 : 0.0, 1e-9) << k;
    }
  }
  EXPECT_LT(vy_min - before[1], -0.1 / 3);
  EXPECT_EQ(rig.backend->ground_truth().push_force_n, 0.0);
  EXPECT_EQ(rig.backend->push_base({std::nan(""), 0.0, 0.0}, 0.1), Result::invalid_command);
}

}  // namespace
}  // namespace mcpc::hardware::mock
