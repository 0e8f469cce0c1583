// Solving a MotionProblem with IPOPT (the only place mcpc includes IPOPT): a thin TNLP adapter,
// the truncation-margin rounds (IPOPT keeps bounds fixed within a solve, so the margins are
// constants of a solve: solve, recompute them at the solution, re-solve warm until the solution
// satisfies the bounds its own margins give), and warm starts from a previous solution with all
// its multipliers (the receding-horizon controller's path).
#pragma once

#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include <Eigen/Core>

#include "mcpc/planner/motion_problem.hpp"
#include "mcpc/planner/scenario.hpp"

namespace mcpc::planner {

// One IPOPT iteration, as the progress callback sees it.
struct SolveProgress {
  int round = 0;      // margin round (0: the first solve)
  int iteration = 0;  // IPOPT's iteration counter within the round
  double cost = 0.0;
  double violation = 0.0;  // IPOPT's primal infeasibility (scaled rows)
  double elapsed_s = 0.0;  // since solve() started
  // mcpc's own measure at this iterate, when the iterate was recorded (below: its rows' and
  // variables' largest excess over their bounds, scaled rows, as worst_rows measures it); −1
  // when it was not (a restoration-phase iterate, or one whose evaluation IPOPT had not asked
  // for last).
  double row_violation = -1.0;
};

// A primal-dual point to start from: the variables, the bound multipliers and the constraint
// multipliers of a previous solve of a problem with the same structure.
struct WarmStart {
  Eigen::VectorXd z, z_lower, z_upper, lambda;
  bool valid() const { return z.size() > 0; }
};

// The solver of IPOPT's KKT systems: mcpc's own, which eliminates every inequality row's slack
// and multiplier and factorises the dense Schur complement on the variables (docs/planner.md), or
// MUMPS, IPOPT's general sparse solver.
enum class LinearSolver { condensed, mumps };

struct SolveSettings {
  int max_iterations = 3000;  // per round
  double tolerance = 1e-4;    // IPOPT `tol`
  // IPOPT stops at an "acceptable" point after `acceptable_iterations` such iterations in a row:
  // optimality to acceptable_tolerance, but the constraints to acceptable_violation (scaled rows),
  // as tight as at a full success. The dense verifier checks feasibility independently.
  double acceptable_tolerance = 1e-2;
  int acceptable_iterations = 10;
  double acceptable_violation = 1e-6;
  double objective_scaling = 0.01;  // IPOPT `obj_scaling_factor`
  // A feasible iterate (IPOPT's primal infeasibility within acceptable_violation) whose cost has
  // not fallen by stall_decrease (relative) over stall_iterations iterations ends the round with
  // the status "Feasible_Cost_Stalled": every constraint holds, optimality is not certified. The
  // L-BFGS Hessian creeps for hundreds of iterations near the walk's optimum (docs/planner.md).
  // 0 iterations: never.
  int stall_iterations = 100;
  double stall_decrease = 0.01;
  int max_margin_rounds = 4;  // solves until the margins settle, at most
  // Wall time (s, from solve()'s start) after which IPOPT is stopped: the result says
  // "Deadline_Feasible" (success: every row holds there, optimality not certified) or
  // "Deadline_Infeasible", and `deadline` is set. 0: none. The point returned is the best
  // feasible iterate of the round (SolveResult::best), not necessarily the one IPOPT stopped at;
  // so it is when the iteration cap stops a round (docs/windows.md).
  double deadline_s = 0.0;
  // Measure the margins at the starting point before the first round (capped). false keeps the
  // problem's current margins: a problem of the same shape solved again (a new state, a shift)
  // carries over the margins of its last solve.
  bool measure_start_margins = true;
  // A warm start that is already an acceptable point by IPOPT's own test (optimality error and
  // complementarity within acceptable_tolerance, the rows within acceptable_violation) ends the
  // round at iteration 0 with the status "Warm_Start_Acceptable" (success when every row holds
  // there), instead of the step IPOPT takes before its first acceptable test.
  bool accept_warm_start = true;
  double margin_settle = 1e-6;  // scaled row units: a bound that moves less counts as settled
  // The Hessian IPOPT works with; unset: the scenario's in plan_scenario, L-BFGS in solve().
  std::optional<Hessian> hessian;
  LinearSolver linear_solver = LinearSolver::condensed;
  int print_level = 0;                                        // IPOPT's own output
  std::vector<std::pair<std::string, SolverOption>> options;  // passed through (the scenario's)
  std::function<void(const SolveProgress&)> progress;         // called every iteration
  // Called after the margins are re-measured at a round's solution: the round (0: the first),
  // the largest shortfall, whether that is settled (≤ margin_settle), and the rows that fall
  // shortest.
  std::function<void(int, double, bool, const std::vector<MarginShortfall>&)> margin_round;
};

// The iterates of a round that IPOPT's deadline or iteration cap stopped: IPOPT 3.11's iteration
// callback hands over no iterate, so the TNLP keeps the point of the last evaluation of the cost
// and the rows, and at each callback in IPOPT's regular mode, when both were at one point whose
// cost is the callback's (IPOPT's current, accepted iterate: after a second-order correction the
// corrected point, never a rejected trial; restoration-phase iterates are not recorded), records
// its violation by mcpc's own measure. The best is the feasible one (violation ≤ 1e-6, scaled, as
// worst_rows counts a row as holding) of lowest cost.
struct BestIterate {
  int recorded = 0;        // iterates recorded in the round
  bool found = false;      // one of them was feasible
  bool returned = false;   // it was returned instead of IPOPT's last iterate (lower cost, or the
                           // last one infeasible); its multipliers are then the last iterate's
  int round = -1;          // the margin round it belongs to
  int iteration = -1;      // IPOPT's iteration counter at it
  double violation = 0.0;  // its largest bound excess (scaled rows, ≤ 1e-6)
  double cost = 0.0;       // its cost
};

// A constraint row at the final point and how far it is outside its bounds (scaled units).
struct Violation {
  ConstraintInfo info;
  double amount = 0.0;
};

// The worst rows outside their bounds (by more than 1e-6, scaled) at z, one per (family, phase),
// worst first; none where the rows cannot be evaluated.
std::vector<Violation> worst_rows(MotionProblem& problem, const Eigen::VectorXd& z);

struct SolveResult {
  bool success = false;   // every constraint met (optimal, acceptable, or feasible and stalled)
  bool deadline = false;  // stopped by SolveSettings::deadline_s
  std::string status;     // IPOPT's, e.g. "Solve_Succeeded", or "Feasible_Cost_Stalled"
  int iterations = 0;     // all rounds
  int rounds = 0;
  double seconds = 0.0;
  double solver_seconds = 0.0;  // inside IPOPT (its linear algebra, line search, L-BFGS)
  EvaluationTimes times;        // inside the NLP's evaluation
  double cost = 0.0;
  double violation = 0.0;        // largest bound violation at the solution, scaled units
  WarmStart solution;            // primal and dual: a warm start for the next solve
  std::vector<Violation> worst;  // the worst violated rows, one per family and phase
  // The condensed KKT solver was asked for but the structure did not split as it needs: the
  // rounds from the first such one on were solved with MUMPS (and a message said so on stderr).
  bool fell_back_to_mumps = false;
  // The last round's best feasible iterate, when its deadline or iteration cap stopped it.
  BestIterate best;
};

// What solves of one problem share when it is solved again and again (the preview controller's
// window of a shape, every cycle): IPOPT's application, created and initialised once (its
// options are set afresh for every solve), and the condensed KKT solver's analyses of the
// problem's KKT structure with their threads (kkt::AnalysisCache), so that a solve of the same
// structure only factorises. Use one session with one problem only, from one thread at a time.
class SolverSession {
 public:
  SolverSession();
  ~SolverSession();
  SolverSession(const SolverSession&) = delete;
  SolverSession& operator=(const SolverSession&) = delete;
  int solves() const;        // solve() calls with this session
  int kkt_analyses() const;  // KKT structures IPOPT had analysed
  int kkt_reused() const;    // of which a kept analysis answered
  struct Impl;

