#include <filesystem>
#include <stdexcept>

#include "mcpc/bridge/bridge.hpp"
#include "mcpc/bridge/loopback_backend.hpp"
#include "mcpc/model/config.hpp"

namespace mcpc::bridge {
namespace {

using model::config::Node;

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
  const auto loopback = Node::load_file(path).optional("loopback");
  if (!loopback) return;
  loopback->expect_keys({"joints", "period_s", "position_min_rad", "position_max_rad",
                         "velocity_max_rad_s", "effort_max_nm"});
  const int joints = loopback->get("joints", static_cast<int>(options.joint_count));
  if (joints < 1) loopback->require("joints").fail("must be >= 1");
  options.joint_count = static_cast<std::size_t>(joints);
  options.period_s = loopback->get("period_s", options.period_s);
  options.limits.position_min = loopback->get("position_min_rad", options.limits.position_min);
  options.limits.position_max = loopback->get("position_max_rad", options.limits.position_max);
  options.limits.velocity_max = loopback->get("velocity_max_rad_s", options.limits.velocity_max);
  options.limits.effort_max = loopback->get("effort_max_nm", options.limits.effort_max);
}

void load_bridge_config(const std::string& path, BridgeConfig& config) {
  const Node root = Node::load_file(path);
  root.expect_keys({"dds_profile", "domain_id", "topic_suffix", "reliability", "receive",
                    "status_period_s", "frame_id", "watchdog", "gains", "loopback",
                    "hardware_config", "realtime_priority", "cpu_affinity"});
  const int domain =
      root.get("domain_id",
               static_cast<int>(config.domain_id == DDS_DOMAIN_DEFAULT ? -1 : config.domain_id));
  config.domain_id = domain < 0 ? DDS_DOMAIN_DEFAULT : static_cast<dds_domainid_t>(domain);
  config.topic_suffix = root.get("topic_suffix", config.topic_suffix);
  if (const auto reliability = root.optional("reliability")) {
    try {
      config.reliability = dds::parse_reliability(reliability->as<std::string>());
    } catch (const std::invalid_argument& error) {
      reliability->fail(error.what());
    }
  }
  config.status_period_s = root.get("status_period_s", config.status_period_s);
  if (!(config.status_period_s > 0.0)) root.require("status_period_s").fail("must be > 0");
  if (const auto receive = root.optional("receive")) {
    try {
      config.receive = dds::parse_receive_mode(receive->as<std::string>());
    } catch (const std::invalid_argument& error) {
      receive->fail(error.what());
    }
  }
  config.frame_id = root.get("frame_id", config.frame_id);
  config.realtime_priority = root.get("realtime_priority", config.realtime_priority);
  if (config.realtime_priority < 0 || config.realtime_priority > 99) {
    root.require("realtime_priority").fail("must be in [0, 99]");
  }
  if (const auto cpus = root.optional("cpu_affinity")) {
    if (!cpus->is_sequence()) cpus->fail("must be a list of CPU numbers, e.g. [1] or [0, 2]");
    config.cpu_affinity.clear();
    for (const Node& cpu : cpus->items()) {
      const int value = cpu.as<int>();
      if (value < 0) cpu.fail("CPU numbers are >= 0");
      config.cpu_affinity.push_back(value);
    }
  }
  config.dds_profile = resolve(path, root.get("dds_profile", config.dds_profile));
  config.hardware_config = resolve(path, root.get("hardware_config", config.hardware_config));
  if (const auto watchdog = root.optional("watchdog")) {
    watchdog->expect_keys(
        {"hold_after_missed_periods", "stop_after_s", "resume_max_position_error_rad"});
    config.hold_after_missed_periods =
        watchdog->get("hold_after_missed_periods", config.hold_after_missed_periods);
    config.stop_after_s = watchdog->get("stop_after_s", config.stop_after_s);
    config.resume_max_position_error_rad =
        watchdog->get("resume_max_position_error_rad", config.resume_max_position_error_rad);
    if (config.hold_after_missed_periods < 1) {
      watchdog->require("hold_after_missed_periods").fail("must be >= 1");
    }
    if (!(config.stop_after_s > 0.0)) watchdog->require("stop_after_s").fail("must be > 0");
  }
  if (const auto gains = root.optional("gains")) {
    gains->expect_keys({"kp", "kd"});
    config.gains.kp = gains->get("kp", config.gains.kp);
    config.gains.kd = gains->get("kd", config.gains.kd);
  }
}

}  // namespace mcpc::bridge
