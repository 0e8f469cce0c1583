#include "mcpc/hardware/session/replay.hpp"

#include <algorithm>
#include <cmath>

namespace mcpc::hardware::session {

ReplayTrajectory::ReplayTrajectory(const Motion& motion, std::vector<double> hold)
    : motion_(motion), hold_(std::move(hold)), first_(hold_) {
  std::vector<double> v(hold_.size()), tau(hold_.size());
  sample_motion(motion_, 0.0, first_, v, tau);
  double gap = 0.0;
  for (std::size_t j = 0; j < hold_.size(); ++j)
    gap = std::max(gap, std::abs(first_[j] - hold_[j]));
  blend_s_ = gap > 0.01 ? 2.0 : 0.0;
  total_s_ = blend_s_ + motion_.duration_s() + 1.0;
}

void ReplayTrajectory::sample(double t_s, std::vector<double>& q, std::vector<double>& v,
                              std::vector<double>& tau) const {
  if (t_s < blend_s_) {
    const double s = 0.5 - 0.5 * std::cos(M_PI * t_s / blend_s_);
    const double ds = 0.5 * M_PI * std::sin(M_PI * t_s / blend_s_) / blend_s_;
    for (std::size_t j = 0; j < hold_.size(); ++j) {
      q[j] = hold_[j] + s * (first_[j] - hold_[j]);
      v[j] = ds * (first_[j] - hold_[j]);
      tau[j] = 0.0;
    }
    return;
  }
  q = hold_;
  sample_motion(motion_, t_s - blend_s_, q, v, tau);
}

ReplayRecorder::ReplayRecorder(const std::array<double, 3>& base_position_m,
                               const std::array<std::array<double, 3>, 2>& feet_position_m,
                               std::size_t expected_samples)
    : base0_(base_position_m), feet0_(feet_position_m) {
  samples_.reserve(expected_samples);
}

const ReplaySample& ReplayRecorder::record(double t_s, const std::array<double, 3>& base_position_m,
                                           const std::array<double, 4>& base_wxyz,
                                           const std::array<Foot, 2>& feet,
                                           const std::vector<double>& measured,
                                           const std::vector<double>& sent) {
  ReplaySample s;
  s.t_s = t_s;
  s.base_x = base_position_m[0];
  s.base_y = base_position_m[1];
  s.base_z = base_position_m[2];
  s.tilt_rad = tilt_of(base_wxyz);
  s.drift_m = std::hypot(s.base_x - base0_[0], s.base_y - base0_[1]);
  for (std::size_t j = 0; j < measured.size() && j < sent.size(); ++j) {
    const double e = std::abs(measured[j] - sent[j]);
    if (e > s.tracking_rad) {
      s.tracking_rad = e;
      s.worst_joint = static_cast<int>(j);
    }
  }
  for (std::size_t f = 0; f < 2; ++f) {
    s.force_z[f] = feet[f].force_z_n;
    s.slip_m[f] =
        std::hypot(feet[f].position_m[0] - feet0_[f][0], feet[f].position_m[1] - feet0_[f][1]);
    if (feet[f].in_contact) max_slip_m_ = std::max(max_slip_m_, s.slip_m[f]);
  }
  if (s.tracking_rad > max_tracking_rad_) {
    max_tracking_rad_ = s.tracking_rad;
    max_tracking_joint_ = s.worst_joint;
  }
  max_drift_m_ = std::max(max_drift_m_, s.drift_m);
  samples_.push_back(s);
  return samples_.back();
}

double tilt_of(const std::array<double, 4>& q) {
  const double up_z = 1.0 - 2.0 * (q[1] * q[1] + q[2] * q[2]);
  return std::acos(std::max(-1.0, std::min(1.0, up_z)));
}

void ReplaySummary::take_measurements(const ReplayRecorder& recorder) {
  samples = recorder.samples();
  max_tracking_rad = recorder.max_tracking_rad();
  max_tracking_joint.clear();
  if (recorder.max_tracking_joint() >= 0)
    max_tracking_joint = joint_names.at(static_cast<std::size_t>(recorder.max_tracking_joint()));
  max_drift_m = recorder.max_drift_m();
  max_slip_m = recorder.max_slip_m();
}

}  // namespace mcpc::hardware::session
