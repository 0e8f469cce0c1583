// A robot state at one instant: what a window of the preview controller starts from
// (docs/windows.md). It reads one row of `mcpc sample`'s CSV (the header names the columns, so
// any sampled instant of a plan, perturbed or not, is a state), and converts to and from the
// planner's coordinates (6 base coordinates x, y, z, roll, pitch, yaw, then the joints).
#pragma once

#include <string>

#include <Eigen/Core>

#include "mcpc/model/data.hpp"
#include "mcpc/planner/sampler.hpp"
#include "mcpc/planner/scenario.hpp"

namespace mcpc::planner {

struct State {
  double t_s = 0.0;                // scenario time
  model::BaseState base;           // pose; v, ω (world); a, ω̇ if known
  Eigen::VectorXd q, v, a;         // joints (model order); a if known
  bool has_accelerations = false;  // base.a, base.dw and a were given
};

// The state of a plan sample (accelerations included).
State state_from_sample(const PlanSample& sample);

// Reads the header and the one data row of a CSV with `mcpc sample`'s columns (more columns, in
// any order, are ignored; the accelerations base_ax.. and a_* are optional, all or none). Throws
// std::runtime_error naming the file, the line and the column.
State read_state_csv(const std::string& path, const Scenario& scenario);

// Coordinates and their time derivatives of a state: roll, pitch, yaw from the base orientation,
// each the representative nearest `reference` (an executing plan's coordinates, so that a yaw
// past π stays continuous), their rates from ω (base_coordinates.hpp's map inverted; throws
// std::invalid_argument at pitch ±π/2). ddx is filled only when the state has accelerations.
void state_coordinates(const State& state, const Eigen::VectorXd& reference, Eigen::VectorXd& x,
                       Eigen::VectorXd& dx, Eigen::VectorXd* ddx = nullptr);

}  // namespace mcpc::planner
