// The preview controller's own primal-dual interior-point solver (issue 24, docs/online_solver.md):
// a few Newton steps per cycle on a MotionProblem, warm-started from the previous window's
// shifted primal-dual solution, with the barrier parameter μ carried over from one cycle to the
// next instead of restarted (IPOPT restarts it at mu_init on every call). IPOPT-independent: it
// uses only the MotionProblem interface (bounds, cost, gradient, rows, Jacobian, the Gauss–Newton
// Hessian or the partitioned quasi-Newton Lagrangian Hessian) and LAPACK through Eigen.
//
// The problem, as IPOPT sees it: min σ f(z) subject to g_E(z) = c_E, l ≤ g_I(z) ≤ u,
// z_l ≤ z ≤ z_u, σ the objective scaling. Each inequality row gets a slack s (g_I(z) − s = 0,
// l ≤ s ≤ u), each finite bound of a variable or a slack a multiplier ≥ 0; the row multipliers λ
// follow IPOPT's sign convention (L = σ f + λᵀ g − z_Lᵀ(z − z_l) − z_Uᵀ(z_u − z)), so a
// WarmStart from IPOPT and one from this solver are interchangeable.
//
// The KKT system: the slacks, their multipliers and the bound multipliers are eliminated, which
// leaves on the free variables the dense n×n matrix
//     M = W + Σ_z + J_Iᵀ Σ_s J_I + ρ J_Eᵀ J_E   (Σ: multiplier / distance to the bound)
// and the equality rows by a Schur complement J_E M⁻¹ J_Eᵀ (ρ J_Eᵀ J_E, with its right side,
// leaves the step unchanged and makes M positive definite off the rows' null space). A variable
// that an equality row over it alone pins (a single support's force share) keeps no bound: the
// pair would be degenerate. The line search is IPOPT's filter with second-order corrections. W is
// the Gauss–Newton Hessian of the cost (positive semi-definite, so M is positive definite) or the
// partitioned quasi-Newton one; when the Cholesky factorisation of M fails, δ I is added (increased
// tenfold until it succeeds). J_Iᵀ Σ_s J_I is formed by groups of rows that share their columns (an
// interval's rows), as dense rank updates.
#pragma once

#include <string>

#include <Eigen/Core>

#include "mcpc/planner/ipopt_solver.hpp"
#include "mcpc/planner/motion_problem.hpp"

