// The in-process replay session on the mock robot (built with the mock, i.e. with MuJoCo):
// the robot driven directly (backend "mock") or through the HRP-2 CAN layer and simulated
// drives on socket pairs pumped from the calling thread (backend "hrp2-sim"), the sequence of
// replay.hpp, and what it measured. Runs in simulated time as fast as the machine allows.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "mcpc/hardware/mock/mujoco_robot.hpp"
#include "mcpc/hardware/session/replay.hpp"

namespace mcpc::hardware::session {

struct ReplayResult {
  // Set when the robot could not be brought up (servo-on, crane lowering): why, naming the
  // lifecycle state, the alarm bits and the joint. Nothing was measured then.
  std::string startup_failure;
  bool fell = false;
  bool completed = false;   // the whole motion ran
  std::string stop_reason;  // the hardware result that stopped it early, if any
  std::string failure;      // as startup_failure, when it stopped during the motion
  std::vector<std::string> joint_names;
  std::vector<ReplaySample> samples;
  double max_tracking_rad = 0.0;
  std::string max_tracking_joint;  // empty when no sample was taken
  double max_drift_m = 0.0;
  double max_slip_m = 0.0;
  double final_base_height_m = 0.0;
  double motion_duration_s = 0.0;
  double blend_s = 0.0;
  double servo_rate_hz = 0.0;
  std::uint32_t alarms = 0;
  double read_mean_us = 0.0;
  double write_mean_us = 0.0;
};

// "mock" or "hrp2-sim"; throws std::runtime_error for another name, on configuration errors, and
// when the motion names joints the robot does not have.
ReplayResult replay_motion(const std::string& motion_path, const std::string& backend,
                           const mock::MockOptions& options);

}  // namespace mcpc::hardware::session
