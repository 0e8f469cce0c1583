// A replay session: streams a motion's joint references at the servo rate to a robot through its
// HardwareInterface and measures what happened (tracking error, base drift, contact slip, falls).
// `mcpc replay` runs it on the mock robot (the robot directly, or behind the simulated CAN
// chain); the preview controller's sessions reuse the recorder, the trajectory and the phases.
//
// Sequence (run_replay): servo-on with the gain ramp while the robot hangs from the crane, crane
// lowered, 1 s settling, a 2 s blend to the motion's first sample when needed, the motion, 1 s
// hold. Measurements start with the motion. Set-up allocates; the loop reuses its buffers.
#pragma once

#include <array>
#include <cstddef>
#include <memory>
#include <string>
#include <vector>

#include "mcpc/hardware/hardware_interface.hpp"
#include "mcpc/hardware/motion.hpp"

namespace mcpc::hardware::session {

struct ReplaySample {
  double t_s = 0.0, base_x = 0.0, base_y = 0.0, base_z = 0.0, tilt_rad = 0.0;
  double tracking_rad = 0.0, drift_m = 0.0;
  int worst_joint = -1;
  double force_z[2] = {0.0, 0.0}, slip_m[2] = {0.0, 0.0};
};

// The measurements of a replay: one sample per servo period from the base pose, the two feet and
// the joint tracking, and the running maxima that go into replay.json.
class ReplayRecorder {
 public:
  struct Foot {
    std::array<double, 3> position_m{};
    double force_z_n = 0.0;
    bool in_contact = false;  // slip counts only while the foot carries load
  };

  // Drift and slip are measured from this base position and these feet positions.
  ReplayRecorder(const std::array<double, 3>& base_position_m,
                 const std::array<std::array<double, 3>, 2>& feet_position_m,
                 std::size_t expected_samples);

  // One period: base pose (orientation w, x, y, z), feet, and the tracking error of `measured`
  // against `sent` (the reference it answers to).
  const ReplaySample& record(double t_s, const std::array<double, 3>& base_position_m,
                             const std::array<double, 4>& base_wxyz,
                             const std::array<Foot, 2>& feet, const std::vector<double>& measured,
                             const std::vector<double>& sent);

  const std::vector<ReplaySample>& samples() const { return samples_; }
  double max_tracking_rad() const { return max_tracking_rad_; }
  int max_tracking_joint() const { return max_tracking_joint_; }
  double max_drift_m() const { return max_drift_m_; }
  double max_slip_m() const { return max_slip_m_; }

 private:
  std::array<double, 3> base0_;
  std::array<std::array<double, 3>, 2> feet0_;
  std::vector<ReplaySample> samples_;
  double max_tracking_rad_ = 0.0, max_drift_m_ = 0.0, max_slip_m_ = 0.0;
  int max_tracking_joint_ = -1;
};

// The references a replay streams, from the settled posture `hold`: a 2 s cosine blend to the
// motion's first sample when the robot is more than 0.01 rad away from it, the motion, then 1 s
// holding its last sample. Joints the motion does not list keep their `hold` value.
class ReplayTrajectory {
 public:
  ReplayTrajectory(const Motion& motion, std::vector<double> hold);
  double blend_s() const { return blend_s_; }
  double total_s() const { return total_s_; }
  // q, v, tau at time t from the start (sized like hold).
  void sample(double t_s, std::vector<double>& q, std::vector<double>& v,
              std::vector<double>& tau) const;

 private:
  const Motion& motion_;
  std::vector<double> hold_, first_;
  double blend_s_ = 0.0, total_s_ = 0.0;
};

// What a replay measured, whatever drove the robot (in process: replay_session.hpp; through a
// running bridge: mcpc/bridge/remote_replay.hpp); what replay.json and replay.csv report.
struct ReplaySummary {
  std::vector<std::string> joint_names;
  std::vector<ReplaySample> samples;
  bool fell = false;
  double max_tracking_rad = 0.0;
  std::string max_tracking_joint;  // empty when no sample was taken
  double max_drift_m = 0.0;
  double max_slip_m = 0.0;
  double final_base_height_m = 0.0;
  double motion_duration_s = 0.0;
  double blend_s = 0.0;
  double servo_rate_hz = 0.0;

  // Copies the recorder's samples and maxima (the worst joint by name from joint_names).
  void take_measurements(const ReplayRecorder& recorder);
};

// Angle between the base's z axis and the world's, from a unit quaternion (w, x, y, z).
double tilt_of(const std::array<double, 4>& wxyz);

}  // namespace mcpc::hardware::session