 private:
  friend SolveResult solve(MotionProblem&, const Eigen::VectorXd&, const SolveSettings&,
                           const WarmStart*, SolverSession*);
  std::unique_ptr<Impl> impl_;
};

// Solves from z0 (or from `warm`, when valid: primal and dual, with IPOPT's warm-start options and
// small bound pushes). Never throws for an infeasible or failed solve: `success` says. `session`
// (optional): IPOPT's application and the KKT analyses kept from the last solve of this problem.
SolveResult solve(MotionProblem& problem, const Eigen::VectorXd& z0, const SolveSettings& settings,
                  const WarmStart* warm = nullptr, SolverSession* session = nullptr);

}  // namespace mcpc::planner

namespace mcpc::planner {

// A scenario planned from its quasi-static initial guess (initial_guess.hpp): the problem built
// with the scenario's discretisation and order (or the overrides), IPOPT with the scenario's
// options, the margin rounds, and the plan with its solver report filled in. Throws for bad input
// (an unreachable placement in the guess, an unsupported order); a failed solve is not an
// exception: `result.success` says, and `plan.solver.success` is false.
struct PlanningOutcome {
  Plan plan;
  SolveResult result;
  int variables = 0, constraints = 0, nonzeros = 0;
  CostBreakdown cost;  // at the plan's point: eq. (6.1) and the regularisation terms
};
PlanningOutcome plan_scenario(const Scenario& scenario, const ProblemOptions& options,
                              SolveSettings settings);

// A solve's result as a PlanningOutcome of `problem`: the problem's sizes, the plan at the
// solution (z0 when there is none) with its solver report, and the cost breakdown there (zeros
// where the dynamics are singular). Shared by IPOPT's and the online solver's plans.
PlanningOutcome planning_outcome(MotionProblem& problem, const Eigen::VectorXd& z0,
                                 SolveResult result);

// The part of plan_scenario and plan_window after the start: the scenario's IPOPT options ahead of
// the settings' own, its Hessian unless the settings choose one, the solve from z0 (or `warm`),
// and the plan at its solution (z0 when there is none) with its solver report and cost breakdown.
PlanningOutcome solve_to_plan(MotionProblem& problem, const Scenario& scenario,
                              const Eigen::VectorXd& z0, SolveSettings settings,
                              const WarmStart* warm = nullptr, SolverSession* session = nullptr);

}  // namespace mcpc::planner
