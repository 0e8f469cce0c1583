// Shifting a window's primal-dual solution onto the next window (docs/windows.md), by the keys of
// the variables and rows (keys.hpp).
#pragma once

#include <string>
#include <vector>

#include <Eigen/Core>

#include "mcpc/planner/ipopt_solver.hpp"
#include "mcpc/planner/keys.hpp"

namespace mcpc::planner {

// What shift() could not map.
struct ShiftReport {
  int variables = 0, variables_mapped = 0;  // the others come from the tail
  int rows = 0, rows_mapped = 0;            // the others' multipliers start at 0
  // Of the unmapped variables: the first phase's start shares of a window that starts later in
  // the same scenario phase, interpolated from the previous solution's start and end shares
  // (they evolve linearly over a phase) instead of taken from the tail.
  int shares_interpolated = 0;
  std::vector<std::string> unmapped;  // the first few unmapped variables and rows, readable
};

// A warm start for `to` from `previous` (a solution of `from`): every variable and multiplier
// whose key both problems have is carried over; the rest — the new tail, and the first phase's
// control points and duration when the windows start at different times — comes from `tail`
// (to's variables from the executing or offline plan: window guess), bound multipliers 0 there,
// row multipliers 0 for rows `from` did not have. `report` (optional) says what was not mapped.
WarmStart shift(const WarmStart& previous, const MotionProblem& from, const MotionProblem& to,
                const Eigen::VectorXd& tail, ShiftReport* report = nullptr);

}  // namespace mcpc::planner
