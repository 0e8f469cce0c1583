#include "mcpc/hardware/session/replay_session.hpp"

#include <algorithm>
#include <array>
#include <memory>
#include <sstream>
#include <stdexcept>

#include "mcpc/hardware/can/simulated_bus.hpp"

namespace mcpc::hardware::session {
namespace {

// The robot a replay drives: the mock backend directly, or (hrp2-sim) the CAN backend over
// socket pairs with the simulated drives, pumped from this thread, moving the same physics.
struct ReplayRig {
  std::unique_ptr<mock::MujocoRobot> physics_owner;  // hrp2-sim only
  std::unique_ptr<mock::MujocoPlant> plant;
  std::unique_ptr<can::DriveSimulator> drives;
  std::unique_ptr<HardwareInterface> iface;
  mock::MujocoRobot* physics = nullptr;
  void pump() {
    if (drives) drives->process();
  }
};

ReplayRig make_rig(const std::string& backend, const mock::MockOptions& options) {
  ReplayRig rig;
  if (backend == "mock") {
    auto robot = std::make_unique<mock::MockBackend>(options);
    rig.physics = &robot->robot();
    const SafetyConfig safety = robot->robot().servo_map().safety;
    const auto gains = robot->robot().gains();
    rig.iface = std::make_unique<HardwareInterface>(std::move(robot), safety);
    rig.iface->set_gains(gains);
    return rig;
  }
  if (backend != "hrp2-sim") {
    throw std::runtime_error("backend '" + backend +
                             "' is not replayable in process; use mock or hrp2-sim");
  }
  rig.physics_owner = std::make_unique<mock::MujocoRobot>(options);
  rig.physics = rig.physics_owner.get();
  rig.plant = std::make_unique<mock::MujocoPlant>(*rig.physics);
  const can::CanConfig& config = rig.physics->servo_map();
  can::SimulatedBus bus =
      can::make_simulated_bus(config, rig.plant.get(), rig.physics->half_sitting());
  rig.drives = std::move(bus.drives);
  rig.iface = std::make_unique<HardwareInterface>(std::move(bus.backend), config.safety);
  rig.iface->set_gains(config.joint_gains());
  return rig;
}

std::string describe_failure(const std::string& phase, const HardwareInterface& robot) {
  std::ostringstream text;
  text << phase << ": " << to_string(robot.state()) << ", alarms 0x" << std::hex << robot.alarms()
       << std::dec << " (joint " << robot.first_bad_joint() << ")";
  return text.str();
}

}  // namespace

ReplayResult replay_motion(const std::string& motion_path, const std::string& backend,
                           const mock::MockOptions& options) {
  ReplayRig rig = make_rig(backend, options);
  HardwareInterface& robot = *rig.iface;
  const SafetyConfig safety = robot.safety();
  const Motion motion = load_motion(motion_path, robot.joint_names());
  robot.configure();
  const std::size_t n = robot.joint_count();
  const double dt = robot.period_s();
  JointState state = robot.make_state();
  JointCommand command = robot.make_command();
  ReplayResult result;
  result.joint_names = robot.joint_names();
  result.motion_duration_s = motion.duration_s();
  result.servo_rate_hz = 1.0 / dt;

  (void)robot.wait_for_period();
  rig.pump();
  if (robot.read(state) != Result::ok || robot.activate() != Result::ok) {
    result.startup_failure = describe_failure("servo on", robot);
    return result;
  }
  command.position_rad = state.position_rad;
  auto cycle = [&]() -> Result {
    (void)robot.wait_for_period();
    rig.pump();  // the drives answer the SYNC (hrp2-sim)
    const Result r = robot.read(state);
    rig.pump();  // heartbeats
    // The mock backend lowers its crane itself; behind the CAN layer the physics does not know
    // about servo-on, so the crane is released here at the same time.
    if (rig.drives && rig.physics->crane_engaged() &&
        rig.physics->ground_truth().time_s >= options.crane_release_after_s) {
      rig.physics->release_crane();
    }
    if (r != Result::ok) return r;
    return robot.write(command);
  };
  // Servo-on ramp on the crane, crane lowered, settle.
  const double lowered_s =
      options.crane ? options.crane_release_after_s + options.crane_lower_s : 0.0;
  const double prepare_s = std::max(safety.servo_on_ramp_s, lowered_s) + 1.0;
  for (double t = 0.0; t < prepare_s; t += dt) {
    if (cycle() != Result::ok) {
      result.startup_failure = describe_failure("servo on / crane lowering", robot);
      return result;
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
  result.blend_s = trajectory.blend_s();
  const double total_s = trajectory.total_s();

  ReplayRecorder recorder(truth.base_position, {truth.feet[0].position, truth.feet[1].position},
                          static_cast<std::size_t>(total_s / dt) + 2);
  result.completed = true;
  std::vector<double> q_ref = hold, v_ref(n), tau_ref(n);
  std::vector<double> sent = state.position_rad;  // the reference the last state answers to
  for (double t = 0.0; t < total_s; t += dt) {
    trajectory.sample(t, q_ref, v_ref, tau_ref);
    command.position_rad = q_ref;
    command.velocity_rad_s = v_ref;
    command.torque_ff_nm = tau_ref;
    const Result r = cycle();
    recorder.record(t, truth.base_position, truth.base_quaternion, feet_now(), state.position_rad,
                    sent);
    sent = q_ref;
    result.fell = result.fell || truth.fallen;
    if (r != Result::ok) {
      result.completed = false;
      result.stop_reason = std::string(to_string(r));
      result.failure = describe_failure("during the motion", robot);
      break;
    }
  }

  const auto& stats = robot.stats();
  result.take_measurements(recorder);
  result.final_base_height_m = truth.base_position[2];
  result.alarms = robot.alarms();
  result.read_mean_us = stats.read.mean_ns * 1e-3;
  result.write_mean_us = stats.write.mean_ns * 1e-3;
  (void)robot.shutdown();
  return result;
}

}  // namespace mcpc::hardware::session