namespace mcpc::planner {

struct OnlineSettings {
  int max_iterations = 30;             // Newton steps per call (all margin rounds)
  double tolerance = 1e-4;             // the scaled optimality error of a full success
  double acceptable_tolerance = 1e-2;  // … of an acceptable point
  int acceptable_iterations = 1;       // acceptable points in a row that end the solve
  // Every row and variable within its bounds to this (scaled units) for any success.
  double acceptable_violation = 1e-6;
  double objective_scaling = 0.01;  // σ, as IPOPT's obj_scaling_factor (the multipliers match)
  // Wall time (s, from the call's start) after which the solve stops, returning the best
  // feasible iterate it has seen ("Deadline_Feasible") or the last one ("Deadline_Infeasible").
  // 0: none.
  double deadline_s = 0.0;
  // The barrier parameter. A warm start begins at OnlineMemory::mu (the last call's final μ,
  // clamped to [mu_min, mu_warm_max]; mu_warm when there is none); a cold one at mu_cold. μ
  // decreases (μ ← max(mu_min, min(0.2 μ, μ^1.5))) when the barrier problem's error is below
  // 10 μ; it is raised tenfold (up to mu_warm_max) when the fraction-to-boundary rule cuts two
  // steps in a row below raise_below: the perturbed start is then far from the central path of
  // the small μ, and the steps stall at the bounds. Held at 1e-6, the weight shift's shifted
  // window takes 10 Newton steps; started at 1e-3, 30 did not converge (docs/online_solver.md).
  double mu_cold = 0.1;
  double mu_warm = 1e-6;
  double mu_min = 1e-6;
  double mu_warm_max = 1e-4;
  double raise_below = 0.1;
  // Distance kept from a bound when a start is pushed inside (relative to max(1, |bound|), and at
  // most this fraction of the range): small for a warm start, IPOPT's default for a cold one.
  double warm_push = 1e-8;
  double cold_push = 1e-2;
  double violated_push = 1e-2;  // … for the slack of a row outside its bounds at the start
  // Hessian::gauss_newton or Hessian::partitioned_quasi_newton (limited_memory is refused).
  Hessian hessian = Hessian::gauss_newton;
  // ρ of the augmentation ρ J_Eᵀ J_E of the condensed matrix (the step is the same; M becomes
  // positive definite where W + Σ is so only on the equality rows' null space).
  double augmentation = 1.0;
  // δ_p I added to the condensed matrix: damps the steps along the directions the Gauss–Newton
  // Hessian leaves nearly flat (a step from a solution is then not large there).
  double proximal = 0.0;
  // A warm start's filter refuses trial points whose infeasibility (‖c‖₁, scaled rows) exceeds
  // max(warm_theta_max, 10 θ_start) (a cold one: IPOPT's 10⁴ max(1, θ_start)).
  double warm_theta_max = 1e4;
  int max_margin_rounds = 2;  // solves until the margins settle (as SolveSettings)
  double margin_settle = 1e-6;
  bool measure_start_margins = true;  // as SolveSettings
  int max_backtracks = 20;            // line search halvings
  bool trace = false;                 // one line per Newton step on stderr
};

// What a solver carries from one call to the next: the barrier parameter (and the problem's
// partitioned quasi-Newton blocks, which live in the problem).
struct OnlineMemory {
  double mu = 0.0;  // 0: none yet (a warm call then starts at OnlineSettings::mu_warm)
};

// Where the time went and what the iteration did.
struct OnlineReport {
  int newton_steps = 0;    // search directions computed (one KKT factorisation each, at least)
  int factorisations = 0;  // including the retries with a larger δ
  int backtracks = 0;      // line-search halvings, all steps
  int corrections = 0;     // second-order corrections accepted
  int mu_raises = 0;       // μ raised after steps cut short at the bounds
  double mu_start = 0.0, mu_final = 0.0;
  double regularisation = 0.0;  // the largest δ used
  double kkt_seconds = 0.0;     // assembly of M, its Cholesky and the Schur complement's, solves
  double evaluation_seconds = 0.0;
  double optimality_error = 0.0;  // the scaled error at the returned point
  std::string returned;           // "last" or "best feasible": which iterate was returned
};

// Solves from z0 (cold) or from `warm` (primal and, when their sizes fit, every multiplier).
// Never throws for a solve that fails: result.success says; result.status names the stop:
// Solve_Succeeded, Solved_To_Acceptable_Level, Warm_Start_Acceptable, Deadline_Feasible,
// Deadline_Infeasible, Iteration_Cap_Feasible (success: every row holds, optimality not reached),
// Maximum_Iterations_Exceeded, Feasible_No_Progress / Line_Search_Failed, Evaluation_Failed,
// Margins_Not_Evaluable, Margins_Did_Not_Settle. result.iterations counts Newton steps.
// Throws std::invalid_argument for settings it cannot use (the L-BFGS Hessian).
SolveResult solve_online(MotionProblem& problem, const Eigen::VectorXd& z0,
                         const OnlineSettings& settings, const WarmStart* warm = nullptr,
                         OnlineMemory* memory = nullptr, OnlineReport* report = nullptr);

// The plan at the solution (z0 when there is none) with its solver report and cost breakdown, as
// solve_to_plan does for IPOPT.
PlanningOutcome solve_online_to_plan(MotionProblem& problem, const Eigen::VectorXd& z0,
                                     const OnlineSettings& settings,
                                     const WarmStart* warm = nullptr,
                                     OnlineMemory* memory = nullptr,
                                     OnlineReport* report = nullptr);

}  // namespace mcpc::planner
