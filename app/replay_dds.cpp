// `mcpc replay MOTION --backend mock` without --inproc: the controller side of the bridge. It
// streams the motion's joint references at the servo rate over DDS to a running
// `mcpc bridge --backend mock`, and measures from what the bridge publishes: tracking error from
// rt/joint_states, base drift, falls and contact slip from rt/mcpc/base_state (the mock robot's
// ground truth).
#include <algorithm>
#include <chrono>
#include <cmath>
#include <iostream>
#include <stdexcept>
#include <thread>

#include "mcpc/dds/endpoint.hpp"
#include "mcpc/dds/messages.hpp"
#include "mcpc/hardware/mock/mujoco_robot.hpp"
#include "mcpc/hardware/motion.hpp"
#include "mcpc/rt/clock.hpp"
#include "mcpc/rt/periodic_timer.hpp"
#include "mcpc/rt/thread.hpp"
#include "replay_report.hpp"

namespace mcpc::app {

int replay_over_dds(const DdsReplayOptions& options) {
  namespace hw = mcpc::hardware;
  using namespace mcpc::dds;
  const hw::mock::MockOptions mock = hw::mock::load_mock_options(options.mock_config);
  const double dt = 1.0 / mock.rate_hz;

  dds::Participant participant(options.domain < 0 ? DDS_DOMAIN_DEFAULT
                                                  : static_cast<dds_domainid_t>(options.domain));
  const dds::Reliability reliability = dds::Reliability::reliable;
  dds::JointStateMessage state;
  dds::BaseStateMessage base;
  dds::Subscriber<dds::JointStateMessage> states(
      participant, dds::topics::joint_states(options.topic_suffix), reliability, state);
  dds::Subscriber<dds::BaseStateMessage> bases(
      participant, dds::topics::base_state(options.topic_suffix), reliability, base);

  // The bridge's first joint state names the joints and gives the posture to hold.
  std::cerr << "mcpc replay: waiting for `mcpc bridge` on "
            << dds::topics::joint_states(options.topic_suffix) << "\n";
  bool have_state = false, have_base = false;
  for (double waited = 0.0; waited < options.wait_bridge_s && !(have_state && have_base);
       waited += 0.01) {
    have_state = states.take_latest(state) || have_state;
    have_base = bases.take_latest(base) || have_base;
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  if (!have_state) {
    throw std::runtime_error("no joint states on " +
                             dds::topics::joint_states(options.topic_suffix) + " within " +
                             std::to_string(options.wait_bridge_s) +
                             " s: is `mcpc bridge --backend mock` running on the same domain?");
  }
  if (!have_base || base.contacts.size() < 2) {
    throw std::runtime_error("no base state with two feet on " +
                             dds::topics::base_state(options.topic_suffix) +
                             ": the bridge's backend must be the mock robot (--backend mock)");
  }
  const std::vector<std::string> joints = state.name;
  const std::size_t n = joints.size();
  const hw::Motion motion = hw::load_motion(options.motion_path, joints);

  dds::JointReference reference;
  reference.resize_joints(n);
  dds::Publisher<dds::JointReference> references(
      participant, dds::topics::joint_reference(options.topic_suffix), reliability, reference);
  if (!references.wait_for_matched(1, options.wait_bridge_s)) {
    throw std::runtime_error("the bridge did not subscribe to " +
                             dds::topics::joint_reference(options.topic_suffix));
  }

  rt::PeriodicTimer timer(static_cast<std::int64_t>(std::llround(dt * 1e9)));
  std::uint64_t seq = 0;
  auto send = [&](const std::vector<double>& q, const std::vector<double>& v,
                  const std::vector<double>& tau) {
    reference.seq = ++seq;
    reference.plan_id = 1;
    reference.stamp_ns = std::chrono::duration_cast<std::chrono::nanoseconds>(
                             std::chrono::system_clock::now().time_since_epoch())
                             .count();
    reference.position_rad = q;
    reference.velocity_rad_s = v;
    reference.torque_ff_nm = tau;
    reference.gain_scale = 1.0;
    references.publish(reference);
  };

  // The bridge holds its robot's posture by itself while it comes up (servo-on gain ramp, crane
  // lowered); the first reference then starts from the settled, measured posture, so that it is
  // one small step from what the bridge was holding.
  for (double t = 0.0; t < options.settle_s; t += dt) {
    timer.wait();
    states.take_latest(state);
    bases.take_latest(base);
  }
  const std::vector<double> hold = state.position_rad;

  // Blend to the first sample when needed, the motion, 1 s hold (as in the in-process mode).
  const ReplayTrajectory trajectory(motion, hold);
  const double blend_s = trajectory.blend_s();
  const double total_s = trajectory.total_s();

  ReplayRecorder recorder(base.position_m,
                          {base.contacts[0].position_m, base.contacts[1].position_m},
                          static_cast<std::size_t>(total_s / dt) + 2);
  bool fell = false;
  std::uint64_t stale_cycles = 0;
  std::vector<double> q_ref = hold, v_ref(n), tau_ref(n);
  std::vector<double> sent = hold;  // what the last joint state answers to
  for (double t = 0.0; t < total_s; t += dt) {
    trajectory.sample(t, q_ref, v_ref, tau_ref);
    timer.wait();
    const bool fresh = states.take_latest(state);
    bases.take_latest(base);
    send(q_ref, v_ref, tau_ref);
    if (!fresh) ++stale_cycles;

    std::array<ReplayRecorder::Foot, 2> feet;
    for (std::size_t f = 0; f < 2; ++f) {
      const auto& contact = base.contacts[f];
      feet[f] = {contact.position_m, contact.force_n[2], contact.force_n[2] > 1.0};
    }
    const auto& q = base.orientation_xyzw;
    const ReplaySample& s = recorder.record(t, base.position_m, {q[3], q[0], q[1], q[2]}, feet,
                                            state.position_rad, sent);
    sent = q_ref;
    fell = fell || s.base_z < mock.fall_height_m || s.tilt_rad > mock.fall_tilt_rad;
  }

  nlohmann::json report = {
      {"motion", options.motion_path},
      {"backend", "mock"},
      {"mode", "dds"},
      {"fell", fell},
      {"completed", true},
      {"max_tracking_error_rad", recorder.max_tracking_rad()},
      {"max_tracking_error_joint",
       recorder.max_tracking_joint() >= 0
           ? joints[static_cast<std::size_t>(recorder.max_tracking_joint())]
           : ""},
      {"max_base_drift_m", recorder.max_drift_m()},
      {"max_contact_slip_m", recorder.max_slip_m()},
      {"final_base_height_m", base.position_m[2]},
      {"motion_duration_s", motion.duration_s()},
      {"blend_s", blend_s},
      {"servo_rate_hz", 1.0 / dt},
      {"cycles", recorder.samples().size()},
      {"cycles_without_fresh_state", stale_cycles},
      {"references_sent", seq},
      {"references_superseded", references.superseded()},
      {"missed_deadlines", timer.missed()},
  };
  write_replay_outputs(options.out_dir, recorder.samples(), joints, report, options.plots);
  return fell ? 1 : 0;
}

}  // namespace mcpc::app
