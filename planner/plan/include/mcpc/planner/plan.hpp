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

  SplineTrajectory trajectory() const;  // the phases as a SplineTrajectory
  double duration() const;
};

// Writes plan.json (schema in docs/plans.md). Throws std::runtime_error naming the file.
void write_plan(const Plan& plan, const std::string& path);
// Reads plan.json; every error names the file and the field. The embedded scenario is parsed
// again (load_scenario_text), so `scenario` is filled as well.
Plan read_plan(const std::string& path, Scenario& scenario);

}  // namespace mcpc::planner
