// The mock robot: MuJoCo physics of the HRP-2-class model with joint PD servos, and the safety
// rules of HardwareInterface on this backend too.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <memory>

#include "can_rig.hpp"
#include "mcpc/hardware/backends.hpp"
#include "mcpc/hardware/mock/mujoco_robot.hpp"
#include "mcpc/rt/clock.hpp"

namespace mcpc::hardware::mock {
namespace {

MockOptions options() {
  return load_mock_options(std::string(MCPC_CONFIG_DIR) + "/hardware/mock.yaml");
}

struct MockRig {
  explicit MockRig(double ramp_s, double crane_release_after_s) {
    MockOptions o = options();
    o.crane_release_after_s = crane_release_after_s;
    auto b = std::make_unique<MockBackend>(o);
    backend = b.get();
    SafetyConfig safety = b->robot().servo_map().safety;
    safety.servo_on_ramp_s = ramp_s;
    iface = std::make_unique<HardwareInterface>(std::move(b), safety);
    iface->set_gains(backend->robot().gains());
    iface->configure();
    state = iface->make_state();
    command = iface->make_command();
  }
  Result cycle() {
    (void)iface->wait_for_period();
    const Result r = iface->read(state);
    if (r != Result::ok || iface->state() != LifecycleState::active) return r;
    return iface->write(command);
  }
  void bring_up() {
    ASSERT_EQ(iface->wait_for_period(), Result::ok);
    ASSERT_EQ(iface->read(state), Result::ok);
    ASSERT_EQ(iface->activate(), Result::ok);
    command.position_rad = state.position_rad;
  }
  // Simulated seconds at the servo rate.
  Result run(double seconds) {
    const int cycles = static_cast<int>(seconds / iface->period_s());
    for (int i = 0; i < cycles; ++i) {
      const Result r = cycle();
      if (r != Result::ok) return r;
    }
    return Result::ok;
  }
  MockBackend* backend = nullptr;
  std::unique_ptr<HardwareInterface> iface;
  JointState state;
  JointCommand command;
};

TEST(MockRobot, BuildsFromTheProjectModel) {
  MujocoRobot robot(options());
  ASSERT_EQ(robot.joint_count(), 30u);
  EXPECT_EQ(robot.joint_names()[3], "RLEG_JOINT3");
  EXPECT_DOUBLE_EQ(robot.physics_dt_s(), 0.001);
  const auto& truth = robot.ground_truth();
  EXPECT_NEAR(truth.base_position[2], 0.6487, 1e-9);
  ASSERT_EQ(truth.feet.size(), 2u);
  EXPECT_TRUE(robot.crane_engaged());
  std::vector<double> q(30), v(30), tau(30);
  robot.joint_state(q, v, tau);
  const auto hs = hardware::testing::half_sitting();
  for (std::size_t j = 0; j < 30; ++j) EXPECT_NEAR(q[j], hs[j], 1e-9) << robot.joint_names()[j];
}

TEST(MockRobot, StandsInHalfSittingAfterTheCraneIsLowered) {
  MockRig rig(1.0, 1.5);
  rig.bring_up();
  ASSERT_EQ(rig.run(1.5), Result::ok)
      << rig.iface->alarms() << " joint " << rig.iface->first_bad_joint() << " t "
      << rig.backend->sim_time_s();
  EXPECT_DOUBLE_EQ(rig.iface->gain_ramp(), 1.0);
  ASSERT_EQ(rig.run(1.5), Result::ok) << rig.iface->alarms();  // crane lowered over 1 s
  const auto start = rig.backend->ground_truth();
  EXPECT_EQ(start.crane_force_n, 0.0);
  ASSERT_EQ(rig.run(3.0), Result::ok) << rig.iface->alarms();
  const auto& end = rig.backend->ground_truth();
  EXPECT_FALSE(end.fallen);
  const double drift = std::hypot(end.base_position[0] - start.base_position[0],
                                  end.base_position[1] - start.base_position[1]);
  EXPECT_LT(drift, 0.01);
  // The feet carry the robot's weight (58.5 kg, within 5 %).
  double fz = 0.0;
  for (const auto& foot : end.feet) {
    EXPECT_TRUE(foot.in_contact) << foot.name;
    fz += foot.force_world[2];
  }
  EXPECT_NEAR(fz, 58.5 * 9.81, 0.05 * 58.5 * 9.81);
  EXPECT_FALSE(end.other_contact);
}

TEST(MockRobot, ServoOnRampStartsFromZeroGainsAtTheMeasuredAngle) {
  MockRig rig(0.5, 10.0);
  rig.bring_up();
  const auto& targets = rig.backend->servo_targets();
  EXPECT_EQ(targets[3].kp, 0.0);
  EXPECT_NEAR(targets[3].position_rad, rig.state.position_rad[3], 1e-12);
  ASSERT_EQ(rig.run(0.25), Result::ok);
  EXPECT_GT(targets[3].kp, 0.3 * rig.backend->robot().gains()[3].kp);
  EXPECT_LT(targets[3].kp, 0.7 * rig.backend->robot().gains()[3].kp);
  ASSERT_EQ(rig.run(0.3), Result::ok);
  EXPECT_DOUBLE_EQ(targets[3].kp, rig.backend->robot().gains()[3].kp);
}

TEST(MockRobot, PositionLimitStopsTheServos) {
  MockRig rig(0.1, 10.0);
  rig.bring_up();
  ASSERT_EQ(rig.run(0.2), Result::ok);
  rig.command.position_rad[0] = rig.backend->limits()[0].position_max + 0.01;
  EXPECT_EQ(rig.iface->write(rig.command), Result::invalid_command);
  EXPECT_NE(rig.iface->alarms() & alarm_position_limit, 0u);
  EXPECT_EQ(rig.iface->state(), LifecycleState::error);
  for (int i = 0; i < 50; ++i) (void)rig.cycle();
  EXPECT_FALSE(rig.backend->servo_targets()[0].enabled) << "servos off after the hold";
  EXPECT_NE(rig.iface->alarms() & alarm_position_limit, 0u);
  EXPECT_EQ(rig.iface->clear_alarms(), Result::ok);
  EXPECT_EQ(rig.iface->state(), LifecycleState::inactive);
}

TEST(MockRobot, VelocityLimitOnCommandStep) {
  MockRig rig(0.1, 10.0);
  rig.bring_up();
  ASSERT_EQ(rig.run(0.2), Result::ok);
  rig.command.position_rad[16] += 0.1;  // 20 rad/s over one period
  EXPECT_EQ(rig.iface->write(rig.command), Result::invalid_command);
  EXPECT_NE(rig.iface->alarms() & alarm_velocity_limit, 0u);
}

TEST(MockRobot, TrackingErrorStopsTheServos) {
  MockRig rig(0.1, 10.0);
  rig.bring_up();
  ASSERT_EQ(rig.run(0.2), Result::ok);
  rig.backend->robot().disturb(18, 0.3);
  Result r = Result::ok;
  for (int i = 0; i < 3 && r == Result::ok; ++i) r = rig.cycle();
  EXPECT_NE(rig.iface->alarms() & alarm_tracking_error, 0u);
  EXPECT_EQ(rig.iface->first_bad_joint(), 18);
  EXPECT_EQ(rig.iface->state(), LifecycleState::error);
}

TEST(MockRobot, FrozenStateStreamIsStale) {
  MockRig rig(0.1, 10.0);
  rig.bring_up();
  ASSERT_EQ(rig.run(0.2), Result::ok);
  rig.backend->freeze_state(10);
  Result r = Result::ok;
  for (int i = 0; i < 6 && r == Result::ok; ++i) r = rig.cycle();
  EXPECT_EQ(r, Result::stale_state);
  EXPECT_NE(rig.iface->alarms() & alarm_stale_state, 0u);
}

TEST(MockRobot, BehindTheCanLayer) {
  // bridge side -> CAN backend -> socket pairs -> simulated drives -> MuJoCo physics.
  auto o = options();
  o.crane_release_after_s = 1e9;
  MujocoRobot robot(o);
  MujocoPlant plant(robot);
  auto config = hardware::testing::test_config(0.2);
  can::SimulatedBus bus = can::make_simulated_bus(config, &plant, robot.half_sitting());
  can::DriveSimulator& simulator = *bus.drives;
  HardwareInterface hw(std::move(bus.backend), config.safety);
  hw.set_gains(config.joint_gains());
  hw.configure();
  JointState state = hw.make_state();
  JointCommand command = hw.make_command();
  auto cycle = [&] {
    (void)hw.wait_for_period();
    simulator.process();
    const Result r = hw.read(state);
    simulator.process();
    return r;
  };
  for (int i = 0; i < 3; ++i) ASSERT_EQ(cycle(), Result::ok);
  ASSERT_EQ(hw.activate(), Result::ok);
  command.position_rad = state.position_rad;
  const double q0 = state.position_rad[16];
  for (int k = 0; k < 120; ++k) {
    ASSERT_EQ(cycle(), Result::ok) << hw.alarms();
    if (k > 50) command.position_rad[16] = q0 - 0.002 * (k - 50);  // raise the right arm
    ASSERT_EQ(hw.write(command), Result::ok) << hw.alarms();
  }
  EXPECT_NEAR(state.position_rad[16], command.position_rad[16], 0.03);
  EXPECT_LT(state.position_rad[16], q0 - 0.08);
  // Lower the crane: the robot stands on servos commanded through the CAN layer.
  robot.release_crane();
  for (int k = 0; k < 300; ++k) {
    ASSERT_EQ(cycle(), Result::ok) << hw.alarms();
    ASSERT_EQ(hw.write(command), Result::ok) << hw.alarms();
  }
  const auto& truth = robot.ground_truth();
  EXPECT_FALSE(robot.crane_engaged());
  EXPECT_FALSE(truth.fallen);
  double fz = 0.0;
  for (const auto& foot : truth.feet) fz += foot.force_world[2];
  EXPECT_NEAR(fz, 58.5 * 9.81, 0.05 * 58.5 * 9.81);
}

}  // namespace
}  // namespace mcpc::hardware::mock

