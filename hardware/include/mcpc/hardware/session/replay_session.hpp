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

struct ReplayResult : ReplaySummary {
  // Set when the robot could not be brought up (servo-on, crane lowering): why, naming the
  // lifecycle state, the alarm bits and the joint. Nothing was measured then.
  std::string startup_failure;
  bool completed = false;   // the whole motion ran
  std::string stop_reason;  // the hardware result that stopped it early, if any
  std::string failure;      // as startup_failure, when it stopped during the motion
  std::uint32_t alarms = 0;
  double read_mean_us = 0.0;
  double write_mean_us = 0.0;
};

// "mock" or "hrp2-sim"; throws std::runtime_error for another name, on configuration errors, and
// when the motion names joints the robot does not have.
ReplayResult replay_motion(const std::string& motion_path, const std::string& backend,
                           const mock::MockOptions& options);

}  // namespace mcpc::hardware::session
