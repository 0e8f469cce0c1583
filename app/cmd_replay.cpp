// `mcpc replay MOTION --backend mock|hrp2-sim [--inproc] [-o DIR]`: streams a motion's joint
// references at the servo rate to the mock robot and reports tracking error, base drift, contact
// slip and whether the robot fell (replay.json, replay.csv, replay.png in DIR). In process the
// session is hardware::session::replay_motion; over DDS, replay_over_dds (replay_dds.cpp).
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
  const nlohmann::json report = {
      {"motion", o.motion},
      {"backend", o.backend},
      {"mode", "inproc"},
      {"fell", r.fell},
      {"completed", r.completed},
      {"stop_reason", r.stop_reason},
      {"max_tracking_error_rad", r.max_tracking_rad},
      {"max_tracking_error_joint", r.max_tracking_joint},
      {"max_base_drift_m", r.max_drift_m},
      {"max_contact_slip_m", r.max_slip_m},
      {"final_base_height_m", r.final_base_height_m},
      {"motion_duration_s", r.motion_duration_s},
      {"blend_s", r.blend_s},
      {"servo_rate_hz", r.servo_rate_hz},
      {"physics_rate_hz", options.physics_rate_hz},
      {"alarms", r.alarms},
      {"cycles", r.samples.size()},
      {"read_mean_us", r.read_mean_us},
      {"write_mean_us", r.write_mean_us},
  };
  write_replay_outputs(o.out, r.samples, r.joint_names, report, !o.no_plots);
#if defined(MCPC_HAVE_VIEWER)
  viewer::write_output_report(o.out, std::cerr);
#endif
  return !r.fell && r.completed ? 0 : 1;
}
#endif

int run_replay(const ReplayOptions& o) {
  if (!o.inproc) {
#if defined(MCPC_HAVE_BRIDGE)
    DdsReplayOptions dds;
    dds.motion_path = o.motion;
    dds.out_dir = o.out;
    dds.mock_config = o.config;
    dds.domain = o.domain;
    dds.topic_suffix = o.topic_suffix;
    dds.plots = !o.no_plots;
    if (o.settle_s >= 0.0) dds.settle_s = o.settle_s;
    return replay_over_dds(dds);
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
