// The mock's world from a shipped scenario (app/scenario_world.hpp): the kick's table, its
// contact bodies and its initial posture (the right forearm raised over the table).
#include <gtest/gtest.h>

#include <memory>

#include "mcpc/hardware/mock/mujoco_robot.hpp"
#include "scenario_world.hpp"

namespace mcpc::hardware::mock {
namespace {

TEST(ScenarioWorld, TheKickStandsBesideItsTableWithTheHandAboveIt) {
  const planner::Scenario scenario =
      planner::load_scenario(std::string(MCPC_CONFIG_DIR) + "/scenarios/kick_hand_on_table.yaml");
  const World world = app::world_from_scenario(scenario);
  ASSERT_EQ(world.obstacles.size(), 1u);  // the floor is the simulated world's own
  EXPECT_EQ(world.obstacles[0].name, "table");
  EXPECT_EQ(world.obstacles[0].size, (std::array<double, 3>{0.52, 0.56, 0.70}));
  EXPECT_EQ(world.obstacles[0].position_m, (std::array<double, 3>{0.34, -0.52, 0.35}));
  ASSERT_EQ(world.contacts.size(), 3u);
  EXPECT_EQ(world.contacts[2].name, "right_hand");
  EXPECT_EQ(world.contacts[2].link, "RARM_LINK5");
  ASSERT_EQ(world.initial_joints.size(), 1u);
  EXPECT_EQ(world.initial_joints[0].first, "RARM_JOINT3");
  EXPECT_EQ(world.initial_joints[0].second, -1.3);

  MockOptions o = load_mock_options(std::string(MCPC_CONFIG_DIR) + "/hardware/mock.yaml");
  o.world = world;
  o.crane_release_after_s = 1.2;
  auto backend = std::make_unique<MockBackend>(o);
  MockBackend* mock = backend.get();
  SafetyConfig safety = mock->robot().servo_map().safety;
  safety.servo_on_ramp_s = 1.0;
  const auto gains = mock->robot().gains();
  HardwareInterface hw(std::move(backend), safety);
  hw.set_gains(gains);
  hw.configure();
  JointState state = hw.make_state();
  (void)hw.wait_for_period();
  ASSERT_EQ(hw.read(state), Result::ok);
  // One period after reset, servos still off: it has sagged by a fraction of a milliradian.
  EXPECT_NEAR(state.position_rad[19], -1.3, 1e-3) << hw.joint_names()[19];
  ASSERT_EQ(hw.activate(), Result::ok);
  JointCommand command = hw.make_command();
  command.position_rad = state.position_rad;
  mock->set_active_contacts(0b011u);  // phase 0: both feet
  for (int k = 0; k < 800; ++k) {     // ramp, crane, 1.6 s standing
    (void)hw.wait_for_period();
    ASSERT_EQ(hw.read(state), Result::ok) << k;
    ASSERT_EQ(hw.write(command), Result::ok) << k;
  }
  const GroundTruth& truth = mock->ground_truth();
  EXPECT_FALSE(truth.fallen) << truth.fall_reason;
  EXPECT_FALSE(truth.other_contact);
  // The palm over the table's top (0.70 m), clear of it: the plan's start.
  EXPECT_GT(truth.feet[2].position[2], 0.70);
  EXPECT_FALSE(truth.feet[2].in_contact);
  EXPECT_GT(truth.feet[2].position[0], 0.08);  // over the table, not beside it
}

}  // namespace
}  // namespace mcpc::hardware::mock
