// Scenarios and plans built in code for the plan, sampler and verifier tests: HRP-2 standing in
// half-sitting on both feet (placements at the half-sitting sole poses), optionally a second phase
// on the left foot alone, and a static plan (every control point at the half-sitting coordinates).
#pragma once

#include <cmath>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "mcpc/model/algorithms.hpp"
#include "mcpc/model/robot.hpp"
#include "mcpc/planner/plan.hpp"
#include "mcpc/planner/scenario.hpp"
#include "scenario_test_support.hpp"

namespace mcpc::planner::test {

// Phase 0: both feet (σ 0.5 each). With `second_phase`, phase 1 on the left foot alone (the right
// foot is a swing foot, its placement broken at the end of phase 0).
inline Scenario standing_scenario(bool second_phase = false) {
  Scenario s;
  s.name = second_phase ? "hrp2_to_left_foot" : "hrp2_standing";
  s.file = "tests/planner (in code)";
  s.robot = model::load_robot(MCPC_CONFIG_DIR "/robots/hrp2/hrp2.yaml");
  const model::Model& m = s.robot.model;
  s.initial_joints = s.robot.half_sitting;
  s.locked.assign(static_cast<std::size_t>(m.joint_count()), false);
  Obstacle floor;
  floor.name = "floor";
  floor.type = ObstacleType::plane;
  s.obstacles.push_back(floor);
  for (const char* name : {"right_foot", "left_foot"}) {
    HalfSittingFoot foot = half_sitting_foot(s.robot, name, static_cast<int>(s.contacts.size()));
    s.contacts.push_back(foot.body);
    foot.placement.name = std::string(name) + "_start";
    foot.placement.first_phase = 0;
    foot.placement.last_phase = second_phase && foot.placement.body == 1 ? 1 : 0;
    s.placements.push_back(foot.placement);
  }
  Phase both;
  both.placements = {0, 1};
  s.phases.push_back(both);
  if (second_phase) {
    Phase left;
    left.placements = {1};
    s.phases.push_back(left);
  }
  return s;
}

// Every control point at the half-sitting coordinates; shares 0.5 on both feet (phase 0), and in
// phase 1 the left foot alone (σ 1; the right foot's σ goes 0.5 → 0 over phase 0).
inline Plan static_plan(const Scenario& s, double phase_s = 1.0) {
  Plan plan;
  plan.scenario_name = s.name;
  plan.scenario_file = s.file;
  plan.scenario_text = "# built in code\n";
  plan.robot = s.robot.model.name;
  plan.robot_file = s.robot.config_path;
  plan.coordinate_names = coordinate_names(s.robot.model);
  const Eigen::VectorXd x = half_sitting_coordinates(s.robot);
  for (std::size_t k = 0; k < s.phases.size(); ++k) {
    PlanPhase phase;
    phase.duration_s = phase_s;
    phase.control_points = x.replicate(1, kControlPointsPerPhase);
    if (s.phases[k].placements.size() == 2) {
      phase.share_start = {0.5, 0.5};
      phase.share_end = {s.phases.size() > 1 ? 0.0 : 0.5, 0.5};
    } else {
      phase.share_start = {1.0};
      phase.share_end = {1.0};
    }
    plan.phases.push_back(phase);
  }
  for (const auto& placement : s.placements) plan.placements.push_back(placement.target);
  plan.solver.status = "Solve_Succeeded";
  plan.solver.success = true;
  return plan;
}

// Recomputes the shared control points (p_0..p_2 of every later phase) from continuity after
// control points were changed.
inline void apply_continuity(Plan& plan) {
  const SplineTrajectory trajectory = plan.trajectory();
  for (int k = 0; k < trajectory.phase_count(); ++k)
    plan.phases[static_cast<std::size_t>(k)].control_points = trajectory.control_points(k);
}

}  // namespace mcpc::planner::test
