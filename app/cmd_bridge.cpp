// `mcpc bridge`: the robot-side process. Subscribes to joint references over DDS, drives the
// hardware backend at its servo period and publishes joint states and the bridge status.
#include <algorithm>
#include <atomic>
#include <csignal>
#include <cstdlib>
#include <filesystem>
#include <iostream>
#include <memory>
#include <nlohmann/json.hpp>
#include <string>
#include <string_view>

#include "command.hpp"
#include "mcpc/bridge/bridge.hpp"
#include "mcpc/bridge/loopback_backend.hpp"
#include "mcpc/dds/log.hpp"
#include "mcpc/hardware/backends.hpp"
#include "mcpc/rt/clock.hpp"
#include "mcpc/rt/handoff.hpp"
#include "mcpc/rt/latency_histogram.hpp"
#include "mcpc/rt/thread.hpp"

namespace mcpc::app {
namespace {

std::atomic<bool> stop_requested{false};

extern "C" void request_stop(int /*signal*/) {
  stop_requested.store(true);
}

struct Options {
  std::string backend = "loopback";
  std::string config_path = std::string(MCPC_CONFIG_DIR) + "/dds/bridge.yaml";
  double duration_s = 0.0;
  bool guarded = false;
  bool quiet = false;
};

std::string need_value(int& i, int argc, char** argv) {
  const std::string name = argv[i];
  if (i + 1 >= argc) throw std::invalid_argument(name + " needs a value");
  return argv[++i];
}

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
          {"last_event", s.last_event}};
}

// The robot the bridge drives, always behind the hardware layer's HardwareInterface and its
// safety rules: the loopback stand-in (gains from the bridge configuration) or one of the hardware
// layer's backends by name (hardware::make_backend; hrp2 takes the CAN map named by the bridge
// configuration's hardware_config). The servo map's servo_cpu goes into `config`.
std::unique_ptr<hardware::HardwareInterface> make_robot(const std::string& name,
                                                        const std::string& config_path,
                                                        bridge::BridgeConfig& config,
                                                        const bridge::LoopbackOptions& loopback) {
  hardware::BackendSetup setup;
  if (name == "loopback") {
    setup.backend = std::make_unique<bridge::LoopbackBackend>(loopback);
    setup.gains.assign(loopback.joint_count, config.gains);
  } else {
    if (name == "hrp2" && config.hardware_config.empty()) {
      throw std::runtime_error(config_path + ": hardware_config must name the hrp2 CAN map");
    }
    setup = hardware::make_backend(name, name == "hrp2" ? config.hardware_config : "");
    config.servo_cpu = setup.servo_cpu;
  }
  auto robot =
      std::make_unique<hardware::HardwareInterface>(std::move(setup.backend), setup.safety);
  robot->set_gains(setup.gains);
  robot->configure();
  return robot;
}

