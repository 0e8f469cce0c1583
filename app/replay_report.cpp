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
