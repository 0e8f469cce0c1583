// A plan's primal-dual solution on disk (solution.json: {"z", "z_lower", "z_upper", "lambda"}, the
// format `mcpc run` writes beside plan.json): what the preview controller's first window is
// shifted from. `mcpc bench warmstart --plans DIR` keeps its offline plans this way.
#pragma once

#include <string>

#include "mcpc/planner/ipopt_solver.hpp"

namespace mcpc::mpc {

// Throws std::runtime_error naming the file when it cannot be written.
void write_solution_file(const planner::WarmStart& solution, const std::string& path);
// Throws std::runtime_error naming the file and what is wrong (unreadable, not JSON, a list
// missing, bound multipliers of another size than z).
planner::WarmStart read_solution_file(const std::string& path);

}  // namespace mcpc::mpc
