#include "mcpc/planner/plan_window.hpp"

#include <memory>
#include <utility>

namespace mcpc::planner {

PlanningOutcome plan_window(const Window& window, const ProblemOptions& options,
                            SolveSettings settings, const WarmStart* warm) {
  std::unique_ptr<MotionProblem> problem = MotionProblem::create(window.scenario, options);
  return plan_window(window, *problem, std::move(settings), warm);
}

PlanningOutcome plan_window(const Window& window, MotionProblem& problem_ref,
                            SolveSettings settings, const WarmStart* warm) {
  const Scenario& scenario = window.scenario;
  MotionProblem* problem = &problem_ref;
  const Eigen::VectorXd z0 = problem->variables(window.guess);
  settings.options.insert(settings.options.begin(), scenario.solver_options.begin(),
                          scenario.solver_options.end());
  if (!settings.hessian) settings.hessian = scenario.hessian;
  PlanningOutcome outcome;
  outcome.variables = problem->variable_count();
  outcome.constraints = problem->constraint_count();
  outcome.nonzeros = problem->jacobian_nonzeros();
  outcome.result = solve(*problem, z0, settings, warm);
  const Eigen::VectorXd& z = outcome.result.solution.valid() ? outcome.result.solution.z : z0;
  outcome.plan = problem->plan(z.data());
  SolverReport& report = outcome.plan.solver;
  report.status = outcome.result.status;
  report.success = outcome.result.success;
  report.iterations = outcome.result.iterations;
  report.seconds = outcome.result.seconds;
  report.variables = outcome.variables;
  report.constraints = outcome.constraints;
  report.cost = outcome.result.cost;
  report.constraint_violation = outcome.result.violation;
  report.margin_rounds = outcome.result.rounds;
  report.interval_seconds = outcome.result.times.intervals;
  report.nlp_seconds = outcome.result.times.rest;
  report.solver_seconds = outcome.result.solver_seconds;
  return outcome;
}

}  // namespace mcpc::planner
