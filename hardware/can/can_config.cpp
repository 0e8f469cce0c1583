#include "mcpc/hardware/can/can_config.hpp"

#include <sched.h>
#include <yaml-cpp/yaml.h>

#include <cmath>
#include <limits>
#include <set>
#include <sstream>
#include <stdexcept>

#include "mcpc/hardware/can/canopen.hpp"

namespace mcpc::hardware::can {
namespace {

template <typename T>
T clamp_round(double value) {
  const double lo = static_cast<double>(std::numeric_limits<T>::min());
  const double hi = static_cast<double>(std::numeric_limits<T>::max());
  if (!(value == value)) return 0;
  return static_cast<T>(std::llround(std::min(hi, std::max(lo, value))));
}

[[noreturn]] void fail(const std::string& path, const std::string& what) {
  throw std::runtime_error(path + ": " + what);
}

template <typename T>
T required(const YAML::Node& node, const std::string& key, const std::string& path,
           const std::string& where) {
  const YAML::Node value = node[key];
  if (!value) fail(path, where + ": missing field '" + key + "'");
  try {
    return value.as<T>();
  } catch (const YAML::Exception& e) {
    fail(path, where + ": field '" + key + "' (line " + std::to_string(value.Mark().line + 1) +
                   "): " + e.what());
  }
}

template <typename T>
T optional(const YAML::Node& node, const std::string& key, T fallback, const std::string& path,
           const std::string& where) {
  if (!node[key]) return fallback;
  return required<T>(node, key, path, where);
}

}  // namespace

std::int32_t JointConfig::position_to_counts(double q_rad) const {
  return clamp_round<std::int32_t>(direction * (q_rad - offset_rad) * counts_per_joint_rad());
}
double JointConfig::counts_to_position(std::int32_t counts) const {
  return direction * static_cast<double>(counts) / counts_per_joint_rad() + offset_rad;
}
std::int32_t JointConfig::velocity_to_counts(double v_rad_s) const {
  return clamp_round<std::int32_t>(direction * v_rad_s * counts_per_joint_rad());
}
double JointConfig::counts_to_velocity(std::int32_t counts_s) const {
  return direction * static_cast<double>(counts_s) / counts_per_joint_rad();
}
std::int16_t JointConfig::torque_to_permille(double tau_nm) const {
  return clamp_round<std::int16_t>(direction * tau_nm / (motor_rated_torque_nm * gear_ratio) *
                                   1000.0);
}
double JointConfig::permille_to_torque(std::int16_t permille) const {
  return direction * static_cast<double>(permille) * 1e-3 * motor_rated_torque_nm * gear_ratio;
}

std::vector<std::string> CanConfig::joint_names() const {
  std::vector<std::string> names;
  for (const auto& joint : joints) names.push_back(joint.name);
  return names;
}
std::vector<JointLimits> CanConfig::joint_limits() const {
  std::vector<JointLimits> limits;
  for (const auto& joint : joints) limits.push_back(joint.limits);
  return limits;
}
std::vector<PdGains> CanConfig::joint_gains() const {
  std::vector<PdGains> gains;
  for (const auto& joint : joints) gains.push_back(joint.gains);
  return gains;
}

CanConfig load_can_config(const std::string& path) {
  YAML::Node root;
  try {
    root = YAML::LoadFile(path);
  } catch (const YAML::Exception& e) {
    fail(path, std::string("cannot read: ") + e.what());
  }
  CanConfig config;
  config.source = path;
  config.robot = optional<std::string>(root, "robot", "", path, "top level");
  config.rate_hz = required<double>(root, "rate_hz", path, "top level");
  if (!(config.rate_hz > 0.0 && config.rate_hz <= 10'000.0))
    fail(path, "rate_hz must be in (0, 10000]");
  config.master_node =
      static_cast<std::uint8_t>(optional<int>(root, "master_node", 0x7F, path, "top level"));
  if (const YAML::Node hb = root["heartbeat"]) {
    config.heartbeat_period_s = optional<double>(hb, "period_s", 0.1, path, "heartbeat");
    config.heartbeat_timeout_s = optional<double>(hb, "timeout_s", 0.3, path, "heartbeat");
  }
  if (!(config.heartbeat_period_s > 0.0) ||
      !(config.heartbeat_timeout_s > config.heartbeat_period_s)) {
    fail(path, "heartbeat: need period_s > 0 and timeout_s > period_s");
  }
  config.stale_state_cycles = optional<int>(root, "stale_state_cycles", 3, path, "top level");
  config.state_wait_fraction =
      optional<double>(root, "state_wait_fraction", 0.5, path, "top level");
  config.stop_hold_s = optional<double>(root, "stop_hold_s", 0.2, path, "top level");
  config.max_bus_load = optional<double>(root, "max_bus_load", 0.70, path, "top level");
  config.wake_spin_us = optional<double>(root, "wake_spin_us", 0.0, path, "top level");
  if (!(config.wake_spin_us >= 0.0) || config.wake_spin_us * 2e-6 > 1.0 / config.rate_hz) {
    fail(path, "wake_spin_us must be in [0, half the period]");
  }
  config.servo_cpu = optional<int>(root, "servo_cpu", -1, path, "top level");
  if (config.servo_cpu < -1 || config.servo_cpu >= CPU_SETSIZE) {
    fail(path, "servo_cpu must be -1 (not pinned) or a CPU id in [0, " +
                   std::to_string(CPU_SETSIZE - 1) + "], got " + std::to_string(config.servo_cpu));
  }
  if (const YAML::Node safety = root["safety"]) {
    config.safety.servo_on_ramp_s =
        optional<double>(safety, "servo_on_ramp_s", 5.0, path, "safety");
    config.safety.tracking_error_max_rad =
        optional<double>(safety, "tracking_error_max_rad", 0.2, path, "safety");
    config.safety.velocity_margin =
        optional<double>(safety, "velocity_margin", 1.0, path, "safety");
    config.safety.tracking_check_from_ramp =
        optional<double>(safety, "tracking_check_from_ramp", 0.5, path, "safety");
    config.safety.stale_state_periods =
        optional<int>(safety, "stale_state_periods", 3, path, "safety");
  }

  const YAML::Node buses = root["buses"];
  if (!buses || !buses.IsSequence() || buses.size() == 0)
    fail(path, "'buses' must be a non-empty list");
  for (std::size_t i = 0; i < buses.size(); ++i) {
    const std::string where = "buses[" + std::to_string(i) + "]";
    BusConfig bus;
    bus.name = required<std::string>(buses[i], "name", path, where);
    bus.interface = required<std::string>(buses[i], "interface", path, where);
    bus.bitrate = optional<int>(buses[i], "bitrate", 1'000'000, path, where);
    if (bus.bitrate <= 0 || bus.bitrate > 1'000'000)
      fail(path, where + ": bitrate must be in (0, 1000000]");
    config.buses.push_back(bus);
  }

  const YAML::Node joints = root["joints"];
  if (!joints || !joints.IsSequence() || joints.size() == 0)
    fail(path, "'joints' must be a non-empty list");
  for (std::size_t i = 0; i < joints.size(); ++i) {
    const YAML::Node j = joints[i];
    std::string where = "joints[" + std::to_string(i) + "]";
    JointConfig joint;
    joint.name = required<std::string>(j, "name", path, where);
    where += " (" + joint.name + ")";
    const auto bus_name = required<std::string>(j, "bus", path, where);
    bool found = false;
    for (std::size_t b = 0; b < config.buses.size(); ++b) {
      if (config.buses[b].name == bus_name) {
        joint.bus = b;
        found = true;
      }
    }
    if (!found) fail(path, where + ": unknown bus '" + bus_name + "'");
    const int node = required<int>(j, "node", path, where);
    if (node < 1 || node > 127) fail(path, where + ": node must be in 1..127");
    joint.node = static_cast<std::uint8_t>(node);
    joint.encoder_counts_per_rad = required<double>(j, "encoder_counts_per_rad", path, where);
    joint.gear_ratio = required<double>(j, "gear_ratio", path, where);
    joint.direction = optional<int>(j, "direction", 1, path, where);
    joint.offset_rad = optional<double>(j, "offset_rad", 0.0, path, where);
    joint.motor_rated_torque_nm = required<double>(j, "motor_rated_torque_nm", path, where);
    joint.rotor_inertia_kgm2 = optional<double>(j, "rotor_inertia_kgm2", 0.0, path, where);
    joint.gains.kp = required<double>(j, "kp", path, where);
    joint.gains.kd = required<double>(j, "kd", path, where);
    joint.limits.position_min_rad = required<double>(j, "position_min_rad", path, where);
    joint.limits.position_max_rad = required<double>(j, "position_max_rad", path, where);
    joint.limits.velocity_max_rad_s = required<double>(j, "velocity_max_rad_s", path, where);
    joint.limits.effort_max_nm = required<double>(j, "effort_max_nm", path, where);
    if (!(joint.encoder_counts_per_rad > 0.0) || !(joint.gear_ratio > 0.0) ||
        !(joint.motor_rated_torque_nm > 0.0)) {
      fail(path,
           where + ": encoder_counts_per_rad, gear_ratio and motor_rated_torque_nm must be > 0");
    }
    if (joint.direction != 1 && joint.direction != -1)
      fail(path, where + ": direction must be 1 or -1");
    if (!(joint.limits.position_min_rad < joint.limits.position_max_rad) ||
        !(joint.limits.velocity_max_rad_s > 0.0) || !(joint.limits.effort_max_nm > 0.0)) {
      fail(path,
           where + ": need position_min_rad < position_max_rad, velocity and effort limits > 0");
    }
    if (joint.gains.kp < 0.0 || joint.gains.kp > 65535.0 || joint.gains.kd < 0.0 ||
        joint.gains.kd > 655.35) {
      fail(path, where +
                     ": kp must be in [0, 65535] N·m/rad and kd in [0, 655.35] N·m·s/rad "
                     "(the gain PDO's range)");
    }
    config.joints.push_back(joint);
  }
  check_configuration(config);
  return config;
}

double bus_load(const CanConfig& config, std::size_t bus, double rate_hz) {
  std::size_t drives = 0;
  for (const auto& joint : config.joints) drives += joint.bus == bus ? 1 : 0;
  const double cyclic_bits =
      frame_bits_worst_case(0) + static_cast<double>(drives) * 4.0 * frame_bits_worst_case(8);
  const double heartbeat_bits = static_cast<double>(drives + 1) * frame_bits_worst_case(1);
  const double bits_per_s = cyclic_bits * rate_hz + heartbeat_bits / config.heartbeat_period_s;
  return bits_per_s / static_cast<double>(config.buses.at(bus).bitrate);
}

void check_configuration(const CanConfig& config) {
  std::ostringstream problems;
  for (std::size_t b = 0; b < config.buses.size(); ++b) {
    std::set<int> nodes;
    for (const auto& joint : config.joints) {
      if (joint.bus != b) continue;
      if (!nodes.insert(joint.node).second) {
        problems << "bus '" << config.buses[b].name << "': node " << int(joint.node)
                 << " used twice (" << joint.name << "); ";
      }
      if (joint.node == config.master_node) {
        problems << "bus '" << config.buses[b].name << "': " << joint.name
                 << " uses the master's node id; ";
      }
    }
    const double load = bus_load(config, b, config.rate_hz);
    if (load > config.max_bus_load) {
      problems << "bus '" << config.buses[b].name << "' ("
               << config.buses[b].interface << "): computed load "
               << std::lround(load * 1000.0) / 10.0 << " % at " << config.rate_hz << " Hz exceeds "
               << config.max_bus_load * 100.0 << " % with " << nodes.size() << " drives at "
               << config.buses[b].bitrate
               << " bit/s; move joints to another bus or lower the rate; ";
    }
  }
  const std::string text = problems.str();
  if (!text.empty()) throw std::runtime_error(config.source + ": " + text);
}

}  // namespace mcpc::hardware::can
