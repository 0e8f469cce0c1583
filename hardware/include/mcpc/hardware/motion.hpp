// Timed joint references: the motion files of config/motions/ (and, later, the planner's plans
// sampled into the same form) that `mcpc replay` streams at the servo rate.
//
// Format (CSV, one header row, '#' lines are comments):
//   t_s,q_<JOINT>,...,v_<JOINT>,...,tau_<JOINT>,...
// t_s: seconds from the start, strictly increasing, first row 0. q_<JOINT>: position reference
// (rad); v_<JOINT>: velocity reference (rad/s, optional, 0 when absent); tau_<JOINT>:
// feed-forward torque (N·m, optional, 0 when absent). A joint without a q_ column holds the angle
// it had when the replay started. Between rows references are interpolated linearly; after the
// last row the last values hold.
#pragma once

#include <span>
#include <string>
#include <vector>

namespace mcpc::hardware {

struct Motion {
  std::string source;
  std::vector<double> t_s;
  // Per column: joint index (in `joints` order) and the samples, one per row.
  struct Channel {
    std::size_t joint = 0;
    std::vector<double> samples;
  };
  std::vector<Channel> position, velocity, torque;
  double duration_s() const { return t_s.empty() ? 0.0 : t_s.back(); }
};

// Reads a motion file for the given joint names; throws std::runtime_error naming the file, line
// and column on bad input (unknown joint, wrong column count, non-increasing time, NaN).
Motion load_motion(const std::string& path, const std::vector<std::string>& joints);

// Samples the motion at time t into q/v/tau (full joint vectors). Joints without a channel keep
// the values already in q (the caller fills in the hold angle), v and tau are zeroed first.
void sample_motion(const Motion& motion, double t_s, std::span<double> q, std::span<double> v,
                   std::span<double> tau);

}  // namespace mcpc::hardware
