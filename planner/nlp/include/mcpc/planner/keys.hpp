// Keys of a MotionProblem's variables and rows, so that a primal-dual solution maps from one
// window onto the next (docs/windows.md): a variable is a control point (scenario phase,
// coordinate, index), a duration (scenario phase), a force share (scenario phase, placement of the
// full scenario, start or end) or a free placement component (placement, component); a row is its
// family, scenario phase, interval, what it constrains (a joint, a contact) and its ordinal among
// the rows with the same four.
#pragma once

#include <compare>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "mcpc/planner/motion_problem.hpp"

namespace mcpc::planner {

struct VariableKey {
  enum Kind { control_point, duration, share_start, share_end, placement } kind = control_point;
  int phase = -1;  // scenario phase (−1: a placement component)
  int item = -1;   // coordinate (control point), full-scenario placement (share, placement)
  int index = -1;  // control point 3..8, pose component 0..5
  // A window's first phase, cut inside its scenario phase: its control points and duration
  // describe the remainder from the window's start, so they match only a window starting then.
  double start_time_s = 0.0;
  auto operator<=>(const VariableKey&) const = default;
};

struct RowKey {
  std::string family;
  int phase = -1;  // scenario phase
  int interval = -1;
  std::string what;
  int ordinal = 0;
  auto operator<=>(const RowKey&) const = default;
};

// The start time the keys of a scenario's first phase carry (VariableKey::start_time_s): a
// window's start when it is cut inside its scenario phase, 0 otherwise.
double first_phase_key_time(const Scenario& scenario);

std::vector<VariableKey> variable_keys(const MotionProblem& problem);
std::vector<RowKey> row_keys(const MotionProblem& problem);

}  // namespace mcpc::planner
