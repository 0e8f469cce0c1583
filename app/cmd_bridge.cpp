// `mcpc bridge`: the robot-side process. Subscribes to joint references over DDS, drives the
// hardware backend at its servo period and publishes joint states and the bridge status.
#include <CLI/CLI.hpp>

#include <algorithm>
#include <atomic>
#include <csignal>
#include <cstdlib>
#include <filesystem>
#include <iostream>
#include <memory>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <string_view>

#include "cli_parse.hpp"
#include "command.hpp"
#include "mcpc/bridge/bridge.hpp"
#include "mcpc/bridge/loopback_backend.hpp"
#include "mcpc/dds/log.hpp"
#include "mcpc/hardware/backends.hpp"
#include "mcpc/rt/clock.hpp"
#include "mcpc/rt/handoff.hpp"
#include "mcpc/rt/latency_histogram.hpp"
#include "mcpc/rt/thread.hpp"
#if __has_include("mcpc/planner/scenario.hpp")
#include "scenario_world.hpp"
#define MCPC_BRIDGE_HAS_SCENARIO 1
#endif

namespace mcpc::app {
namespace {

std::atomic<bool> stop_requested{false};

extern "C" void request_stop(int /*signal*/) {
  stop_requested.store(true);
}

// The command line: the configuration file first, then whatever the options override.
struct Options {
  std::string backend = "loopback";
  std::string config_path = std::string(MCPC_CONFIG_DIR) + "/dds/bridge.yaml";
  double duration_s = 0.0;
  bool quiet = false;
  bool guarded = false;  // no effect: every backend is guarded
  std::optional<unsigned> domain;
  std::optional<std::string> topic_suffix, reliability, tick, receive, cpu;
  std::optional<double> stop_after_s, period_ms;
  std::optional<int> hold_after, realtime_priority;
  std::optional<std::size_t> joints;
  std::string scenario;             // the mock's world
  std::vector<std::string> pushes;  // N@T[:dir]
  std::optional<std::string> base_source;
};

nlohmann::json to_json(const dds::BridgeStatusMessage& s) {
  return {{"mode", dds::to_string(s.mode)},
          {"plan_id", s.plan_id},
          {"last_reference_seq", s.last_reference_seq},
          {"references_received", s.references_received},
          {"references_applied", s.references_applied},
          {"references_superseded", s.references_superseded},
          {"sequence_gaps", s.sequence_gaps},
          {"rejected",
           {{"stale_sequence", s.rejected_stale},
            {"joint_count", s.rejected_joint_count},
            {"non_finite", s.rejected_non_finite},
            {"position_limit", s.rejected_position_limit},
            {"velocity_limit", s.rejected_velocity_limit},
            {"torque_limit", s.rejected_torque_limit},
            {"gain_scale", s.rejected_gain_scale}}},
          {"controllers_matched", s.controllers_matched},
          {"incompatible_qos", s.incompatible_qos},
          {"last_incompatible_policy", s.last_incompatible_policy},
          {"watchdog_holds", s.watchdog_holds},
          {"watchdog_stops", s.watchdog_stops},
          {"resumes", s.resumes},
          {"hardware_errors", s.hardware_errors},
          {"hardware_alarms", s.hardware_alarms},
          {"servo_ticks", s.servo_ticks},
          {"deadline_misses", s.deadline_misses},
          {"motion_time_s", s.motion_time_s},
          {"robot_ready", s.robot_ready},
          {"fallen", s.fallen},
          {"pushes_applied", s.pushes_applied},
          {"last_event", s.last_event}};
}

// The robot the bridge drives, always behind the hardware layer's HardwareInterface and its
// safety rules: the loopback stand-in (gains from the bridge configuration) or one of the hardware
// layer's backends by name (hardware::make_backend; hrp2 takes the CAN map named by the bridge
// configuration's hardware_config). The servo map's servo_cpu goes into `config`.
std::unique_ptr<hardware::HardwareInterface> make_robot(const std::string& name,
                                                        const std::string& config_path,
                                                        bridge::BridgeConfig& config,
                                                        const bridge::LoopbackOptions& loopback,
                                                        const hardware::World* world) {
  hardware::BackendSetup setup;
  if (name == "loopback") {
    if (world != nullptr)
      throw std::invalid_argument("--scenario needs --backend mock or hrp2-sim");
    setup.backend = std::make_unique<bridge::LoopbackBackend>(loopback);
    setup.gains.assign(loopback.joint_count, config.gains);
  } else {
    if (name == "hrp2" && config.hardware_config.empty()) {
      throw std::runtime_error(config_path + ": hardware_config must name the hrp2 CAN map");
    }
    if (world != nullptr && name == "hrp2") {
      throw std::invalid_argument("--scenario needs --backend mock or hrp2-sim, not hrp2");
    }
    setup = hardware::make_backend(name, name == "hrp2" ? config.hardware_config : "", world);
    config.servo_cpu = setup.servo_cpu;
    if (config.robot_yaml.empty()) config.robot_yaml = setup.robot_yaml;
  }
  auto robot =
      std::make_unique<hardware::HardwareInterface>(std::move(setup.backend), setup.safety);
  robot->set_gains(setup.gains);
  robot->configure();
  return robot;
}

int run_bridge(const Options& options) {
  bridge::BridgeConfig config;
  bridge::LoopbackOptions loopback;
  bridge::load_bridge_config(options.config_path, config);
  bridge::load_loopback_options(options.config_path, loopback);
  // std::invalid_argument from the parsers below names the option's value; main prints it.
  if (options.domain) config.domain_id = static_cast<dds_domainid_t>(*options.domain);
  if (options.topic_suffix) config.topic_suffix = *options.topic_suffix;
  if (options.reliability) config.reliability = dds::parse_reliability(*options.reliability);
  if (options.stop_after_s) config.stop_after_s = *options.stop_after_s;
  if (options.hold_after) config.hold_after_missed_periods = *options.hold_after;
  if (options.joints) loopback.joint_count = *options.joints;
  if (options.period_ms) loopback.period_s = *options.period_ms * 1e-3;
  if (options.tick) config.tick = bridge::parse_tick_source(*options.tick);
  if (options.receive) config.receive = dds::parse_receive_mode(*options.receive);
  if (options.cpu) {
    try {
      config.cpu_affinity = rt::parse_cpu_list(*options.cpu);
    } catch (const std::invalid_argument& error) {
      throw std::invalid_argument(std::string("--cpu: ") + error.what());
    }
  }
  if (options.realtime_priority) config.realtime_priority = *options.realtime_priority;
  if (options.base_source) config.base_source = bridge::parse_base_source(*options.base_source);
  std::vector<bridge::Push> pushes;
  for (const std::string& text : options.pushes) pushes.push_back(bridge::parse_push(text));
  std::optional<hardware::World> world;
  if (!options.scenario.empty()) {
#if defined(MCPC_BRIDGE_HAS_SCENARIO)
    const planner::Scenario scenario = planner::load_scenario(options.scenario);
    world = world_from_scenario(scenario);
    for (const auto& contact : world->contacts) config.scenario_contacts.push_back(contact.name);
#else
    throw std::invalid_argument("--scenario: this build has no scenario layer");
#endif
  }
  if (std::getenv("CYCLONEDDS_URI") == nullptr && !config.dds_profile.empty()) {
    const std::string uri = "file://" + std::filesystem::absolute(config.dds_profile).string();
    setenv("CYCLONEDDS_URI", uri.c_str(), 1);
  }
  if (options.quiet) dds::set_log_enabled(false);
  // Before any thread exists (Cyclone's included), so that all of them inherit it.
  try {
    rt::set_cpu_affinity(config.cpu_affinity);
  } catch (const std::invalid_argument& error) {
    throw std::invalid_argument(std::string("cpu_affinity (") + options.config_path +
                                " or --cpu): " + error.what());
  }

  if (config.realtime_priority > 0) {
    // Cyclone DDS creates its own threads (receive, timed events) with the domain; they inherit
    // the creating thread's policy, so they get a real-time priority below the bridge's threads.
    // The servo loop raises this thread to realtime_priority when it starts.
    if (!rt::set_fifo_priority(pthread_self(), std::max(1, config.realtime_priority - 3))) {
      dds::log_line("SCHED_FIFO refused; running with the default scheduler");
    }
  }
  const std::unique_ptr<hardware::HardwareInterface> robot =
      make_robot(options.backend, options.config_path, config, loopback, world ? &*world : nullptr);
  bridge::Bridge bridge(*robot, config);
  for (const bridge::Push& push : pushes) bridge.schedule_push(push);
  if (world) {
    std::string names;
    for (const auto& c : world->contacts) names += " " + c.name;
    dds::log_line("world of " + options.scenario + ": " + std::to_string(world->obstacles.size()) +
                  " obstacle(s); contact bodies (active_contacts bits 0..):" + names);
  }
  std::signal(SIGINT, request_stop);
  std::signal(SIGTERM, request_stop);
  dds::log_line("bridge up: backend " + std::string(robot->backend().name()) + ", " +
                std::to_string(robot->joint_count()) + " joints, period " +
                std::to_string(robot->period_s() * 1e3) + " ms, topics suffix '" +
                config.topic_suffix + "', " + std::string(dds::to_string(config.reliability)));
  bridge.run(stop_requested, options.duration_s);
  nlohmann::json final_status = to_json(bridge.status());
  const auto stage = [](const rt::LatencyHistogram::Summary& s) {
    return nlohmann::json{
        {"count", s.count}, {"p50", s.p50_us}, {"p99", s.p99_us}, {"max", s.max_us}};
  };
  const bridge::Bridge::Latency latency = bridge.latency();
  final_status["latency_us"] = {{"reference_to_tick", stage(latency.reference_to_tick)},
                                {"tick_to_state", stage(latency.tick_to_state)},
                                {"state_handover", stage(latency.state_handover)}};
  std::cout << final_status.dump() << std::endl;
  return 0;
}

Action setup_bridge(CLI::App& cli) {
  auto o = std::make_shared<Options>();
  cli.description(
      "Subscribes to rt/mcpc/joint_reference, drives the backend at its servo period and\n"
      "publishes rt/joint_states (ROS 2 sensor_msgs/JointState) and rt/mcpc/bridge_status.\n"
      "References are validated (joint count, NaN, limits); rejected ones never reach the\n"
      "hardware. Every backend runs behind the hardware layer's HardwareInterface and its\n"
      "safety rules (servo-on gain ramp, command checks, tracking error). Watchdog: after\n"
      "--hold-after missed periods (3) it holds the last position with zero feed-forward,\n"
      "after --stop-after seconds (0.5) it stops the robot, and it resumes on a fresh\n"
      "reference. Runs until SIGINT/SIGTERM or --duration, then prints its final status as one\n"
      "JSON line, with latency_us: where a reference's time went inside the bridge\n"
      "(reference_to_tick, tick_to_state, state_handover; p50/p99/max).");
  cli.add_option("--backend", o->backend,
                 "loopback: in-process stand-in echoing commands; mock: the simulated robot "
                 "(MuJoCo, config/hardware/mock.yaml); hrp2-sim: the same behind the CAN layer "
                 "and simulated CiA 402 drives; hrp2: SocketCAN servos (hardware_config in FILE)")
      ->check(CLI::IsMember({"loopback", "mock", "hrp2-sim", "hrp2"}))
      ->capture_default_str();
  cli.add_option("--config", o->config_path,
                 "bridge YAML; its dds_profile is used when CYCLONEDDS_URI is unset")
      ->capture_default_str();
  cli.add_option("--domain", o->domain, "DDS domain id");
  cli.add_option("--topic-suffix", o->topic_suffix, "appended to every topic name");
  cli.add_option("--reliability", o->reliability, "reliable or best_effort")
      ->check(CLI::IsMember({"reliable", "best_effort"}));
  cli.add_option("--duration", o->duration_s, "seconds to run (0: until SIGINT/SIGTERM)")
      ->check(CLI::Range(0.0, 1e6));
  cli.add_option("--stop-after", o->stop_after_s, "watchdog: seconds without a reference")
      ->check(mcpc::cli::positive);
  cli.add_option("--hold-after", o->hold_after, "watchdog: missed periods before holding")
      ->check(mcpc::cli::positive);
  cli.add_option("--joints", o->joints, "loopback joint count")->check(mcpc::cli::positive);
  cli.add_option("--period-ms", o->period_ms, "loopback servo period")->check(mcpc::cli::positive);
  cli.add_option("--tick", o->tick,
                 "period (default), or reference: tick on each reference (benchmark only)")
      ->check(CLI::IsMember({"period", "reference"}));
  cli.add_option("--receive", o->receive,
                 "listener (default): references taken on Cyclone's receive thread; waitset: on "
                 "the bridge's own waitset thread")
      ->check(CLI::IsMember({"listener", "waitset"}));
  cli.add_option("--realtime-priority", o->realtime_priority,
                 "SCHED_FIFO priority of the servo thread (DDS threads just below it); 0: "
                 "default scheduler")
      ->check(CLI::Range(0, 99));
  cli.add_option("--cpu", o->cpu,
                 "CPUs the whole process runs on, e.g. 1 or 0,2 (config cpu_affinity; default: "
                 "all). One CPU keeps the reference -> state hand-overs on an awake CPU "
                 "(docs/bridge.md)");
  cli.add_option("--scenario", o->scenario,
                 "mock, hrp2-sim: the scenario's obstacles become the simulated world and its "
                 "contact bodies the ones allowed to touch it (fall rule, docs/bridge.md)")
      ->check(CLI::ExistingFile);
  cli.add_option("--push", o->pushes,
                 "N@T[:+x|-x|+y|-y]: a horizontal force of N newtons for 0.1 s on the mock's base "
                 "at the motion's own time T (docs/bridge.md); +x by default; repeatable");
  cli.add_option("--base-source", o->base_source,
                 "what rt/mcpc/base_state carries: estimate (default: the robot side's "
                 "estimator) or truth (the simulator's ground truth, also on rt/mcpc/base_truth)")
      ->check(CLI::IsMember({"estimate", "truth"}));
  cli.add_flag("--guarded", o->guarded,
               "accepted for old scripts: every backend runs behind the HardwareInterface");
  cli.add_flag("--quiet", o->quiet, "no log lines on stderr");
  return [o] { return run_bridge(*o); };
}

}  // namespace

MCPC_REGISTER_CLI_COMMAND(bridge, "bridge",
                          "robot-side DDS bridge: references in, joint states out", setup_bridge);

}  // namespace mcpc::app
