// CiA 402 framing, statusword decoding, unit conversions, configuration loading and bus load.
#include <gtest/gtest.h>

#include <cstdio>
#include <fstream>
#include <random>
#include <string>

#include "can_rig.hpp"
#include "mcpc/hardware/can/canopen.hpp"

namespace mcpc::hardware::can {
namespace {

TEST(CanOpen, PdoRoundTrip) {
  CommandPdo command{cw_enable_operation, -123456, -321, 987654, 5000, 17100};
  const can_frame r1 = encode_rpdo1(5, command);
  const can_frame r2 = encode_rpdo2(5, command);
  EXPECT_EQ(r1.can_id, 0x205u);
  EXPECT_EQ(r2.can_id, 0x305u);
  EXPECT_EQ(get_u16(r1.data), cw_enable_operation);
  EXPECT_EQ(get_i32(r1.data + 2), -123456);
  EXPECT_EQ(get_i16(r1.data + 6), -321);
  EXPECT_EQ(get_i32(r2.data), 987654);
  EXPECT_EQ(get_u16(r2.data + 4), 5000);
  EXPECT_EQ(get_u16(r2.data + 6), 17100);
  // Little-endian on the wire: 0x000F -> 0F 00.
  EXPECT_EQ(r1.data[0], 0x0F);
  EXPECT_EQ(r1.data[1], 0x00);

  StatePdo state{0x1237, 2'000'000'000, 32767, -5, -77};
  const can_frame t1 = encode_tpdo1(9, state);
  const can_frame t2 = encode_tpdo2(9, state);
  EXPECT_EQ(t1.can_id, 0x189u);
  EXPECT_EQ(t2.can_id, 0x289u);
  EXPECT_EQ(get_u16(t1.data), 0x1237);
  EXPECT_EQ(get_i32(t1.data + 2), 2'000'000'000);
  EXPECT_EQ(get_i16(t1.data + 6), 32767);
  EXPECT_EQ(get_i32(t2.data), -5);
  EXPECT_EQ(get_i32(t2.data + 4), -77);
}

TEST(CanOpen, CobIdsAndNmt) {
  EXPECT_EQ(encode_sync().can_id, 0x080u);
  EXPECT_EQ(encode_sync().can_dlc, 0);
  const can_frame start = encode_nmt(NmtCommand::start, 0);
  EXPECT_EQ(start.can_id, 0x000u);
  EXPECT_EQ(start.data[0], 0x01);
  EXPECT_EQ(encode_heartbeat(0x7F, NmtState::operational).can_id, 0x77Fu);
  EXPECT_EQ(encode_heartbeat(3, NmtState::operational).data[0], 0x05);
  const can_frame emcy = encode_emcy(4, Emergency{0x8611, 0x01});
  EXPECT_EQ(emcy.can_id, 0x084u);
  EXPECT_EQ(decode_emcy(emcy).error_code, 0x8611);
  EXPECT_EQ(describe_emergency(0x8611), "following error (position)");
  EXPECT_EQ(describe_emergency(0x4210), "temperature");
  EXPECT_EQ(describe_emergency(0x2310), "current (over-current, short circuit)");
}

TEST(CanOpen, StatuswordDecodesEveryState) {
  for (DriveState s :
       {DriveState::not_ready_to_switch_on, DriveState::switch_on_disabled,
        DriveState::ready_to_switch_on, DriveState::switched_on, DriveState::operation_enabled,
        DriveState::quick_stop_active, DriveState::fault_reaction_active, DriveState::fault}) {
    // Unrelated bits (voltage enabled, remote, following error, warning) do not change the state.
    const auto sw = static_cast<std::uint16_t>(encode_drive_state(s) | sw_remote | sw_warning |
                                               sw_following_error);
    EXPECT_EQ(decode_statusword(sw), s) << to_string(s);
  }
  // The enabling sequence from switch-on-disabled.
  EXPECT_EQ(next_controlword(DriveState::switch_on_disabled, true), cw_shutdown);
  EXPECT_EQ(next_controlword(DriveState::ready_to_switch_on, true), cw_switch_on);
  EXPECT_EQ(next_controlword(DriveState::switched_on, true), cw_enable_operation);
  EXPECT_EQ(next_controlword(DriveState::operation_enabled, false), cw_shutdown);
}

TEST(CanOpen, ErrorFrames) {
  const can_frame busoff = make_frame(CAN_ERR_FLAG | CAN_ERR_BUSOFF, CAN_ERR_DLC);
  EXPECT_TRUE(decode_error_frame(busoff).bus_off);
  EXPECT_FALSE(decode_error_frame(busoff).protocol_or_ack);
  const can_frame ack = make_frame(CAN_ERR_FLAG | CAN_ERR_ACK, CAN_ERR_DLC);
  EXPECT_TRUE(decode_error_frame(ack).protocol_or_ack);
  EXPECT_TRUE(decode_error_frame(make_frame(CAN_ERR_FLAG | CAN_ERR_RESTARTED, 8)).restarted);
}

TEST(CanOpen, WorstCaseFrameBits) {
  // 8 data bytes: 111 bits + 24 stuff bits; no data: 47 + 8 stuff bits.
  EXPECT_EQ(frame_bits_worst_case(8), 135);
  EXPECT_EQ(frame_bits_worst_case(0), 55);
}

TEST(CanConfig, LoadsHrp2Map) {
  const CanConfig config = hardware::testing::test_config();
  ASSERT_EQ(config.joints.size(), 30u);
  EXPECT_EQ(config.buses.size(), 6u);  // five of drives, one of sensors
  EXPECT_EQ(config.joints.front().name, "RLEG_JOINT0");
  EXPECT_EQ(config.joints[12].name, "CHEST_JOINT0");
  EXPECT_EQ(config.joints.back().name, "LARM_JOINT6");
  EXPECT_DOUBLE_EQ(config.rate_hz, 200.0);
  for (std::size_t b = 0; b + 1 < config.buses.size(); ++b) {
    const double load = bus_load(config, b, config.rate_hz);
    EXPECT_GT(load, 0.5) << config.buses[b].name;
    EXPECT_LE(load, 0.70) << config.buses[b].name;
  }
  // The sensor bus: one SYNC and 5 nodes x 2 PDOs of 6 bytes at 200 Hz, and the master's
  // heartbeat every 0.1 s (sensor nodes send none).
  EXPECT_EQ(config.buses.back().name, "sensors");
  EXPECT_NEAR(bus_load(config, 5, 200.0),
              ((55 + 10 * frame_bits_worst_case(6)) * 200.0 + frame_bits_worst_case(1) / 0.1) / 1e6,
              1e-9);
  ASSERT_EQ(config.sensors.size(), 5u);
  const SensorLayout layout = config.sensor_layout();
  EXPECT_EQ(layout.imu_link, "CHEST_LINK1");
  ASSERT_EQ(layout.force_sensors.size(), 4u);
  EXPECT_EQ(layout.force_sensors[1].contact, "left_foot");
  EXPECT_EQ(layout.force_sensors[1].frame, "LLEG_SOLE");
}

TEST(CanConfig, RefusesOverloadedBus) {
  CanConfig config = hardware::testing::test_config();
  config.rate_hz = 1000.0;  // 6 drives at 1 kHz: about 330 %
  try {
    check_configuration(config);
    FAIL() << "1 kHz on 1 Mbit/s buses must be refused";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("exceeds 70"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("rleg"), std::string::npos) << e.what();
  }
  config = hardware::testing::test_config();
  config.joints[12].bus = 0;  // a seventh drive on rleg (node 1 clashes too)
  config.joints[12].node = 7;
  EXPECT_THROW(check_configuration(config), std::runtime_error);
  config.joints[12].node = 1;
  try {
    check_configuration(config);
    FAIL();
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("used twice"), std::string::npos) << e.what();
  }
}

TEST(CanConfig, BadFieldsNameFileAndField) {
  const std::string path = std::string(MCPC_BINARY_DIR) + "/bad_hardware.yaml";
  {
    std::ofstream out(path);
    out << "rate_hz: 200\nbuses:\n  - {name: a, interface: can0}\njoints:\n"
           "  - {name: J, bus: b, node: 1}\n";
  }
  try {
    (void)load_can_config(path);
    FAIL();
  } catch (const std::runtime_error& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find(path), std::string::npos) << what;
    EXPECT_NE(what.find("unknown bus 'b'"), std::string::npos) << what;
  }
  std::remove(path.c_str());
}

TEST(CanConfig, UnitConversionsRoundTrip) {
  const CanConfig config = hardware::testing::test_config();
  std::mt19937 rng(20261213);
  std::uniform_real_distribution<double> unit(-1.0, 1.0);
  for (int trial = 0; trial < 2000; ++trial) {
    JointConfig joint = config.joints[static_cast<std::size_t>(trial) % config.joints.size()];
    joint.direction = trial % 2 == 0 ? 1 : -1;
    joint.offset_rad = 0.1 * unit(rng);
    const double q = 2.5 * unit(rng);
    const double v = 4.0 * unit(rng);
    const double tau = joint.limits.effort_max * unit(rng);
    // Quantisation: half a count, half a per-mille step.
    EXPECT_NEAR(joint.counts_to_position(joint.position_to_counts(q)), q,
                0.5 / joint.counts_per_joint_rad() + 1e-12)
        << "trial " << trial;
    EXPECT_NEAR(joint.counts_to_velocity(joint.velocity_to_counts(v)), v,
                0.5 / joint.counts_per_joint_rad() + 1e-12);
    EXPECT_NEAR(joint.permille_to_torque(joint.torque_to_permille(tau)), tau,
                0.5e-3 * joint.motor_rated_torque_nm * joint.gear_ratio + 1e-12);
  }
}

}  // namespace
}  // namespace mcpc::hardware::can
