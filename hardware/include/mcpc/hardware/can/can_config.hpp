// The HRP-2 servo layer's configuration (config/hardware/hrp2.yaml): buses, and for each joint its
// bus and node id, encoder resolution, gear ratio, direction, offset, gains and limits.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "mcpc/hardware/hardware_interface.hpp"

namespace mcpc::hardware::can {

struct BusConfig {
  std::string name;       // e.g. "rleg"
  std::string interface;  // SocketCAN interface, e.g. "can0"
  int bitrate = 1'000'000;
};

struct JointConfig {
  std::string name;
  std::size_t bus = 0;  // index into CanConfig::buses
  std::uint8_t node = 0;
  double encoder_counts_per_rad = 0.0;  // motor side, after quadrature
  double gear_ratio = 1.0;              // motor turns per joint turn
  int direction = 1;                    // +1 or -1: sign of joint angle in motor counts
  double offset_rad = 0.0;              // joint angle at encoder count 0
  double motor_rated_torque_nm = 0.0;   // 0x6076; torque PDO fields are per mille of this
  double rotor_inertia_kgm2 = 0.0;      // motor side; reflected = rotor * gear^2
  PdGains gains;
  JointLimits limits;

  // Unit conversions, joint side <-> drive side.
  double counts_per_joint_rad() const { return encoder_counts_per_rad * gear_ratio; }
  std::int32_t position_to_counts(double q_rad) const;
  double counts_to_position(std::int32_t counts) const;
  std::int32_t velocity_to_counts(double v_rad_s) const;
  double counts_to_velocity(std::int32_t counts_s) const;
  std::int16_t torque_to_permille(double tau_nm) const;
  double permille_to_torque(std::int16_t permille) const;
};

// A sensor node (config/hardware/hrp2.yaml `sensors:`): answers every SYNC with two PDOs of
// three int16 each, TPDO1 (0x180 + node) and TPDO2 (0x280 + node). IMU: TPDO1 the rate gyro
// (x, y, z) in counts of scale_1 rad/s, TPDO2 the accelerometer in counts of scale_2 m/s².
// Force/torque sensor: TPDO1 the force in counts of scale_1 N, TPDO2 the torque in counts of
// scale_2 N·m; axes of its frame. Sensor nodes have no NMT state machine and no heartbeat.
struct SensorNodeConfig {
  enum class Kind : std::uint8_t { imu, force_torque };
  Kind kind = Kind::force_torque;
  std::string contact;  // force/torque: the contact surface it measures
  std::string link;     // the link it is mounted in
  std::string frame;    // force/torque: the frame of its axes
  std::size_t bus = 0;
  std::uint8_t node = 0;
  double scale_1 = 0.0;  // per count: rad/s (IMU) or N (force)
  double scale_2 = 0.0;  // per count: m/s² (IMU) or N·m (torque)
};

struct CanConfig {
  std::string source;  // file it was loaded from, for messages
  std::string robot;
  double rate_hz = 200.0;
  std::uint8_t master_node = 0x7F;   // node id of the master's heartbeat (0x700 + id)
  double heartbeat_period_s = 0.1;   // master and drive producer time (0x1017)
  double heartbeat_timeout_s = 0.3;  // consumer time for every drive's heartbeat (0x1016)
  int stale_state_cycles = 3;        // consecutive cycles without a drive's state -> alarm
  double state_wait_fraction = 0.5;  // read() waits at most this share of the period
  double stop_hold_s = 0.2;          // controlled stop: hold position this long, then disable
  double max_bus_load = 0.70;        // refused above this, at rate_hz
  double wake_spin_us = 0.0;         // rt::PeriodicTimer::set_spin: poll the clock this long
  int servo_cpu = -1;  // CPU the servo thread is pinned to (rt::pin_thread_to_cpu); -1: none
  SafetyConfig safety;
  std::vector<BusConfig> buses;
  std::vector<JointConfig> joints;
  std::vector<SensorNodeConfig> sensors;  // the IMU first, then the force/torque sensors

  // The sensors as the hardware interface names them (empty without an IMU node).
  SensorLayout sensor_layout() const;
  std::vector<std::string> joint_names() const;
  std::vector<JointLimits> joint_limits() const;
  std::vector<PdGains> joint_gains() const;
};

// Loads and validates a configuration; throws model::ConfigError (a std::runtime_error) naming
// the file, line and field.
CanConfig load_can_config(const std::string& path);

// Worst-case load of bus `bus` at `rate_hz` (fraction of its bit rate): per cycle one SYNC and,
// per drive, two command and two state PDOs of 8 bytes, per sensor node two PDOs of 6 bytes;
// plus the heartbeats of the master and of every drive at heartbeat_period_s.
double bus_load(const CanConfig& config, std::size_t bus, double rate_hz);

// Throws std::runtime_error when a bus exceeds max_bus_load at config.rate_hz, or when node ids
// clash on a bus.
void check_configuration(const CanConfig& config);

}  // namespace mcpc::hardware::can