namespace mcpc::hardware {
namespace {

TEST(Backends, ByName) {
  const auto names = backend_names();
  EXPECT_NE(std::find(names.begin(), names.end(), "mock"), names.end());
  EXPECT_THROW((void)make_backend("nope"), std::runtime_error);
  // "hrp2" opens real CAN sockets: on this kind of machine that fails with the reason.
  try {
    (void)make_backend("hrp2");
    GTEST_SKIP() << "CAN interfaces present: not opening them from a test";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("can0"), std::string::npos) << e.what();
  }
}

// The whole path the bridge drives with --backend hrp2-sim: CAN backend -> socket pairs ->
// drive simulator thread -> MuJoCo physics, in real time at 200 Hz.
TEST(Backends, SimulatedCanPathServoOn) {
  auto hw = make_interface("hrp2-sim");
  ASSERT_EQ(hw->state(), LifecycleState::inactive);
  JointState state = hw->make_state();
  JointCommand command = hw->make_command();
  Result r = Result::stale_state;
  for (int i = 0; i < 10 && r != Result::ok; ++i) {
    (void)hw->wait_for_period();
    r = hw->read(state);
  }
  ASSERT_EQ(r, Result::ok);
  EXPECT_NEAR(state.position_rad[3], 0.872665, 0.01);  // on the crane, servos still off
  ASSERT_EQ(hw->activate(), Result::ok);
  command.position_rad = state.position_rad;
  int ok = 0;
  for (int i = 0; i < 40; ++i) {
    (void)hw->wait_for_period();
    if (hw->read(state) == Result::ok && hw->write(command) == Result::ok) ++ok;
  }
  // On a loaded machine a late drive thread may cost a stale cycle; most cycles are clean.
  EXPECT_GT(ok, 20);
  EXPECT_GT(hw->stats().wake_latency.count, 0u);
}

// hrp2-sim: the mock's IMU and force sensors come over the CAN layer from the simulated sensor
// nodes (config/hardware/hrp2.yaml `sensors:`), quantised and with the mock's noise model.
TEST(Backends, SimulatedCanPathCarriesTheSensors) {
  auto hw = make_interface("hrp2-sim");
  ASSERT_NE(hw->sensors(), nullptr);
  ASSERT_EQ(hw->sensors()->force_sensors.size(), 4u);
  JointState state = hw->make_state();
  SensorState sensors = hw->make_sensor_state();
  int ok = 0;
  double g = 0.0;
  for (int i = 0; i < 20; ++i) {
    (void)hw->wait_for_period();
    (void)hw->read(state);
    if (hw->read_sensors(sensors) == Result::ok) {
      ++ok;
      const auto& a = sensors.imu.linear_acceleration_m_s2;
      g = std::sqrt(a[0] * a[0] + a[1] * a[1] + a[2] * a[2]);
    }
  }
  // On a loaded machine a late drive thread may cost a stale cycle; most cycles are clean.
  EXPECT_GT(ok, 10);
  // Hanging from the crane, at rest: the specific force is gravity (noise 0.03 m/s² per axis,
  // counts of 1e-3 m/s²).
  EXPECT_NEAR(g, 9.81, 0.2);
}

TEST(Backends, MockInRealTime) {
  auto hw = make_interface("mock");
  JointState state = hw->make_state();
  const std::int64_t begin = rt::monotonic_ns();
  for (int i = 0; i < 20; ++i) {
    (void)hw->wait_for_period();
    ASSERT_EQ(hw->read(state), Result::ok);
  }
  // 20 periods of 5 ms at absolute deadlines take at least 95 ms (not asserted as a timing
  // figure: a lower bound that only a non-sleeping loop would break).
  EXPECT_GE(rt::monotonic_ns() - begin, 95'000'000u);
}

}  // namespace
}  // namespace mcpc::hardware
