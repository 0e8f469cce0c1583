// `mcpc replay MOTION --backend mock|hrp2-sim [--inproc] [-o DIR]`: streams a motion's joint
// references at the servo rate to the mock robot and reports tracking error, base drift, contact
// slip and whether the robot fell (replay.json, replay.csv, replay.png in DIR). In process the
// session is hardware::session::replay_motion; over DDS to a running `mcpc bridge`,
// bridge::replay_through_bridge (mcpc_bridge_client).
#include <CLI/CLI.hpp>
#include <nlohmann/json.hpp>

#include <filesystem>
#include <iostream>
#include <memory>
#include <string>

#include "command.hpp"
#include "replay_report.hpp"
#if defined(MCPC_HAVE_VIEWER)
#include "mcpc/viewer/page.hpp"
#endif
#if defined(MCPC_HARDWARE_HAS_MOCK)
#include "mcpc/hardware/session/replay_session.hpp"
#endif
#if defined(MCPC_HAVE_BRIDGE)
#include "mcpc/bridge/remote_replay.hpp"
#endif

namespace mcpc::app {
namespace {

namespace fs = std::filesystem;

struct ReplayOptions {
  std::string motion;
  std::string backend = "mock";
  std::string out = "replay_out";
  std::string config = std::string(MCPC_CONFIG_DIR) + "/hardware/mock.yaml";
  bool inproc = false;
  bool no_plots = false;
  int domain = -1;
  std::string topic_suffix;
  double settle_s = -1.0;
};

#if defined(MCPC_HARDWARE_HAS_MOCK)
int replay_in_process(const ReplayOptions& o) {
  namespace hw = mcpc::hardware;
  const hw::mock::MockOptions options = hw::mock::load_mock_options(o.config);
  const hw::session::ReplayResult r = hw::session::replay_motion(o.motion, o.backend, options);
  if (!r.startup_failure.empty()) {
    std::cerr << "mcpc replay: " << r.startup_failure << "\n";
    return 1;
  }
  if (!r.failure.empty()) std::cerr << "mcpc replay: " << r.failure << "\n";
  nlohmann::json report = replay_report(r, o.motion, o.backend, "inproc");
  report["completed"] = r.completed;
  report["stop_reason"] = r.stop_reason;
  report["physics_rate_hz"] = options.physics_rate_hz;
  report["alarms"] = r.alarms;
  report["read_mean_us"] = r.read_mean_us;
  report["write_mean_us"] = r.write_mean_us;
  write_replay_outputs(o.out, r, report, !o.no_plots);
#if defined(MCPC_HAVE_VIEWER)
  viewer::write_output_report(o.out, std::cerr);
#endif
  return !r.fell && r.completed ? 0 : 1;
}
#endif

#if defined(MCPC_HAVE_BRIDGE)
// The bridge's first joint state can take a while: it starts its robot before it publishes.
constexpr double kWaitForBridge_s = 20.0;

int replay_over_dds(const ReplayOptions& o) {
  namespace hw = mcpc::hardware;
  // The bridge's mock robot runs with this configuration: its servo rate and fall criteria.
  const hw::mock::MockOptions mock = hw::mock::load_mock_options(o.config);
  bridge::BridgeClient client({o.domain, o.topic_suffix, dds::Reliability::reliable});
  std::cerr << "mcpc replay: waiting for `mcpc bridge` on " << client.joint_states_topic() << "\n";
  client.connect(kWaitForBridge_s);
  bridge::RemoteReplayOptions options;
  options.motion_path = o.motion;
  options.servo_rate_hz = mock.rate_hz;
  options.fall_height_m = mock.fall_height_m;
  options.fall_tilt_rad = mock.fall_tilt_rad;
  if (o.settle_s >= 0.0) options.settle_s = o.settle_s;
  const bridge::RemoteReplayResult r = bridge::replay_through_bridge(client, options);
  nlohmann::json report = replay_report(r, o.motion, "mock", "dds");
  report["completed"] = true;
  report["cycles_without_fresh_state"] = r.cycles_without_fresh_state;
  report["references_sent"] = r.references_sent;
  report["references_superseded"] = r.references_superseded;
  report["missed_deadlines"] = r.missed_deadlines;
  write_replay_outputs(o.out, r, report, !o.no_plots);
  return r.fell ? 1 : 0;
}
#endif

int run_replay(const ReplayOptions& o) {
  if (!o.inproc) {
#if defined(MCPC_HAVE_BRIDGE)
    return replay_over_dds(o);
#else
    std::cerr << "mcpc replay: over DDS needs the bridge layer and the mock robot (the model "
                 "layer and MuJoCo), not both in this build\n";
    return 2;
#endif
  }
#if defined(MCPC_HARDWARE_HAS_MOCK)
  return replay_in_process(o);
#else
  std::cerr << "mcpc replay: this build has no mock robot (needs libmujoco)\n";
  return 1;
#endif
}

Action setup_replay(CLI::App& cli) {
  auto o = std::make_shared<ReplayOptions>();
  cli.description(
      "Streams a motion (CSV of timed joint references: t_s, q_<JOINT>, optional v_<JOINT> and\n"
      "tau_<JOINT>; see config/motions/README.md) at the servo rate to the mock robot (MuJoCo\n"
      "physics of the HRP-2-class model) and reports what happened:\n"
      "  DIR/replay.json  fell, max_tracking_error_rad, max_base_drift_m, max_contact_slip_m, ...\n"
      "  DIR/replay.csv   the time series (base pose, tracking error, contact forces, slip)\n"
      "  DIR/replay.png   plots of it (scripts/plot_replay.py, python3-matplotlib)\n"
      "Sequence: servo-on with the gain ramp while the robot hangs from the crane, crane lowered,\n"
      "1 s settling, a 2 s blend to the motion's first sample if needed, the motion, 1 s hold.\n"
      "Measurements start with the motion. Exit status 0 when the robot stayed standing.");
  cli.add_option("MOTION", o->motion, "motion CSV")->required();
  cli.add_option("--backend", o->backend,
                 "mock: the simulated robot, driven directly; hrp2-sim: the HRP-2 CAN layer over "
                 "socket pairs, simulated CiA 402 drives moving the same simulated robot")
      ->check(CLI::IsMember({"mock", "hrp2-sim"}))
      ->capture_default_str();
  cli.add_flag("--inproc", o->inproc,
               "run the robot in this process. Without it the references go over DDS to a "
               "running `mcpc bridge --backend mock` (same --domain and --topic-suffix), which "
               "publishes the robot's joint states and its base state (the mock's ground truth); "
               "the replay first holds the measured posture for --settle seconds (8) while the "
               "bridge's robot comes up");
  cli.add_option("-o,--output", o->out, "output directory")->capture_default_str();
  cli.add_option("--config", o->config, "mock robot configuration")->capture_default_str();
  cli.add_option("--domain", o->domain, "DDS domain (-1: the profile's default)");
  cli.add_option("--topic-suffix", o->topic_suffix, "appended to every topic name");
  cli.add_option("--settle", o->settle_s, "seconds to hold before the motion (over DDS)")
      ->check(CLI::Range(0.0, 1e6));
  cli.add_flag("--no-plots", o->no_plots, "skip replay.png");
  return [o] { return run_replay(*o); };
}

}  // namespace

MCPC_REGISTER_CLI_COMMAND(replay, "replay",
                          "stream a motion to the mock robot and report how it went", setup_replay);

}  // namespace mcpc::app
