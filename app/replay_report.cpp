#include "replay_report.hpp"

#include <spawn.h>
#include <sys/wait.h>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <fstream>
#include <iomanip>
#include <iostream>

extern char** environ;

namespace mcpc::app {

using hardware::session::ReplaySample;

nlohmann::json replay_report(const hardware::session::ReplaySummary& summary,
                             const std::string& motion, const std::string& backend,
                             const std::string& mode) {
  return {
      {"motion", motion},
      {"backend", backend},
      {"mode", mode},
      {"fell", summary.fell},
      {"max_tracking_error_rad", summary.max_tracking_rad},
      {"max_tracking_error_joint", summary.max_tracking_joint},
      {"max_base_drift_m", summary.max_drift_m},
      {"max_contact_slip_m", summary.max_slip_m},
      {"final_base_height_m", summary.final_base_height_m},
      {"motion_duration_s", summary.motion_duration_s},
      {"blend_s", summary.blend_s},
      {"servo_rate_hz", summary.servo_rate_hz},
      {"cycles", summary.samples.size()},
  };
}

void write_replay_outputs(const std::filesystem::path& out_dir,
                          const hardware::session::ReplaySummary& summary,
                          const nlohmann::json& report, bool plots) {
  const std::vector<ReplaySample>& samples = summary.samples;
  const std::vector<std::string>& joint_names = summary.joint_names;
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
    // An argument vector, not a shell line: paths with spaces or quotes pass as they are.
    std::vector<std::string> arguments{python, script.string(), out_dir.string()};
    std::vector<char*> argv;
    for (auto& argument : arguments) argv.push_back(argument.data());
    argv.push_back(nullptr);
    pid_t child = -1;
    int status = 0;
    const bool ran = ::posix_spawnp(&child, argv[0], nullptr, nullptr, argv.data(), environ) == 0 &&
                     ::waitpid(child, &status, 0) == child && WIFEXITED(status) &&
                     WEXITSTATUS(status) == 0;
    if (!ran) {
      std::cerr << "mcpc replay: plotting failed (" << python << " " << script.string() << " "
                << out_dir.string() << ")\n";
    }
  }
}

}  // namespace mcpc::app
