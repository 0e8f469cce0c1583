// `mcpc replay MOTION --backend mock|hrp2-sim --inproc [-o DIR]`: streams a motion's joint
// references at the servo rate to the mock robot through HardwareInterface and reports tracking
// error, base drift, contact slip and whether the robot fell (replay.json, replay.csv, replay.png
// in DIR).
#include <nlohmann/json.hpp>

#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iomanip>
#include <iostream>
#include <memory>
#include <string>
#include <vector>

#include "command.hpp"
#include "mcpc/hardware/hardware_interface.hpp"
#include "mcpc/hardware/motion.hpp"
#include "replay_report.hpp"
#if defined(MCPC_HAVE_VIEWER)
#include "mcpc/viewer/page.hpp"
#endif
#if defined(MCPC_HARDWARE_HAS_MOCK)
#include <sys/socket.h>

#include "mcpc/hardware/can/can_backend.hpp"
#include "mcpc/hardware/can/drive_simulator.hpp"
#include "mcpc/hardware/mock/mujoco_robot.hpp"
#endif

namespace mcpc::app {
namespace {

namespace fs = std::filesystem;
namespace hw = mcpc::hardware;

constexpr const char* usage_text =
    "usage: mcpc replay MOTION.csv --backend mock|hrp2-sim [--inproc] [-o DIR] [--config FILE]\n"
    "                   [--domain N] [--topic-suffix S] [--settle S] [--no-plots]\n"
    "\n"
    "Streams a motion (CSV of timed joint references: t_s, q_<JOINT>, optional v_<JOINT> and\n"
    "tau_<JOINT>; see config/motions/README.md) at the servo rate to the mock robot (MuJoCo\n"
    "physics of the HRP-2-class model) and reports what happened:\n"
    "  DIR/replay.json  fell, max_tracking_error_rad, max_base_drift_m, max_contact_slip_m, ...\n"
    "  DIR/replay.csv   the time series (base pose, tracking error, contact forces, slip)\n"
    "  DIR/replay.png   plots of it (scripts/plot_replay.py, python3-matplotlib)\n"
    "Sequence: servo-on with the gain ramp while the robot hangs from the crane, crane lowered,\n"
    "1 s settling, a 2 s blend to the motion's first sample if needed, the motion, 1 s hold.\n"
    "Measurements start with the motion. Exit status 0 when the robot stayed standing.\n"
    "\n"
    "  --backend mock   the simulated robot, driven directly\n"
    "  --backend hrp2-sim  the HRP-2 CAN layer over socket pairs, simulated CiA 402 drives\n"
    "                   moving the same simulated robot (whole path; runs in real time)\n"
    "  --inproc         run the robot in this process. Without it the references go over DDS\n"
    "                   to a running `mcpc bridge --backend mock` (same --domain and\n"
    "                   --topic-suffix), which publishes the robot's joint states and its base\n"
    "                   state (the mock's ground truth); the replay first holds the measured\n"
    "                   posture for --settle seconds (8) while the bridge's robot comes up\n"
    "  -o DIR           output directory (default: replay_out)\n"
    "  --config FILE    mock robot configuration (default: config/hardware/mock.yaml)\n"
    "  --no-plots       skip replay.png\n";

#if defined(MCPC_HARDWARE_HAS_MOCK)

// The robot replay drives: the mock backend directly, or (hrp2-sim) the CAN backend over socket
// pairs with the simulated drives, pumped from this thread, moving the same physics.
struct ReplayRobot {
  std::unique_ptr<hw::mock::MujocoRobot> physics_owner;  // hrp2-sim only
  std::unique_ptr<hw::mock::MujocoPlant> plant;
  std::unique_ptr<hw::can::DriveSimulator> drives;
  std::unique_ptr<hw::HardwareInterface> iface;
  hw::mock::MujocoRobot* physics = nullptr;
  void pump() {
    if (drives) drives->process();
  }
};

ReplayRobot make_robot(const std::string& backend, const hw::mock::MockOptions& options) {
  ReplayRobot r;
  if (backend == "mock") {
    auto mock = std::make_unique<hw::mock::MockBackend>(options);
    r.physics = &mock->robot();
    const hw::SafetyConfig safety = mock->robot().servo_map().safety;
    const auto gains = mock->robot().gains();
    r.iface = std::make_unique<hw::HardwareInterface>(std::move(mock), safety);
    r.iface->set_gains(gains);
    return r;
  }
  r.physics_owner = std::make_unique<hw::mock::MujocoRobot>(options);
  r.physics = r.physics_owner.get();
  r.plant = std::make_unique<hw::mock::MujocoPlant>(*r.physics);
  const hw::can::CanConfig& config = r.physics->servo_map();
  std::vector<int> master, drives;
  for (std::size_t b = 0; b < config.buses.size(); ++b) {
    int pair[2];
    if (::socketpair(AF_UNIX, SOCK_SEQPACKET, 0, pair) != 0) throw std::runtime_error("socketpair");
    master.push_back(pair[0]);
    drives.push_back(pair[1]);
  }
  r.drives = std::make_unique<hw::can::DriveSimulator>(config, drives, r.plant.get());
  r.drives->set_positions(r.physics->half_sitting());
  r.iface = std::make_unique<hw::HardwareInterface>(
      std::make_unique<hw::can::CanBackend>(config, master), config.safety);
  r.iface->set_gains(config.joint_gains());
  return r;
}

int replay(const std::string& motion_path, const std::string& backend_name, const fs::path& out_dir,
           const std::string& config, bool plots) {
  const hw::mock::MockOptions options = hw::mock::load_mock_options(config);
  ReplayRobot rig = make_robot(backend_name, options);
  hw::HardwareInterface& robot = *rig.iface;
  const hw::SafetyConfig safety = robot.safety();
  const hw::Motion motion = hw::load_motion(motion_path, robot.joint_names());
  robot.configure();
  const std::size_t n = robot.joint_count();
  const double dt = robot.period_s();
  hw::JointState state = robot.make_state();
  hw::JointCommand command = robot.make_command();

  auto fail = [&](const std::string& phase) {
    std::cerr << "mcpc replay: " << phase << ": " << hw::to_string(robot.state()) << ", alarms 0x"
              << std::hex << robot.alarms() << std::dec << " (joint " << robot.first_bad_joint()
              << ")\n";
  };
  (void)robot.wait_for_period();
  rig.pump();
  if (robot.read(state) != hw::Result::ok || robot.activate() != hw::Result::ok) {
    fail("servo on");
    return 1;
  }
  command.position_rad = state.position_rad;
  auto cycle = [&]() -> hw::Result {
    (void)robot.wait_for_period();
    rig.pump();  // the drives answer the SYNC (hrp2-sim)
    const hw::Result r = robot.read(state);
    rig.pump();  // heartbeats
    // The mock backend lowers its crane itself; behind the CAN layer the physics does not know
    // about servo-on, so the crane is released here at the same time.
    if (rig.drives && rig.physics->crane_engaged() &&
        rig.physics->ground_truth().time_s >= options.crane_release_after_s) {
      rig.physics->release_crane();
    }
    if (r != hw::Result::ok) return r;
    return robot.write(command);
  };
  // Servo-on ramp on the crane, crane lowered, settle.
  const double lowered_s =
      options.crane ? options.crane_release_after_s + options.crane_lower_s : 0.0;
  const double prepare_s = std::max(safety.servo_on_ramp_s, lowered_s) + 1.0;
  for (double t = 0.0; t < prepare_s; t += dt) {
    if (cycle() != hw::Result::ok) {
      fail("servo on / crane lowering");
      return 1;
    }
  }

  const auto& truth = rig.physics->ground_truth();
  if (truth.feet.size() < 2) throw std::runtime_error("the mock robot has fewer than two feet");
  const std::vector<double> hold = state.position_rad;
  auto feet_now = [&truth] {
    std::array<ReplayRecorder::Foot, 2> feet;
    for (std::size_t f = 0; f < 2; ++f) {
      feet[f] = {truth.feet[f].position, truth.feet[f].force_world[2], truth.feet[f].in_contact};
    }
    return feet;
  };

  // Blend to the first sample when the robot is not already there.
  const ReplayTrajectory trajectory(motion, hold);
  const double blend_s = trajectory.blend_s();
  const double total_s = trajectory.total_s();

  ReplayRecorder recorder(truth.base_position, {truth.feet[0].position, truth.feet[1].position},
                          static_cast<std::size_t>(total_s / dt) + 2);
  bool fell = false, completed = true;
  std::vector<double> q_ref = hold, v_ref(n), tau_ref(n);
  std::vector<double> sent = state.position_rad;  // the reference the last state answers to
  std::string stop_reason;
  for (double t = 0.0; t < total_s; t += dt) {
    trajectory.sample(t, q_ref, v_ref, tau_ref);
    command.position_rad = q_ref;
    command.velocity_rad_s = v_ref;
    command.torque_ff_nm = tau_ref;
    const hw::Result r = cycle();
    recorder.record(t, truth.base_position, truth.base_quaternion, feet_now(), state.position_rad,
                    sent);
    sent = q_ref;
    fell = fell || truth.fallen;
    if (r != hw::Result::ok) {
      completed = false;
      stop_reason = std::string(hw::to_string(r));
      fail("during the motion");
      break;
    }
  }

  const auto& stats = robot.stats();
  nlohmann::json report = {
      {"motion", motion_path},
      {"backend", backend_name},
      {"mode", "inproc"},
      {"fell", fell},
      {"completed", completed},
      {"stop_reason", stop_reason},
      {"max_tracking_error_rad", recorder.max_tracking_rad()},
      {"max_tracking_error_joint",
       recorder.max_tracking_joint() >= 0
           ? robot.joint_names()[static_cast<std::size_t>(recorder.max_tracking_joint())]
           : ""},
      {"max_base_drift_m", recorder.max_drift_m()},
      {"max_contact_slip_m", recorder.max_slip_m()},
      {"final_base_height_m", truth.base_position[2]},
      {"motion_duration_s", motion.duration_s()},
      {"blend_s", blend_s},
      {"servo_rate_hz", 1.0 / dt},
      {"physics_rate_hz", options.physics_rate_hz},
      {"alarms", robot.alarms()},
      {"cycles", recorder.samples().size()},
      {"read_mean_us", stats.read.mean_ns * 1e-3},
      {"write_mean_us", stats.write.mean_ns * 1e-3},
  };
  write_replay_outputs(out_dir, recorder.samples(), robot.joint_names(), report, plots);
#if defined(MCPC_HAVE_VIEWER)
  viewer::write_output_report(out_dir, std::cerr);
#endif
  (void)robot.shutdown();
  return !fell && completed ? 0 : 1;
}

#endif

int run_replay(int argc, char** argv) {
  if (wants_help(argc, argv)) {
    std::cout << usage_text;
    return 0;
  }
  std::string motion, backend = "mock", out = "replay_out";
  std::string config = std::string(MCPC_CONFIG_DIR) + "/hardware/mock.yaml";
  bool inproc = false, plots = true;
  // Used by the replay over DDS only, which some builds leave out.
  [[maybe_unused]] int domain = -1;
  std::string topic_suffix;
  [[maybe_unused]] double settle_s = -1.0;
  for (int i = 0; i < argc; ++i) {
    const std::string arg = argv[i];
    auto value = [&](const char* name) -> std::string {
      if (i + 1 >= argc) throw std::invalid_argument(std::string(name) + " needs a value");
      return argv[++i];
    };
    if (arg == "--backend") {
      backend = value("--backend");
    } else if (arg == "-o" || arg == "--output") {
      out = value("-o");
    } else if (arg == "--config") {
      config = value("--config");
    } else if (arg == "--inproc") {
      inproc = true;
    } else if (arg == "--domain") {
      domain = std::stoi(value("--domain"));
    } else if (arg == "--topic-suffix") {
      topic_suffix = value("--topic-suffix");
    } else if (arg == "--settle") {
      settle_s = std::stod(value("--settle"));
    } else if (arg == "--no-plots") {
      plots = false;
    } else if (!arg.empty() && arg[0] == '-') {
      std::cerr << "mcpc replay: unknown option " << arg << "\n" << usage_text;
      return 2;
    } else if (motion.empty()) {
      motion = arg;
    } else {
      std::cerr << "mcpc replay: one motion only\n" << usage_text;
      return 2;
    }
  }
  if (motion.empty()) {
    std::cerr << usage_text;
    return 2;
  }
  if (backend != "mock" && backend != "hrp2-sim") {
    std::cerr << "mcpc replay: backend '" << backend
              << "' is not replayable here; use --backend mock or hrp2-sim\n";
    return 2;
  }
  if (!inproc) {
#if defined(MCPC_HAVE_BRIDGE)
    DdsReplayOptions dds;
    dds.motion_path = motion;
    dds.out_dir = out;
    dds.mock_config = config;
    dds.domain = domain;
    dds.topic_suffix = topic_suffix;
    dds.plots = plots;
    if (settle_s >= 0.0) dds.settle_s = settle_s;
    try {
      return replay_over_dds(dds);
    } catch (const std::exception& e) {
      std::cerr << "mcpc replay: " << e.what() << "\n";
      return 1;
    }
#else
    std::cerr << "mcpc replay: over DDS needs the bridge layer and the mock robot (the model "
                 "layer and MuJoCo), not both in this build\n";
    return 2;
#endif
  }
#if defined(MCPC_HARDWARE_HAS_MOCK)
  try {
    return replay(motion, backend, out, config, plots);
  } catch (const std::exception& e) {
    std::cerr << "mcpc replay: " << e.what() << "\n";
    return 1;
  }
#else
  (void)plots;
  std::cerr << "mcpc replay: this build has no mock robot (needs mcpc_model and libmujoco)\n";
  return 1;
#endif
}

}  // namespace

MCPC_REGISTER_COMMAND(replay, "replay", "stream a motion to the mock robot and report how it went",
                      usage_text, run_replay);

}  // namespace mcpc::app
