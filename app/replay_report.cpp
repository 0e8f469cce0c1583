#include "replay_report.hpp"

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <fstream>
#include <iomanip>
#include <iostream>

namespace mcpc::app {

ReplayTrajectory::ReplayTrajectory(const hardware::Motion& motion, std::vector<double> hold)
    : motion_(motion), hold_(std::move(hold)), first_(hold_) {
  std::vector<double> v(hold_.size()), tau(hold_.size());
  hardware::sample_motion(motion_, 0.0, first_, v, tau);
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
  hardware::sample_motion(motion_, t_s - blend_s_, q, v, tau);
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

void write_replay_outputs(const std::filesystem::path& out_dir,
                          const std::vector<ReplaySample>& samples,
                          const std::vector<std::string>& joint_names, const nlohmann::json& report,
                          bool plots) {
  std::filesystem::create_directories(out_dir);
  {
    std::ofstream csv(out_dir / "replay.csv");
    csv << "t_s,base_x_m,base_y_m,base_z_m,base_tilt_rad,base_drift_m,tracking_error_rad,"
           "worst_joint,right_foot_fz_n,left_foot_fz_n,right_foot_slip_m,left_foot_slip_m\n";
    csv << std::setprecision(7);
    for (const ReplaySample& s : samples) {
      csv << s.t_s << ',' << s.base_x << ',' << s.base_y << ',' << s.base_z << ',' << s.tilt_rad
          << ',' << s.drift_m << ',' << s.tracking_rad << ','
          << (s.worst_joint >= 0 ? joint_names[static_cast<std::size_t>(s.worst_joint)] : "") << ','
          << s.force_z[0] << ',' << s.force_z[1] << ',' << s.slip_m[0] << ',' << s.slip_m[1]
          << '\n';
    }
  }
  std::ofstream(out_dir / "replay.json") << report.dump(2) << "\n";
  std::cout << report.dump(2) << "\n";
  if (plots) {
    const auto script =
        std::filesystem::path(MCPC_CONFIG_DIR).parent_path() / "scripts" / "plot_replay.py";
    // The Debian interpreter has python3-matplotlib; a python3 earlier in PATH may not.
    const std::string python =
        std::filesystem::exists("/usr/bin/python3") ? "/usr/bin/python3" : "python3";
    const std::string cmd = python + " '" + script.string() + "' '" + out_dir.string() + "'";
    if (std::system(cmd.c_str()) != 0)
      std::cerr << "mcpc replay: plotting failed (" << cmd << ")\n";
  }
}

}  // namespace mcpc::app
