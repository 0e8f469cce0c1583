// Scenarios built in code for the NLP tests: HRP-2 with its feet placed where half-sitting puts
// them, a reduced joint set (legs only) so that problems solve in seconds.
#pragma once

#include <string>
#include <vector>

#include <Eigen/Core>

#include "mcpc/model/algorithms.hpp"
#include "mcpc/model/robot.hpp"
#include "mcpc/planner/motion_problem.hpp"
#include "mcpc/planner/scenario.hpp"

namespace mcpc::planner::test {

inline Eigen::Matrix<double, 6, 1> frame_pose_in_half_sitting(const model::Robot& robot,
                                                              int frame) {
  model::Data data(robot.model);
  model::forward_kinematics<double>(robot.model, data, robot.half_sitting_base, robot.half_sitting);
  Eigen::Matrix3d R;
  Eigen::Vector3d p;
  model::frame_pose<double>(robot.model, data, frame, R, p);
  Eigen::Matrix<double, 6, 1> pose;
  pose << p, std::atan2(R(2, 1), R(2, 2)), -std::asin(R(2, 0)), std::atan2(R(1, 0), R(0, 0));
  return pose;
}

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
    const model::ContactSurface& surface = s.robot.contact(name);
    ContactBody body;
    body.name = name;
    body.link = surface.link;
    body.frame = surface.frame;
    body.points = surface.points;
    body.planar = true;
    body.friction = surface.friction;
    s.contacts.push_back(body);
    Placement placement;
    placement.name = std::string(name) == "right_foot" ? "rf0" : "lf0";
    placement.body = static_cast<int>(s.contacts.size()) - 1;
    placement.target = frame_pose_in_half_sitting(s.robot, surface.frame);
    placement.friction = surface.friction;
    placement.first_phase = 1 << 20;
    placement.last_phase = -1;
    s.placements.push_back(placement);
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

inline Eigen::VectorXd half_sitting_coordinates(const model::Robot& robot) {
  const int n = robot.model.joint_count();
  Eigen::VectorXd x(6 + n);
  const Eigen::Matrix3d& R = robot.half_sitting_base.R;
  x << robot.half_sitting_base.p, std::atan2(R(2, 1), R(2, 2)), -std::asin(R(2, 0)),
      std::atan2(R(1, 0), R(0, 0)), robot.half_sitting;
  return x;
}

}  // namespace mcpc::planner::test
