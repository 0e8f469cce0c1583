#include "mcpc/hardware/can/can_config.hpp"

#include <sched.h>

#include <cmath>
#include <limits>
#include <set>
#include <sstream>
#include <stdexcept>

#include "mcpc/hardware/can/canopen.hpp"
#include "mcpc/model/config.hpp"

namespace mcpc::hardware::can {
namespace {

template <typename T>
T clamp_round(double value) {
  const double lo = static_cast<double>(std::numeric_limits<T>::min());
  const double hi = static_cast<double>(std::numeric_limits<T>::max());
  if (!(value == value)) return 0;
  return static_cast<T>(std::llround(std::min(hi, std::max(lo, value))));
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
  using model::config::Node;
  const Node root = Node::load_file(path);
  root.expect_keys({"robot", "rate_hz", "master_node", "heartbeat", "stale_state_cycles",
                    "state_wait_fraction", "stop_hold_s", "max_bus_load", "wake_spin_us",
                    "servo_cpu", "safety", "buses", "joints", "sensors"});
  CanConfig config;
  config.source = path;
  config.robot = root.get<std::string>("robot", "");
  const Node rate = root.require("rate_hz");
  config.rate_hz = rate.as<double>();
  if (!(config.rate_hz > 0.0 && config.rate_hz <= 10'000.0)) rate.fail("must be in (0, 10000]");
  const int master = root.get("master_node", 0x7F);
  if (master < 1 || master > 127) root.require("master_node").fail("must be in 1..127");
  config.master_node = static_cast<std::uint8_t>(master);
  if (const auto hb = root.optional("heartbeat")) {
    hb->expect_keys({"period_s", "timeout_s"});
    config.heartbeat_period_s = hb->get("period_s", 0.1);
    config.heartbeat_timeout_s = hb->get("timeout_s", 0.3);
    if (!(config.heartbeat_period_s > 0.0) ||
        !(config.heartbeat_timeout_s > config.heartbeat_period_s)) {
      hb->fail("need period_s > 0 and timeout_s > period_s");
    }
  }
  config.stale_state_cycles = root.get("stale_state_cycles", 3);
  config.state_wait_fraction = root.get("state_wait_fraction", 0.5);
  config.stop_hold_s = root.get("stop_hold_s", 0.2);
  config.max_bus_load = root.get("max_bus_load", 0.70);
  config.wake_spin_us = root.get("wake_spin_us", 0.0);
  if (!(config.wake_spin_us >= 0.0) || config.wake_spin_us * 2e-6 > 1.0 / config.rate_hz) {
    root.require("wake_spin_us").fail("must be in [0, half the period]");
  }
  config.servo_cpu = root.get("servo_cpu", -1);
  if (config.servo_cpu < -1 || config.servo_cpu >= CPU_SETSIZE) {
    root.require("servo_cpu")
        .fail("must be -1 (not pinned) or a CPU id in [0, " + std::to_string(CPU_SETSIZE - 1) +
              "], got " + std::to_string(config.servo_cpu));
  }
  if (const auto safety = root.optional("safety")) {
    safety->expect_keys({"servo_on_ramp_s", "tracking_error_max_rad", "velocity_margin",
                         "tracking_check_from_ramp", "stale_state_periods"});
    config.safety.servo_on_ramp_s = safety->get("servo_on_ramp_s", 5.0);
    config.safety.tracking_error_max_rad = safety->get("tracking_error_max_rad", 0.2);
    config.safety.velocity_margin = safety->get("velocity_margin", 1.0);
    config.safety.tracking_check_from_ramp = safety->get("tracking_check_from_ramp", 0.5);
    config.safety.stale_state_periods = safety->get("stale_state_periods", 3);
  }

  const Node buses = root.require("buses");
  if (!buses.is_sequence() || buses.size() == 0) buses.fail("must be a non-empty list");
  for (const Node& node : buses.items()) {
    node.expect_keys({"name", "interface", "bitrate"});
    BusConfig bus;
    bus.name = node.require("name").as<std::string>();
    bus.interface = node.require("interface").as<std::string>();
    bus.bitrate = node.get("bitrate", 1'000'000);
    if (bus.bitrate <= 0 || bus.bitrate > 1'000'000) {
      node.require("bitrate").fail("must be in (0, 1000000]");
    }
    config.buses.push_back(bus);
  }

  const Node joints = root.require("joints");
  if (!joints.is_sequence() || joints.size() == 0) joints.fail("must be a non-empty list");
  for (const Node& j : joints.items()) {
    j.expect_keys({"name", "bus", "node", "encoder_counts_per_rad", "gear_ratio", "direction",
                   "offset_rad", "motor_rated_torque_nm", "rotor_inertia_kgm2", "kp", "kd",
                   "position_min_rad", "position_max_rad", "velocity_max_rad_s", "effort_max_nm"});
    JointConfig joint;
    joint.name = j.require("name").as<std::string>();
    const std::string of = " (joint " + joint.name + ")";
    const Node bus_node = j.require("bus");
    const auto bus_name = bus_node.as<std::string>();
    bool found = false;
    for (std::size_t b = 0; b < config.buses.size(); ++b) {
      if (config.buses[b].name == bus_name) {
        joint.bus = b;
        found = true;
      }
    }
    if (!found) bus_node.fail("unknown bus '" + bus_name + "'" + of);
    const Node node_id = j.require("node");
    const int node = node_id.as<int>();
    if (node < 1 || node > 127) node_id.fail("must be in 1..127" + of);
    joint.node = static_cast<std::uint8_t>(node);
    joint.encoder_counts_per_rad = j.require("encoder_counts_per_rad").as<double>();
    joint.gear_ratio = j.require("gear_ratio").as<double>();
    joint.direction = j.get("direction", 1);
    joint.offset_rad = j.get("offset_rad", 0.0);
    joint.motor_rated_torque_nm = j.require("motor_rated_torque_nm").as<double>();
    joint.rotor_inertia_kgm2 = j.get("rotor_inertia_kgm2", 0.0);
    joint.gains.kp = j.require("kp").as<double>();
    joint.gains.kd = j.require("kd").as<double>();
    joint.limits.position_min = j.require("position_min_rad").as<double>();
    joint.limits.position_max = j.require("position_max_rad").as<double>();
    joint.limits.velocity_max = j.require("velocity_max_rad_s").as<double>();
    joint.limits.effort_max = j.require("effort_max_nm").as<double>();
    if (!(joint.encoder_counts_per_rad > 0.0) || !(joint.gear_ratio > 0.0) ||
        !(joint.motor_rated_torque_nm > 0.0)) {
      j.fail("encoder_counts_per_rad, gear_ratio and motor_rated_torque_nm must be > 0" + of);
    }
    if (joint.direction != 1 && joint.direction != -1) {
      j.require("direction").fail("must be 1 or -1" + of);
    }
    if (!(joint.limits.position_min < joint.limits.position_max) ||
        !(joint.limits.velocity_max > 0.0) || !(joint.limits.effort_max > 0.0)) {
      j.fail("need position_min_rad < position_max_rad, velocity and effort limits > 0" + of);
    }
    if (joint.gains.kp < 0.0 || joint.gains.kp > 65535.0 || joint.gains.kd < 0.0 ||
        joint.gains.kd > 655.35) {
      j.fail(
          "kp must be in [0, 65535] N·m/rad and kd in [0, 655.35] N·m·s/rad (the gain PDO's "
          "range)" +
          of);
    }
    config.joints.push_back(joint);
  }

  if (const auto sensors = root.optional("sensors")) {
    if (!sensors->is_sequence()) sensors->fail("must be a list");
    for (const Node& n : sensors->items()) {
      n.expect_keys({"kind", "contact", "link", "frame", "bus", "node", "scale_1", "scale_2"});
      SensorNodeConfig sensor;
      const Node kind = n.require("kind");
      const auto kind_name = kind.as<std::string>();
      if (kind_name == "imu") {
        sensor.kind = SensorNodeConfig::Kind::imu;
      } else if (kind_name == "force_torque") {
        sensor.kind = SensorNodeConfig::Kind::force_torque;
        sensor.contact = n.require("contact").as<std::string>();
        sensor.frame = n.require("frame").as<std::string>();
      } else {
        kind.fail("must be imu or force_torque");
      }
      sensor.link = n.require("link").as<std::string>();
      const Node bus_node = n.require("bus");
      const auto bus_name = bus_node.as<std::string>();
      bool found = false;
      for (std::size_t b = 0; b < config.buses.size(); ++b) {
        if (config.buses[b].name == bus_name) {
          sensor.bus = b;
          found = true;
        }
      }
      if (!found) bus_node.fail("unknown bus '" + bus_name + "'");
      const Node node_id = n.require("node");
      const int node = node_id.as<int>();
      if (node < 1 || node > 127) node_id.fail("must be in 1..127");
      sensor.node = static_cast<std::uint8_t>(node);
      sensor.scale_1 = n.require("scale_1").as<double>();
      sensor.scale_2 = n.require("scale_2").as<double>();
      if (!(sensor.scale_1 > 0.0) || !(sensor.scale_2 > 0.0)) n.fail("scales must be > 0");
      const bool imu = sensor.kind == SensorNodeConfig::Kind::imu;
      if (imu && !config.sensors.empty()) n.fail("the IMU must come first, and only once");
      if (!imu && config.sensors.empty()) n.fail("the IMU must come first");
      config.sensors.push_back(sensor);
    }
  }
  check_configuration(config);
  return config;
}

SensorLayout CanConfig::sensor_layout() const {
  SensorLayout layout;
  if (sensors.empty()) return layout;
  layout.imu_link = sensors.front().link;
  for (std::size_t i = 1; i < sensors.size(); ++i) {
    layout.force_sensors.push_back({sensors[i].contact, sensors[i].link, sensors[i].frame});
  }
  return layout;
}

double bus_load(const CanConfig& config, std::size_t bus, double rate_hz) {
  std::size_t drives = 0;
  for (const auto& joint : config.joints) drives += joint.bus == bus ? 1 : 0;
  std::size_t sensors = 0;
  for (const auto& sensor : config.sensors) sensors += sensor.bus == bus ? 1 : 0;
  const double cyclic_bits = frame_bits_worst_case(0) +
                             static_cast<double>(drives) * 4.0 * frame_bits_worst_case(8) +
                             static_cast<double>(sensors) * 2.0 * frame_bits_worst_case(6);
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
    for (const auto& sensor : config.sensors) {
      if (sensor.bus != b) continue;
      if (!nodes.insert(sensor.node).second || sensor.node == config.master_node) {
        problems << "bus '" << config.buses[b].name << "': sensor node " << int(sensor.node) << " ("
                 << sensor.link << ") clashes with another node; ";
      }
    }
    const double load = bus_load(config, b, config.rate_hz);
    if (load > config.max_bus_load) {
      problems << "bus '" << config.buses[b].name << "' ("
               << config.buses[b].interface << "): computed load "
               << std::lround(load * 1000.0) / 10.0 << " % at " << config.rate_hz << " Hz exceeds "
               << config.max_bus_load * 100.0 << " % with " << nodes.size() << " nodes at "
               << config.buses[b].bitrate
               << " bit/s; move joints to another bus or lower the rate; ";
    }
  }
  const std::string text = problems.str();
  if (!text.empty()) throw std::runtime_error(config.source + ": " + text);
}

}  // namespace mcpc::hardware::can
