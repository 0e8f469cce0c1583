// The HRP-2 CAN backend end to end over socket pairs, with simulated CiA 402 drives: lifecycle,
// the safety rules of HardwareInterface, and every injected fault mapped to its alarm.
#include <dirent.h>
#include <fcntl.h>
#include <gtest/gtest.h>
#include <sys/resource.h>
#include <sys/socket.h>
#include <unistd.h>

#include <cmath>
#include <string>

#include "can_rig.hpp"

namespace mcpc::hardware {
namespace {

using can::DriveState;
using testing::CanRig;
using testing::half_sitting;
using testing::test_config;

std::string alarm_text(std::uint32_t alarms) {
  return "alarms=0x" + std::to_string(alarms);
}

TEST(CanBackend, LifecycleAndServoOnRamp) {
  CanRig rig(test_config(0.1));
  HardwareInterface& hw = *rig.iface;
  EXPECT_EQ(hw.state(), LifecycleState::inactive);
  EXPECT_EQ(hw.write(rig.command), Result::wrong_state);  // no commands before activate()
  // No state before the first SYNC: nothing to hold, so no servo-on.
  EXPECT_EQ(hw.read(rig.state), Result::stale_state);
  EXPECT_EQ(hw.activate(), Result::stale_state);
  EXPECT_EQ(hw.state(), LifecycleState::inactive) << "no alarm while inactive";
  for (int i = 0; i < 3; ++i) ASSERT_EQ(rig.cycle(), Result::ok);
  // States are readable while inactive: the drives report half-sitting.
  const auto q0 = half_sitting();
  for (std::size_t j = 0; j < q0.size(); ++j) EXPECT_NEAR(rig.state.position_rad[j], q0[j], 1e-5);
  EXPECT_EQ(rig.simulator->drive_state(0), DriveState::ready_to_switch_on);

  ASSERT_EQ(hw.activate(), Result::ok);
  EXPECT_EQ(hw.state(), LifecycleState::active);
  EXPECT_DOUBLE_EQ(hw.gain_ramp(), 0.0);
  rig.command.position_rad = rig.state.position_rad;
  // The enabling sequence takes a few cycles; the ramp has started from zero gains.
  double previous_kp = -1.0;
  for (int i = 0; i < 10; ++i) {
    ASSERT_EQ(rig.cycle_write(), Result::ok) << alarm_text(hw.alarms());
    const double kp = rig.simulator->targets()[3].kp;
    EXPECT_GE(kp, previous_kp);
    previous_kp = kp;
  }
  EXPECT_EQ(rig.simulator->drive_state(3), DriveState::operation_enabled);
  EXPECT_TRUE(rig.can_backend->all_enabled());
  EXPECT_LT(rig.simulator->targets()[3].kp, rig.config_.joints[3].gains.kp);
  // The command was the measured angle at servo-on.
  EXPECT_NEAR(rig.simulator->targets()[3].position_rad, q0[3], 1e-5);
  for (int i = 0; i < 30; ++i) ASSERT_EQ(rig.cycle_write(), Result::ok);
  EXPECT_DOUBLE_EQ(hw.gain_ramp(), 1.0);
  EXPECT_NEAR(rig.simulator->targets()[3].kp, rig.config_.joints[3].gains.kp, 1.0);
  EXPECT_NEAR(rig.simulator->targets()[3].kd, rig.config_.joints[3].gains.kd, 0.01);

  ASSERT_EQ(hw.deactivate(), Result::ok);
  EXPECT_EQ(hw.state(), LifecycleState::inactive);
  const int hold = static_cast<int>(rig.config_.stop_hold_s * rig.config_.rate_hz) + 3;
  for (int i = 0; i < hold; ++i) (void)rig.cycle();
  EXPECT_EQ(rig.simulator->drive_state(3), DriveState::ready_to_switch_on);
  EXPECT_EQ(hw.shutdown(), Result::ok);
  EXPECT_EQ(hw.state(), LifecycleState::finalized);
  EXPECT_GT(hw.stats().read.count, 0u);
  EXPECT_GT(hw.stats().wake_latency.count, 0u);
}

TEST(CanBackend, TracksAMotionWithinLimits) {
  CanRig rig(test_config());
  rig.bring_up();
  const auto q0 = half_sitting();
  const double amplitude = 0.2;
  const double omega = 2.0 * M_PI * 0.5;
  double worst = 0.0;
  for (int k = 0; k < 200; ++k) {
    const double t = k / rig.config_.rate_hz;
    rig.command.position_rad[3] = q0[3] + amplitude * std::sin(omega * t);
    rig.command.velocity_rad_s[3] = amplitude * omega * std::cos(omega * t);
    ASSERT_EQ(rig.cycle_write(), Result::ok) << alarm_text(rig.iface->alarms()) << " at " << k;
    worst = std::max(worst, std::abs(rig.state.position_rad[3] - rig.command.position_rad[3]));
  }
  EXPECT_LT(worst, 0.05);
  EXPECT_EQ(rig.iface->alarms(), alarm_none);
}

// A rule violation: alarm latched, controlled stop of every drive, commands refused until
// clear_alarms(), then servo-on again from the measured angle.
// `extra_s`: drives the master cannot reach stop on their own heartbeat consumer timeout.
void expect_stop(CanRig& rig, std::uint32_t bit, double extra_s = 0.0) {
  HardwareInterface& hw = *rig.iface;
  EXPECT_NE(hw.alarms() & bit, 0u) << alarm_text(hw.alarms());
  EXPECT_EQ(hw.state(), LifecycleState::error);
  EXPECT_EQ(hw.write(rig.command), Result::alarm);
  const int hold = static_cast<int>((rig.config_.stop_hold_s + extra_s) * rig.config_.rate_hz) + 3;
  for (int i = 0; i < hold; ++i) (void)rig.cycle();
  for (std::size_t j = 0; j < rig.config_.joints.size(); ++j) {
    EXPECT_NE(rig.simulator->drive_state(j), DriveState::operation_enabled) << j;
  }
  EXPECT_NE(hw.alarms() & bit, 0u) << "alarm must stay latched";
  EXPECT_EQ(hw.activate(), Result::wrong_state);
}

TEST(CanBackend, PositionLimitStopsAllServos) {
  CanRig rig(test_config());
  rig.bring_up();
  rig.command.position_rad[3] = rig.config_.joints[3].limits.position_min - 0.01;
  EXPECT_EQ(rig.iface->write(rig.command), Result::invalid_command);
  EXPECT_EQ(rig.iface->first_bad_joint(), 3);
  expect_stop(rig, alarm_position_limit);
  EXPECT_EQ(rig.iface->clear_alarms(), Result::ok);
  EXPECT_EQ(rig.iface->state(), LifecycleState::inactive);
  (void)rig.cycle();
  rig.bring_up();
  EXPECT_EQ(rig.iface->state(), LifecycleState::active);
  EXPECT_EQ(rig.iface->alarms(), alarm_none);
}

TEST(CanBackend, VelocityLimitOnCommandStep) {
  CanRig rig(test_config());
  rig.bring_up();
  // 0.05 rad in one 5 ms period is 10 rad/s, above the knee's 4 rad/s.
  rig.command.position_rad[3] += 0.05;
  EXPECT_EQ(rig.iface->write(rig.command), Result::invalid_command);
  expect_stop(rig, alarm_velocity_limit);
}

TEST(CanBackend, VelocityReferenceAboveLimit) {
  CanRig rig(test_config());
  rig.bring_up();
  rig.command.velocity_rad_s[20] = rig.config_.joints[20].limits.velocity_max * 1.01;
  EXPECT_EQ(rig.iface->write(rig.command), Result::invalid_command);
  expect_stop(rig, alarm_velocity_limit);
}

TEST(CanBackend, NanCommandRefused) {
  CanRig rig(test_config());
  rig.bring_up();
  rig.command.torque_ff_nm[7] = std::nan("");
  EXPECT_EQ(rig.iface->write(rig.command), Result::invalid_command);
  EXPECT_EQ(rig.iface->state(), LifecycleState::error);
}

TEST(CanBackend, TrackingErrorStopsAllServos) {
  CanRig rig(test_config());
  rig.bring_up();
  rig.simulator->disturb(9, 0.25);  // a knock on the left knee beyond 0.2 rad
  Result r = Result::ok;
  for (int i = 0; i < 3 && r == Result::ok; ++i) r = rig.cycle_write();
  EXPECT_NE(r, Result::ok);
  EXPECT_NE(rig.iface->alarms() & alarm_tracking_error, 0u);
  EXPECT_EQ(rig.can_backend->alarm_joint(), 9);
  expect_stop(rig, alarm_tracking_error);
}

TEST(CanBackend, DroppedStateFramesRaiseStaleState) {
  CanRig rig(test_config());
  rig.bring_up();
  rig.simulator->drop_state_frames(5, 1);  // one lost cycle is tolerated
  for (int i = 0; i < 3; ++i) EXPECT_EQ(rig.cycle_write(), Result::ok) << i;
  rig.simulator->drop_state_frames(5, 10);
  Result r = Result::ok;
  for (int i = 0; i < 5 && r == Result::ok; ++i) r = rig.cycle_write();
  EXPECT_EQ(r, Result::stale_state);
  EXPECT_EQ(rig.can_backend->drives()[5].missed_cycles, rig.config_.stale_state_cycles);
  expect_stop(rig, alarm_stale_state);
}

TEST(CanBackend, LateStateFramesCountAsMissing) {
  CanRig rig(test_config());
  rig.bring_up();
  // Answers released 4 ms after the SYNC: after read() has given up (2.5 ms).
  rig.simulator->delay_state_frames(2, 10, 4'000'000);
  Result r = Result::ok;
  for (int i = 0; i < 6 && r == Result::ok; ++i) {
    (void)rig.iface->wait_for_period();
    rig.simulator->process();  // SYNC: the answer is held back
    r = rig.iface->read(rig.state);
    ::usleep(2000);  // 4.5 ms after the SYNC the simulator releases the held answers
    rig.simulator->process();
    if (r == Result::ok) r = rig.iface->write(rig.command);
  }
  EXPECT_EQ(r, Result::stale_state);
  // Late frames drained at the next cycle are counted, not used.
  (void)rig.cycle();
  (void)rig.cycle();
  EXPECT_GT(rig.can_backend->bus_counters()[0].late_frames, 0u);
  expect_stop(rig, alarm_stale_state);
}

TEST(CanBackend, HeartbeatLoss) {
  CanRig rig(test_config());
  rig.bring_up();
  rig.simulator->set_heartbeat(20, false);
  Result r = Result::ok;
  const int cycles = static_cast<int>(rig.config_.heartbeat_timeout_s * rig.config_.rate_hz) + 30;
  for (int i = 0; i < cycles && r == Result::ok; ++i) r = rig.cycle_write();
  EXPECT_EQ(r, Result::drive_fault);
  EXPECT_TRUE(rig.can_backend->drives()[20].heartbeat_lost);
  EXPECT_FALSE(rig.can_backend->drives()[19].heartbeat_lost);
  expect_stop(rig, alarm_heartbeat_lost);
}

TEST(CanBackend, EmergencyMessage) {
  CanRig rig(test_config());
  rig.bring_up();
  rig.simulator->emergency(14, 0x4310);  // drive over-temperature
  Result r = Result::ok;
  for (int i = 0; i < 3 && r == Result::ok; ++i) r = rig.cycle_write();
  EXPECT_EQ(r, Result::drive_fault);
  EXPECT_EQ(rig.can_backend->drives()[14].last_emergency_code, 0x4310);
  EXPECT_EQ(can::describe_emergency(0x4310), "temperature");
  EXPECT_EQ(rig.can_backend->alarm_joint(), 14);
  expect_stop(rig, alarm_emergency_message);
  // Clearing resets the drive fault (controlword bit 7) and servo-on works again.
  EXPECT_EQ(rig.iface->clear_alarms(), Result::ok);
  for (int i = 0; i < 5; ++i) (void)rig.cycle();
  EXPECT_EQ(rig.simulator->drive_state(14), DriveState::ready_to_switch_on);
  rig.bring_up();
  EXPECT_EQ(rig.iface->alarms(), alarm_none);
  EXPECT_EQ(rig.simulator->drive_state(14), DriveState::operation_enabled);
}

TEST(CanBackend, BusOffAndRestart) {
  CanRig rig(test_config());
  rig.simulator->master_heartbeat_timeout_s = 0.25;
  rig.bring_up();
  rig.simulator->bus_off(2);  // right arm
  Result r = Result::ok;
  for (int i = 0; i < 3 && r == Result::ok; ++i) r = rig.cycle_write();
  EXPECT_EQ(r, Result::bus_error);
  EXPECT_TRUE(rig.can_backend->bus_counters()[2].bus_off);
  EXPECT_NE(rig.iface->alarms() & alarm_bus_off, 0u);
  // The right-arm drives get no frames: their heartbeat consumer (0x1016) faults them.
  expect_stop(rig, alarm_bus_off, rig.simulator->master_heartbeat_timeout_s);
  rig.simulator->bus_restart(2);
  EXPECT_EQ(rig.iface->clear_alarms(), Result::ok);
  for (int i = 0; i < 3; ++i) EXPECT_EQ(rig.cycle(), Result::ok) << alarm_text(rig.iface->alarms());
  rig.bring_up();
  EXPECT_EQ(rig.iface->state(), LifecycleState::active);
}

TEST(CanBackend, FullTransmitQueueRaisesTxOverflow) {
  CanRig rig(test_config());
  rig.bring_up();
  // Room for about two cycles of frames: a stalled receiver fills it within a few cycles.
  const int small = 16384;
  ASSERT_EQ(::setsockopt(rig.master_fds[1], SOL_SOCKET, SO_SNDBUF, &small, sizeof(small)), 0);
  rig.simulator->stall_bus(1, true);  // the left-leg bus stops taking frames
  // Stale state comes first (no answers); the master keeps sending hold frames until the queue
  // is full, which raises its own alarm on top.
  for (int i = 0; i < 20; ++i) (void)rig.cycle_write();
  EXPECT_NE(rig.iface->alarms() & alarm_stale_state, 0u);
  EXPECT_GT(rig.can_backend->bus_counters()[1].tx_overflows, 0u);
  EXPECT_NE(rig.iface->alarms() & alarm_tx_overflow, 0u) << alarm_text(rig.iface->alarms());
  EXPECT_EQ(rig.iface->state(), LifecycleState::error);
}

TEST(CanBackend, MasterHeartbeatLossFaultsTheDrives) {
  CanRig rig(test_config());
  rig.bring_up();
  rig.simulator->master_heartbeat_timeout_s = 0.02;  // shorter than the master's 100 ms period
  Result r = Result::ok;
  for (int i = 0; i < 40 && r == Result::ok; ++i) r = rig.cycle_write();
  EXPECT_EQ(r, Result::drive_fault);
  EXPECT_EQ(rig.can_backend->drives()[0].last_emergency_code, 0x8130);
}

TEST(CanBackend, ThreadedSimulatorKeepsUp) {
  CanRig rig(test_config(), /*threaded=*/true);
  rig.bring_up();
  for (int i = 0; i < 100; ++i) {
    const Result r = rig.cycle_write();
    if (r != Result::ok) {
      // A stale cycle on a loaded machine is the documented outcome, not a crash.
      EXPECT_EQ(r, Result::stale_state) << to_string(r);
      break;
    }
  }
  EXPECT_GT(rig.simulator->syncs_seen(), 50u);
}

TEST(CanBackend, RefusesOverloadedConfigurationAtStartUp) {
  can::CanConfig config = test_config();
  config.rate_hz = 1000.0;
  can::SimulatedBus bus = can::make_simulated_bus(config, nullptr);
  HardwareInterface hw(std::move(bus.backend), config.safety);
  EXPECT_THROW(hw.configure(), std::runtime_error);
  EXPECT_EQ(hw.state(), LifecycleState::unconfigured);
}

// Descriptors open in this process (those of /proc/self/fd, less the one reading it).
int open_descriptors() {
  DIR* dir = ::opendir("/proc/self/fd");
  if (dir == nullptr) return -1;
  int count = 0;
  while (const dirent* entry = ::readdir(dir)) count += entry->d_name[0] != '.';
  ::closedir(dir);
  return count - 1;
}

TEST(SimulatedBus, ClosesEveryDescriptorWhenASocketPairCannotBeOpened) {
  const can::CanConfig config = test_config();
  ASSERT_GE(config.buses.size(), 3u);
  const int before = open_descriptors();
  ASSERT_GT(before, 0);
  rlimit limit{};
  ASSERT_EQ(::getrlimit(RLIMIT_NOFILE, &limit), 0);
  // Room for two socket pairs: new descriptors take the lowest free numbers below the soft
  // limit, so a limit just above the fourth free number makes the third socketpair() fail.
  rlimit tight = limit;
  int free_found = 0, fd = 0;
  for (; free_found < 4; ++fd) free_found += ::fcntl(fd, F_GETFD) == -1;
  tight.rlim_cur = static_cast<rlim_t>(fd);
  ASSERT_EQ(::setrlimit(RLIMIT_NOFILE, &tight), 0);
  bool threw = false;
  try {
    (void)can::make_simulated_bus(config, nullptr);
  } catch (const std::runtime_error& error) {
    threw = std::string(error.what()).find("socketpair failed") != std::string::npos;
  }
  ASSERT_EQ(::setrlimit(RLIMIT_NOFILE, &limit), 0);
  EXPECT_TRUE(threw);
  EXPECT_EQ(open_descriptors(), before);
}

TEST(SocketCan, RealInterface) {
  try {
    const int fd = can::open_can_socket("vcan0");
    ::close(fd);
  } catch (const std::runtime_error& e) {
    GTEST_SKIP() << "needs a real or virtual CAN interface (modprobe vcan; ip link add vcan0 type "
                    "vcan; ip link set up vcan0): "
                 << e.what();
  }
  SUCCEED() << "vcan0 opened with the error filter";
}

// The sensor nodes of the CAN map (IMU, four force/torque sensors) read through the CAN backend
// from the simulated nodes on their own bus: values within half a count of what the plant
// measured, with the sign; a node that stops answering makes the read stale.
class SensorPlant final : public can::DrivePlant {
 public:
  void step(std::span<const can::DriveTarget> targets, double /*dt_s*/,
            std::span<can::DriveMeasurement> measured) override {
    for (std::size_t j = 0; j < targets.size() && j < measured.size(); ++j) {
      if (targets[j].enabled) measured[j].position_rad = targets[j].position_rad;
    }
  }
  void read_sensors(SensorState& state) override {
    state.imu.angular_velocity_rad_s = {0.01234, -0.5, 3.0};
    state.imu.linear_acceleration_m_s2 = {-0.3, 0.2, 9.81};
    for (std::size_t i = 0; i < state.wrenches.size(); ++i) {
      const double k = static_cast<double>(i + 1);
      state.wrenches[i].force_n = {1.23 * k, -4.56 * k, 300.0 * k};
      state.wrenches[i].torque_nm = {0.123 * k, -2.5, 10.0 * k};
    }
  }
};

TEST(CanSensors, ReadsTheImuAndForceSensorsFromTheirNodes) {
  const can::CanConfig config = testing::test_config();
  SensorPlant plant;
  can::SimulatedBus bus = can::make_simulated_bus(config, &plant, testing::half_sitting());
  HardwareInterface hw(std::move(bus.backend), config.safety);
  hw.set_gains(config.joint_gains());
  hw.configure();
  ASSERT_NE(hw.sensors(), nullptr);
  ASSERT_EQ(hw.sensors()->force_sensors.size(), 4u);
  EXPECT_EQ(hw.sensors()->force_sensors[2].contact, "right_hand");
  JointState state = hw.make_state();
  SensorState sensors = hw.make_sensor_state();
  Result read = Result::stale_state;
  for (int k = 0; k < 5; ++k) {
    (void)hw.wait_for_period();
    bus.drives->process();
    (void)hw.read(state);
    read = hw.read_sensors(sensors);
  }
  ASSERT_EQ(read, Result::ok);
  SensorState expected;
  expected.wrenches.resize(4);
  plant.read_sensors(expected);
  const double gyro_count = config.sensors[0].scale_1, accel_count = config.sensors[0].scale_2;
  for (std::size_t i = 0; i < 3; ++i) {
    EXPECT_NEAR(sensors.imu.angular_velocity_rad_s[i], expected.imu.angular_velocity_rad_s[i],
                gyro_count / 2 + 1e-12);
    EXPECT_NEAR(sensors.imu.linear_acceleration_m_s2[i], expected.imu.linear_acceleration_m_s2[i],
                accel_count / 2 + 1e-12);
    for (std::size_t s = 0; s < 4; ++s) {
      EXPECT_NEAR(sensors.wrenches[s].force_n[i], expected.wrenches[s].force_n[i],
                  config.sensors[s + 1].scale_1 / 2 + 1e-12);
      EXPECT_NEAR(sensors.wrenches[s].torque_nm[i], expected.wrenches[s].torque_nm[i],
                  config.sensors[s + 1].scale_2 / 2 + 1e-12);
    }
  }
  EXPECT_GT(sensors.stamp_ns, 0);
  // The sensor bus stops answering: the next read is stale, the last values are kept.
  bus.drives->bus_off(5);
  (void)hw.wait_for_period();
  bus.drives->process();
  (void)hw.read(state);
  EXPECT_NE(hw.read_sensors(sensors), Result::ok);
  SensorState wrong;
  EXPECT_EQ(hw.read_sensors(wrong), Result::invalid_command);
}

TEST(CanSensors, RefusesASensorMapWithoutTheImuFirst) {
  const std::string path = ::testing::TempDir() + "/bad_sensors.yaml";
  std::string text;
  {
    FILE* f = std::fopen((std::string(MCPC_CONFIG_DIR) + "/hardware/hrp2.yaml").c_str(), "r");
    ASSERT_NE(f, nullptr);
    char buffer[4096];
    std::size_t got = 0;
    while ((got = std::fread(buffer, 1, sizeof(buffer), f)) > 0) text.append(buffer, got);
    std::fclose(f);
  }
  const std::size_t imu = text.find("  - {kind: imu");
  ASSERT_NE(imu, std::string::npos);
  text.erase(imu, text.find('\n', imu) - imu + 1);
  FILE* out = std::fopen(path.c_str(), "w");
  ASSERT_NE(out, nullptr);
  std::fwrite(text.data(), 1, text.size(), out);
  std::fclose(out);
  try {
    (void)can::load_can_config(path);
    FAIL() << "accepted";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("IMU must come first"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace mcpc::hardware
