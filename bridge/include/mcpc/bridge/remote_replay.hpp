// A replay session through a running bridge: streams a motion's joint references at the servo
// rate over DDS (BridgeClient) to the robot behind `mcpc bridge`, and measures from what the
// bridge publishes: tracking error from the joint states, base drift, falls and contact slip
// from the base state (the mock robot's ground truth). `mcpc replay` without --inproc runs it;
// the in-process session is hardware::session::replay_motion, with the same trajectory and
// recorder (hardware/session/replay.hpp).
//
// Sequence: the bridge brings its robot up by itself (servo-on gain ramp, crane lowered) and holds
// its posture; the session takes states for `settle_s`, then streams from the settled, measured
// posture (so that the first reference is one small step from what the bridge was holding): a
// blend to the motion's first sample when needed, the motion, 1 s hold. Set-up allocates; the
// loop reuses its buffers.
#pragma once

#include <cstdint>
#include <string>

#include "mcpc/bridge/bridge_client.hpp"
#include "mcpc/hardware/session/replay.hpp"

namespace mcpc::bridge {

struct RemoteReplayOptions {
  std::string motion_path;  // config/motions/README.md
  double servo_rate_hz = 200.0;
  double settle_s = 8.0;  // hold while the bridge's robot comes up
  // Fall criteria (the mock robot's configuration): base lower than this, or tilted more.
  double fall_height_m = 0.35;
  double fall_tilt_rad = 0.6;
};

struct RemoteReplayResult : hardware::session::ReplaySummary {
  std::uint64_t cycles_without_fresh_state = 0;  // the two loops are not synchronised
  std::uint64_t references_sent = 0;
  std::uint64_t references_superseded = 0;
  std::uint64_t missed_deadlines = 0;
};

// Runs the session through `client`, which must be connect()ed with the base state. Throws
// std::runtime_error when the base state has fewer than two feet or the motion does not load for
// the bridge's joints.
RemoteReplayResult replay_through_bridge(BridgeClient& client, const RemoteReplayOptions& options);

}  // namespace mcpc::bridge
