// A solved motion: everything needed to resample it exactly (plan.json), and the sampler that
// turns it into states, torques and contact forces at any time (`mcpc sample`).
//
// The trajectory is the planner's: per phase a duration and 9 control points per coordinate
// (6 floating-base coordinates x, y, z, roll, pitch, yaw — base_coordinates.hpp — then the joints
// in model order), the 3 first ones of a later phase computed from the previous phase by C²
// continuity (bspline.hpp), stored here as well so a reader needs no solver code. Contact forces
// are the analytic distribution of appendix A with, per active placement, a force share σ that
// evolves linearly over the phase from share_start to share_end. σ is the inverse of the paper's
// weight β (W⁻¹ = diag(σ/α, σ/α, σ)), so σ = 0 is a contact that carries no force: a contact made
// at a phase's start or broken at its end has σ = 0 there.
#pragma once

#include <string>
#include <vector>

#include <Eigen/Core>

#include "mcpc/planner/bspline.hpp"
#include "mcpc/planner/scenario.hpp"

namespace mcpc::planner {

struct PlanPhase {
  double duration_s = 1.0;
  Eigen::MatrixXd control_points;  // coordinates × 9, shared ones included
  // Per active placement of the phase (Scenario::phases[k].placements order).
  std::vector<double> share_start, share_end;
};

struct SolverReport {
  std::string status = "not solved";  // IPOPT's status, e.g. "Solve_Succeeded"
  bool success = false;
  int iterations = 0;
  double seconds = 0.0;
  int variables = 0;
  int constraints = 0;
  double cost = 0.0;
  double constraint_violation = 0.0;
  int margin_rounds = 0;  // solves until the truncation margins settled
  // Where the time went (s): interval evaluation, the rest of the NLP, IPOPT itself.
  double interval_seconds = 0.0;
  double nlp_seconds = 0.0;
  double solver_seconds = 0.0;
};

// What `mcpc verify` found (planner/verify fills it; plan.json's `verification` object): whether
// the plan was checked, the verdict, and per constraint family its worst margin (≥ 0: satisfied)
// and where it occurs.
struct VerificationSummary {
  struct Family {
    std::string name;           // joint_position, joint_velocity, torque, …
    std::string unit;           // of the margin: rad, rad/s, N·m, N, m
    double worst_margin = 0.0;  // signed; +inf when the family had nothing to check
    std::string where;          // e.g. "t=0.512 s, phase 1, joint RLEG_JOINT3"
    long violations = 0;        // (sample, item) pairs beyond the tolerance
  };
  bool verified = false;  // false: not checked yet (the other fields mean nothing)
  bool passed = false;
  double rate_hz = 0.0;
  long samples = 0;
  std::vector<Family> families;
};

// A window's place in its scenario (plan.json's `window`, docs/windows.md): the scenario phases it
// covers, the scenario time it starts at, the time already spent in its first phase, and its
// starting state (coordinates, their first and second derivatives). Inactive for a whole plan.
struct PlanWindow {
  bool active = false;
  int first_phase = 0;
  int phase_count = 0;
  double start_time_s = 0.0;
  double elapsed_s = 0.0;
  Eigen::VectorXd x, dx, ddx;
  double footstep_region_m = 0.0;  // ScenarioCut::footstep_region_m
};

struct Plan {
  std::string scenario_name;
  std::string scenario_file;  // as given when planning (informative)
  std::string scenario_text;  // the scenario's full YAML: a plan resamples without its file
  Discretisation discretisation = Discretisation::taylor;
  int taylor_order = 5;
  std::vector<std::string> coordinate_names;  // base_x, base_y, base_z, base_roll, …, joints
  std::vector<PlanPhase> phases;
  // Solved pose of every placement (Scenario::placements order): x, y, z, roll, pitch, yaw; the
  // free (κ = 0) components hold the solver's values, the imposed ones the scenario's targets.
  std::vector<Eigen::Matrix<double, 6, 1>> placements;
  SolverReport solver;
  std::string robot;       // the robot model's name (Scenario::robot.model.name)
  std::string robot_file;  // its YAML, absolute (informative)
  // robot_digest() of the robot's YAML and URDF when planned; empty in older plans. Reading the
  // plan with its scenario refuses a robot whose files changed since.
  std::string robot_digest;
  VerificationSummary verification;
  PlanWindow window;  // set for a window of the preview controller; its phases are a cut

  // The phases as a SplineTrajectory: durations, phase 0's 9 control points and the 6 free ones
  // of every later phase (the shared ones follow from continuity, as the planner computes them).
  SplineTrajectory trajectory() const;
  double duration() const;  // Σ phase durations (s)
  // Scenario time of the plan's t = 0: a window's start (window.start_time_s), 0 for a whole plan.
  double start_time_s() const { return window.active ? window.start_time_s : 0.0; }
};

// base_x, base_y, base_z, base_roll, base_pitch, base_yaw, then the model's joint names: the names
// of the trajectory coordinates (Plan::coordinate_names).
std::vector<std::string> coordinate_names(const model::Model& model);

// Checks that a plan fits a scenario: coordinate names, phase count, control-point block sizes,
// one share per active placement of each phase (σ ≥ 0, finite), one pose per placement (whether
// its imposed components equal the scenario's targets is the verifier's business). Throws
// std::runtime_error whose message starts with `where` and names the field (e.g.
// `phases[1].share_end`).
void check_plan(const Plan& plan, const Scenario& scenario, const std::string& where);

// A digest (FNV-1a, 64 bits, 16 hex digits) of the text of the robot's YAML and of its URDF: what
// plan.json's robot.digest records so a plan read elsewhere knows it resamples the same robot.
// Throws std::runtime_error naming a file it cannot read.
std::string robot_digest(const model::Robot& robot);

// Writes plan.json (schema in docs/plans.md). Throws std::runtime_error naming the file.
void write_plan(const Plan& plan, const std::string& path);
// Reads plan.json; every error names the file and the field. The embedded scenario is parsed
// again (load_scenario_text, anchored at scenario_file), so `scenario` is filled as well, and the
// plan is checked against it (check_plan). A window's plan gets its cut of the scenario
// (window_scenario), the placements made before it at the plan's poses.
Plan read_plan(const std::string& path, Scenario& scenario);
// The same without the scenario: the file's own structure only (sizes within the plan).
Plan read_plan(const std::string& path);
// The cut of `full` a window's plan covers (cut_scenario with the plan's window and its poses of
// the placements made before the window). Throws std::runtime_error starting with `where`.
Scenario window_scenario(const Scenario& full, const Plan& plan, const std::string& where);

}  // namespace mcpc::planner
