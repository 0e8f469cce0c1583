// Planning a window of the preview controller (window.hpp) with IPOPT: the problem of its cut,
// started from its guess (the executing plan's) or warm from a previous solution.
#pragma once

#include "mcpc/planner/ipopt_solver.hpp"
#include "mcpc/planner/window.hpp"

namespace mcpc::planner {

// Like plan_scenario, for a window: the plan says which scenario phases it covers and at which
// scenario time it starts (Plan::window). `warm`, when valid, is the primal-dual start (a previous
// solve of a problem of the same shape). Throws for bad input; a failed solve is not an exception.
PlanningOutcome plan_window(const Window& window, const ProblemOptions& options,
                            SolveSettings settings, const WarmStart* warm = nullptr);
// The same with a problem built for the window's scenario (a window of the same shape solved
// again keeps its margins with SolveSettings::measure_start_margins false), and optionally the
// problem's solver session (IPOPT's application and the KKT analyses kept between its solves).
PlanningOutcome plan_window(const Window& window, MotionProblem& problem, SolveSettings settings,
                            const WarmStart* warm = nullptr, SolverSession* session = nullptr);

}  // namespace mcpc::planner