int run_bridge(int argc, char** argv) {
  Options options;
  // The configuration file first, so that the other options override it.
  for (int i = 0; i + 1 < argc; ++i) {
    if (std::string_view(argv[i]) == "--config") options.config_path = argv[i + 1];
  }
  bridge::BridgeConfig config;
  bridge::LoopbackOptions loopback;
  bridge::load_bridge_config(options.config_path, config);
  bridge::load_loopback_options(options.config_path, loopback);

  for (int i = 0; i < argc; ++i) {
    const std::string_view arg = argv[i];
    if (arg == "--config") {
      ++i;
    } else if (arg == "--backend") {
      options.backend = need_value(i, argc, argv);
    } else if (arg == "--domain") {
      config.domain_id = static_cast<dds_domainid_t>(std::stoul(need_value(i, argc, argv)));
    } else if (arg == "--topic-suffix") {
      config.topic_suffix = need_value(i, argc, argv);
    } else if (arg == "--reliability") {
      config.reliability = dds::parse_reliability(need_value(i, argc, argv));
    } else if (arg == "--duration") {
      options.duration_s = std::stod(need_value(i, argc, argv));
    } else if (arg == "--stop-after") {
      config.stop_after_s = std::stod(need_value(i, argc, argv));
    } else if (arg == "--hold-after") {
      config.hold_after_missed_periods = std::stoi(need_value(i, argc, argv));
    } else if (arg == "--joints") {
      loopback.joint_count = std::stoul(need_value(i, argc, argv));
    } else if (arg == "--period-ms") {
      loopback.period_s = std::stod(need_value(i, argc, argv)) * 1e-3;
    } else if (arg == "--tick") {
      config.tick = bridge::parse_tick_source(need_value(i, argc, argv));
    } else if (arg == "--receive") {
      config.receive = dds::parse_receive_mode(need_value(i, argc, argv));
    } else if (arg == "--cpu") {
      config.cpu_affinity = rt::parse_cpu_list(need_value(i, argc, argv));
    } else if (arg == "--realtime-priority") {
      config.realtime_priority = std::stoi(need_value(i, argc, argv));
    } else if (arg == "--guarded") {
      options.guarded = true;
    } else if (arg == "--quiet") {
      options.quiet = true;
    } else {
      throw std::invalid_argument("unknown option '" + std::string(arg) +
                                  "' (see mcpc bridge --help)");
    }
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
      make_robot(options.backend, options.config_path, config, loopback);
  bridge::Bridge bridge(*robot, config);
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

}  // namespace

MCPC_REGISTER_COMMAND(
    bridge, "bridge", "robot-side DDS bridge: references in, joint states out",
    "usage: mcpc bridge [--backend loopback|mock|hrp2-sim|hrp2] [--config FILE]\n"
    "                   [--domain N] [--topic-suffix S] [--reliability R]\n"
    "                   [--duration S] [--stop-after S] [--hold-after N]\n"
    "                   [--joints N] [--period-ms MS] [--tick period|reference]\n"
    "                   [--receive waitset|listener] [--realtime-priority P]\n"
    "                   [--cpu LIST]\n"
    "                   [--guarded] [--quiet]\n\n"
    "Subscribes to rt/mcpc/joint_reference, drives the backend at its servo\n"
    "period and publishes rt/joint_states (ROS 2 sensor_msgs/JointState) and\n"
    "rt/mcpc/bridge_status. References are validated (joint count, NaN,\n"
    "limits); rejected ones never reach the hardware. Watchdog: after\n"
    "--hold-after missed periods (3) it holds the last position with zero\n"
    "feed-forward, after --stop-after seconds (0.5) it stops the robot, and it\n"
    "resumes on a fresh reference. Runs until SIGINT/SIGTERM or --duration,\n"
    "then prints its final status as one JSON line, with latency_us: where a\n"
    "reference's time went inside the bridge (reference_to_tick, tick_to_state,\n"
    "state_handover; p50/p99/max).\n\n"
    "  --config FILE   bridge YAML (default config/dds/bridge.yaml); its\n"
    "                  dds_profile is used when CYCLONEDDS_URI is unset\n"
    "  --backend       loopback: in-process stand-in echoing commands;\n"
    "                  mock: the simulated robot (MuJoCo, config/hardware/mock.yaml);\n"
    "                  hrp2-sim: the same behind the CAN layer and simulated\n"
    "                  CiA 402 drives; hrp2: SocketCAN servos (hardware_config\n"
    "                  in FILE). All but loopback run behind the hardware\n"
    "                  layer's HardwareInterface and its safety rules\n"
    "  --guarded       loopback behind the hardware layer's HardwareInterface\n"
    "                  (the others always are): servo-on ramp, command checks\n"
    "  --joints, --period-ms   loopback joint count and servo period\n"
    "  --tick reference        tick on each reference (benchmark only)\n"
    "  --receive       listener (default): references taken on Cyclone's receive\n"
    "                  thread; waitset: on the bridge's own waitset thread\n"
    "  --realtime-priority P   SCHED_FIFO priority of the servo thread (DDS\n"
    "                  threads just below it); 0: default scheduler\n"
    "  --cpu LIST      CPUs the whole process runs on, e.g. 1 or 0,2 (config\n"
    "                  cpu_affinity; default: all). One CPU keeps the reference ->\n"
    "                  state hand-overs on an awake CPU (docs/bridge.md)\n",
    run_bridge);

}  // namespace mcpc::app
