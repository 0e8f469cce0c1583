#include <yaml-cpp/yaml.h>

#include <filesystem>
#include <stdexcept>

#include "mcpc/bridge/bridge.hpp"
#include "mcpc/bridge/loopback_backend.hpp"

namespace mcpc::bridge {
namespace {

template <class T>
void read_key(const YAML::Node& node, const char* key, const std::string& where, T& out) {
  const YAML::Node value = node[key];
  if (!value) return;
  try {
    out = value.as<T>();
  } catch (const YAML::Exception& error) {
    throw std::runtime_error(where + key + ": " + error.what());
  }
}

YAML::Node load_file(const std::string& path) {
  try {
    return YAML::LoadFile(path);
  } catch (const YAML::Exception& error) {
    throw std::runtime_error(path + ": " + error.what());
  }
}

// `relative` against the folder of the file `path`, unless it is absolute or empty.
std::string resolve(const std::string& path, const std::string& relative) {
  if (relative.empty() || std::filesystem::path(relative).is_absolute()) return relative;
  return (std::filesystem::path(path).parent_path() / relative).lexically_normal().string();
}

}  // namespace

TickSource parse_tick_source(const std::string& text) {
  if (text == "period") return TickSource::period;
  if (text == "reference") return TickSource::reference;
  throw std::invalid_argument("tick must be 'period' or 'reference', not '" + text + "'");
}

void load_loopback_options(const std::string& path, LoopbackOptions& options) {
  const YAML::Node root = load_file(path);
  const YAML::Node loopback = root["loopback"];
  if (!loopback) return;
  const std::string where = path + ": loopback.";
  read_key(loopback, "joints", where, options.joint_count);
  read_key(loopback, "period_s", where, options.period_s);
  read_key(loopback, "position_min_rad", where, options.limits.position_min_rad);
  read_key(loopback, "position_max_rad", where, options.limits.position_max_rad);
  read_key(loopback, "velocity_max_rad_s", where, options.limits.velocity_max_rad_s);
  read_key(loopback, "effort_max_nm", where, options.limits.effort_max_nm);
}

void load_bridge_config(const std::string& path, BridgeConfig& config) {
  const YAML::Node root = load_file(path);
  const std::string where = path + ": ";
  int domain = static_cast<int>(config.domain_id == DDS_DOMAIN_DEFAULT ? -1 : config.domain_id);
  read_key(root, "domain_id", where, domain);
  config.domain_id = domain < 0 ? DDS_DOMAIN_DEFAULT : static_cast<dds_domainid_t>(domain);
  read_key(root, "topic_suffix", where, config.topic_suffix);
  std::string reliability(to_string(config.reliability));
  read_key(root, "reliability", where, reliability);
  try {
    config.reliability = dds::parse_reliability(reliability);
  } catch (const std::invalid_argument& error) {
    throw std::runtime_error(where + "reliability: " + error.what());
  }
  read_key(root, "status_period_s", where, config.status_period_s);
  std::string receive = to_string(config.receive);
  read_key(root, "receive", where, receive);
  try {
    config.receive = dds::parse_receive_mode(receive);
  } catch (const std::invalid_argument& error) {
    throw std::runtime_error(where + "receive: " + error.what());
  }
  read_key(root, "frame_id", where, config.frame_id);
  read_key(root, "realtime_priority", where, config.realtime_priority);
  if (config.realtime_priority < 0 || config.realtime_priority > 99) {
    throw std::runtime_error(where + "realtime_priority must be in [0, 99]");
  }
  read_key(root, "cpu_affinity", where, config.cpu_affinity);
  for (const int cpu : config.cpu_affinity) {
    if (cpu < 0) throw std::runtime_error(where + "cpu_affinity: CPU numbers are >= 0");
  }
  read_key(root, "dds_profile", where, config.dds_profile);
  config.dds_profile = resolve(path, config.dds_profile);
  read_key(root, "hardware_config", where, config.hardware_config);
  config.hardware_config = resolve(path, config.hardware_config);
  if (const YAML::Node watchdog = root["watchdog"]) {
    const std::string inner = where + "watchdog.";
    read_key(watchdog, "hold_after_missed_periods", inner, config.hold_after_missed_periods);
    read_key(watchdog, "stop_after_s", inner, config.stop_after_s);
    read_key(watchdog, "resume_max_position_error_rad", inner,
             config.resume_max_position_error_rad);
  }
  if (const YAML::Node gains = root["gains"]) {
    read_key(gains, "kp", where + "gains.", config.gains.kp);
    read_key(gains, "kd", where + "gains.", config.gains.kd);
  }
  if (config.hold_after_missed_periods < 1) {
    throw std::runtime_error(where + "watchdog.hold_after_missed_periods must be >= 1");
  }
  if (!(config.stop_after_s > 0.0))
    throw std::runtime_error(where + "watchdog.stop_after_s must be > 0");
  if (!(config.status_period_s > 0.0))
    throw std::runtime_error(where + "status_period_s must be > 0");
}

}  // namespace mcpc::bridge
