#include "mcpc/bridge/remote_replay.hpp"

#include <array>
#include <cmath>
#include <stdexcept>

#include "mcpc/hardware/motion.hpp"
#include "mcpc/rt/periodic_timer.hpp"

namespace mcpc::bridge {

RemoteReplayResult replay_through_bridge(BridgeClient& client, const RemoteReplayOptions& options) {
  using hardware::session::ReplayRecorder;
  if (!client.connected()) throw std::runtime_error("replay through the bridge: not connected");
  if (client.base().contacts.size() < 2) {
    throw std::runtime_error("the bridge's base state has " +
                             std::to_string(client.base().contacts.size()) +
                             " contacts, not two feet: its backend must be the mock robot");
  }
  RemoteReplayResult result;
  result.joint_names = client.joint_names();
  const std::size_t n = result.joint_names.size();
  const hardware::Motion motion = hardware::load_motion(options.motion_path, result.joint_names);
  const double dt = 1.0 / options.servo_rate_hz;
  rt::PeriodicTimer timer(static_cast<std::int64_t>(std::llround(dt * 1e9)));

  for (double t = 0.0; t < options.settle_s; t += dt) {
    timer.wait();
    client.take_state();
    client.take_base();
  }
  const std::vector<double> hold = client.state().position_rad;
  const hardware::session::ReplayTrajectory trajectory(motion, hold);
  const double total_s = trajectory.total_s();

  const dds::BaseStateMessage& base = client.base();
  ReplayRecorder recorder(base.position_m,
                          {base.contacts[0].position_m, base.contacts[1].position_m},
                          static_cast<std::size_t>(total_s / dt) + 2);
  std::vector<double> q_ref = hold, v_ref(n), tau_ref(n);
  std::vector<double> sent = hold;  // what the last joint state answers to
  for (double t = 0.0; t < total_s; t += dt) {
    trajectory.sample(t, q_ref, v_ref, tau_ref);
    timer.wait();
    const bool fresh = client.take_state();
    client.take_base();
    client.send(q_ref, v_ref, tau_ref);
    if (!fresh) ++result.cycles_without_fresh_state;

    std::array<ReplayRecorder::Foot, 2> feet;
    for (std::size_t f = 0; f < 2; ++f) {
      const dds::ContactWrench& contact = base.contacts[f];
      feet[f] = {contact.position_m, contact.force_n[2], contact.force_n[2] > 1.0};
    }
    const auto& q = base.orientation_xyzw;
    const hardware::session::ReplaySample& s = recorder.record(
        t, base.position_m, {q[3], q[0], q[1], q[2]}, feet, client.state().position_rad, sent);
    sent = q_ref;
    result.fell =
        result.fell || s.base_z < options.fall_height_m || s.tilt_rad > options.fall_tilt_rad;
  }

  result.take_measurements(recorder);
  result.final_base_height_m = base.position_m[2];
  result.motion_duration_s = motion.duration_s();
  result.blend_s = trajectory.blend_s();
  result.servo_rate_hz = options.servo_rate_hz;
  result.references_sent = client.references_sent();
  result.references_superseded = client.references_superseded();
  result.missed_deadlines = timer.missed();
  return result;
}

}  // namespace mcpc::bridge
