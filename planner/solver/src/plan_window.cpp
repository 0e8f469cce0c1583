#include "mcpc/planner/plan_window.hpp"

#include <memory>
#include <utility>

namespace mcpc::planner {

PlanningOutcome plan_window(const Window& window, const ProblemOptions& options,
                            SolveSettings settings, const WarmStart* warm) {
  std::unique_ptr<MotionProblem> problem = MotionProblem::create(window.scenario, options);
  return plan_window(window, *problem, std::move(settings), warm);
}

PlanningOutcome plan_window(const Window& window, MotionProblem& problem, SolveSettings settings,
                            const WarmStart* warm, SolverSession* session) {
  return solve_to_plan(problem, window.scenario, problem.variables(window.guess),
                       std::move(settings), warm, session);
}

}  // namespace mcpc::planner
