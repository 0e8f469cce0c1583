// Scenarios built in code for the NLP tests: HRP-2 with its feet placed where half-sitting puts
// them, a reduced joint set (legs only) so that problems solve in seconds.
#pragma once

#include <algorithm>
#include <random>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "mcpc/model/algorithms.hpp"
#include "mcpc/model/robot.hpp"
#include "mcpc/planner/motion_problem.hpp"
#include "mcpc/planner/scenario.hpp"
#include "mcpc/planner/window_cut.hpp"
#include "scenario_test_support.hpp"

namespace mcpc::planner::test {

// Phases: each a list of placement names among rf0, lf0 (the half-sitting sole poses).
inline Scenario legs_scenario(const std::string& config_dir,
                              const std::vector<std::vector<int>>& phases,
                              double duration_s = 1.2) {
  Scenario s;
  s.name = "test";
  s.file = "(test)";
  s.robot = model::load_robot(config_dir + "/robots/hrp2/hrp2.yaml");
  const model::Model& model = s.robot.model;
  s.initial_joints = s.robot.half_sitting;
  s.locked.assign(static_cast<std::size_t>(model.joint_count()), false);
  for (int j = 0; j < model.joint_count(); ++j) {
    const std::string& name = model.bodies[static_cast<std::size_t>(j + 1)].joint_name;
    s.locked[static_cast<std::size_t>(j)] = name.find("LEG") == std::string::npos;
  }
  for (const char* name : {"right_foot", "left_foot"}) {
    HalfSittingFoot foot = half_sitting_foot(s.robot, name, static_cast<int>(s.contacts.size()));
    s.contacts.push_back(foot.body);
    foot.placement.name = std::string(name) == "right_foot" ? "rf0" : "lf0";
    foot.placement.first_phase = 1 << 20;  // set from the phases below
    foot.placement.last_phase = -1;
    s.placements.push_back(foot.placement);
  }
  for (std::size_t k = 0; k < phases.size(); ++k) {
    Phase phase;
    phase.placements = phases[k];
    phase.duration_min_s = 0.5;
    phase.duration_max_s = 3.0;
    phase.duration_initial_s = duration_s;
    for (int p : phase.placements) {
      Placement& placement = s.placements[static_cast<std::size_t>(p)];
      placement.first_phase = std::min(placement.first_phase, static_cast<int>(k));
      placement.last_phase = std::max(placement.last_phase, static_cast<int>(k));
    }
    s.phases.push_back(phase);
  }
  return s;
}

// A matrix given as triplets, dense (repeated entries summed, as IPOPT sums them), and where its
// structure has entries.
struct DenseMatrix {
  Eigen::MatrixXd values;
  Eigen::Matrix<bool, Eigen::Dynamic, Eigen::Dynamic> structural;
};
inline DenseMatrix dense(const std::vector<int>& rows, const std::vector<int>& cols,
                         const Eigen::VectorXd& values, int m, int n) {
  DenseMatrix out{Eigen::MatrixXd::Zero(m, n),
                  Eigen::Matrix<bool, Eigen::Dynamic, Eigen::Dynamic>::Constant(m, n, false)};
  for (std::size_t e = 0; e < rows.size(); ++e) {
    out.values(rows[e], cols[e]) += values(static_cast<Eigen::Index>(e));
    out.structural(rows[e], cols[e]) = true;
  }
  return out;
}

// Every control point at the initial coordinates (the robot standing still).
inline TrajectoryGuess standing_guess(const Scenario& s, const Eigen::VectorXd& coordinates) {
  TrajectoryGuess guess;
  for (const Phase& phase : s.phases) {
    guess.durations_s.push_back(phase.duration_initial_s);
    guess.control_points.push_back(coordinates.replicate(1, 9));
  }
  for (const Placement& p : s.placements) guess.placements.push_back(p.target);
  return guess;
}

// A point inside the problem's variable bounds near z: each bounded variable moved by up to 1 % of
// its range (at most 0.01), seeded.
inline Eigen::VectorXd perturbed_within_bounds(const MotionProblem& problem, Eigen::VectorXd z,
                                               unsigned seed) {
  Eigen::VectorXd lower(z.size()), upper(z.size()), gl(problem.constraint_count()),
      gu(problem.constraint_count());
  problem.bounds(lower.data(), upper.data(), gl.data(), gu.data());
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  for (int i = 0; i < z.size(); ++i) {
    if (lower(i) == upper(i)) continue;
    const double range = std::min(upper(i) - lower(i), 1.0);
    z(i) = std::clamp(z(i) + 0.01 * range * u(rng), lower(i), upper(i));
  }
  return z;
}

// A window of a three-phase legs scenario (the right foot lifts at the end of the second), cut
// 0.3 s into its first phase (or `elapsed_s`), from a moving state (seeded), of `phase_count`
// phases.
inline Scenario moving_window(const std::string& config_dir, double elapsed_s = 0.3,
                              unsigned seed = 3, int phase_count = 3) {
  const Scenario full = legs_scenario(config_dir, {{0, 1}, {0, 1}, {1}});
  CutRequest request;
  request.first_phase = 0;
  request.phase_count = phase_count;
  request.elapsed_s = elapsed_s;
  request.start_time_s = elapsed_s;
  request.x = half_sitting_coordinates(full.robot);
  const int n = full.coordinate_count();
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  request.dx = Eigen::VectorXd::Zero(n);
  request.ddx = Eigen::VectorXd::Zero(n);
  for (int c = 0; c < n; ++c) {
    if (c >= 6 && full.locked[static_cast<std::size_t>(c - 6)]) continue;
    request.dx(c) = 0.05 * u(rng);
    request.ddx(c) = 0.2 * u(rng);
  }
  std::vector<Eigen::Matrix<double, 6, 1>> poses;
  for (const Placement& p : full.placements) poses.push_back(p.target);
  return cut_scenario(full, request, poses);
}

}  // namespace mcpc::planner::test
