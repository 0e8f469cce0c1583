// The multi-contact motion problem as a solver-independent NLP (paper sections 3–6):
//     min f(z)   subject to   g_l ≤ g(z) ≤ g_u,   z_l ≤ z ≤ z_u.
//
// Variables z, in this order:
//   * per phase k and free coordinate c, the control points p_{k,3..8} (phase 0's p_0..p_2 hold the
//     initial posture at rest; a later phase's p_0..p_2 follow from the previous phase by C²
//     continuity, bspline.hpp); locked joints have none (held at their initial value);
//   * per phase its duration T_k;
//   * per phase and active placement the force shares σ at the phase's start and end (σ = 1/β of
//     the paper, model::ContactPointTpl): 0 where the contact is made at the start or broken at the
//     end, so forces and torques are continuous; the shares of each phase end sum to 1, which fixes
//     the scale the forces do not depend on;
//   * per placement its free (κ = 0) components, one unknown held over every phase it spans.
// Constraints g, in this order:
//   * joint position limits of the control points continuity computes (the others are bounds);
//   * joint velocity limits on the derivative's control points (appendix B, eq. .12–.13);
//   * the final state at rest (p_6 = p_7 = p_8 of the last phase);
//   * the share sums;
//   * per interval: joint torques, normal forces and the friction pyramid inscribed in the cone
//     (|f_x|, |f_y| ≤ μ/√2 f_z) of every contact point, the contact frames' position and
//     orientation errors against their placements (|·| ≤ ε), and the swing bodies' clearance above
//     the floor. `taylor`: on the control points ρ of the order-N polynomials, tightened by the
//     truncation margins; `grid`: at each interval's start only, with the plain double model (the
//     classical method the paper compares against).
// Rows are scaled by their natural units (the torque limit, m·g, ε). The cost is eq. (6.1) with
// joint jerks, integrated exactly from the polynomials (docs/planner.md).
#pragma once

#include <memory>
#include <string>
#include <utility>
#include <vector>

#include <Eigen/Core>

#include "mcpc/planner/plan.hpp"
#include "mcpc/planner/scenario.hpp"

namespace mcpc::planner {

// What is fixed for a problem's shape (planner/nlp/src/problem_structure.hpp): built once,
// immutable, shared by the problems of one shape.
struct ProblemShape;

struct ProblemOptions {
  Discretisation discretisation = Discretisation::taylor;
  int taylor_order = 5;
  int threads = 0;             // interval evaluation threads; 0: one per core
  double margin_safety = 3.0;  // γ of docs/taylor.md
  double margin_cap = 0.1;     // a margin is at most this fraction of its limit's range
  // Weight of the contact regularisation, weight · ∫ Σ (error / ε)² dt over the contact rows: it
  // keeps the contact errors inside their bounds ±ε instead of on them, where the rows of a
  // static contact (every control point of a constant error at once) are degenerate and IPOPT
  // crawls (docs/planner.md).
  double contact_regularisation = 1.0;
  // The smallest force share σ of a contact at a phase end it persists through (made or broken
  // there: 0). Where σ → 0 at an end, the contact's weight in the force distribution vanishes
  // and, when the contacts left cannot carry the wrench alone (a hand with one point beside a
  // foot whose share also vanishes), the distribution has a pole just past the end: the Taylor
  // polynomials diverge there and the truncation margins explode (docs/planner.md).
  double minimum_share = 0.05;
  // A test hook: the intervals' cost shares and gradients are summed last interval first, and
  // each per-interval row's terms (value and Jacobian entries) last term first. The same problem
  // up to rounding: a plan must not depend on it (docs/convergence.md).
  bool reverse_summation = false;
  // The collision family skips the primitive pairs of an interval that cannot bring a row below
  // its ceiling (swept bounding spheres, docs/collisions.md); off: every pair searched, the same
  // values (a test compares them).
  bool collision_pruning = true;
};

// What a constraint row is, for messages: family ("torque", "friction", "contact position", …),
// phase and interval (−1 when not per interval), and what it constrains (a joint, a contact).
struct ConstraintInfo {
  std::string family;
  int phase = -1;
  int interval = -1;
  std::string what;
};

// Where the evaluation time went (seconds, wall clock) since the last reset.
struct EvaluationTimes {
  double intervals = 0.0;  // interval dynamics, kinematics and their Jacobians (parallel)
  double rest = 0.0;       // everything else of the NLP's evaluation
  int evaluations = 0;     // value evaluations
  int jacobians = 0;       // Jacobian evaluations
  // The collision family (docs/collisions.md): its sources' time summed over the threads (part
  // of `intervals`' wall time), and the primitive pairs asked for over the evaluations, of which
  // the swept bounding spheres pruned (skipped without a search).
  double collisions = 0.0;
  long collision_members = 0;
  long collision_pruned = 0;
};

// A row after a margin update: how far its value breaks its new bound beyond a third of its new
// margin (> 0 asks for another solve), and its margin before and after (scaled row units).
struct MarginShortfall {
  ConstraintInfo info;
  double shortfall = 0.0;
  double margin_before = 0.0, margin_after = 0.0;
};

// The initial trajectory the solver starts from (a quasi-static guess, a previous plan).
struct TrajectoryGuess {
  std::vector<double> durations_s;                      // per phase
  std::vector<Eigen::MatrixXd> control_points;          // per phase: coordinates × 9
  std::vector<Eigen::Matrix<double, 6, 1>> placements;  // per placement (free components used)
};

// The cost's parts at a point: eq. (6.1)'s terms, and the regularisation terms outside the paper
// (the contact regularisation, the posture and final-posture terms of docs/scenarios.md).
struct CostBreakdown {
  double torque = 0.0, jerk = 0.0, time = 0.0;
  double contact = 0.0, posture = 0.0, final_posture = 0.0;
  double paper() const { return torque + jerk + time; }
  double regularisation() const { return contact + posture + final_posture; }
};

class MotionProblem {
 public:
  virtual ~MotionProblem() = default;

  // Builds the problem and its Jacobian structure (from the model and the contact sequence only).
  // The problem keeps its own copy of the scenario (scenario() returns it): the argument need not
  // outlive it. Throws std::invalid_argument naming what is wrong (an unsupported Taylor order, …).
  static std::unique_ptr<MotionProblem> create(const Scenario& scenario,
                                               const ProblemOptions& options);
  // The same, sharing `shape` (another problem's shape()) when the scenario has it: the
  // intervals' structure, sparsity and row list are then not built again. A shape that does not
  // fit (another shape of window, order or discretisation) is not an error: the problem builds
  // its own.
  static std::unique_ptr<MotionProblem> create(const Scenario& scenario,
                                               const ProblemOptions& options,
                                               std::shared_ptr<const ProblemShape> shape);

  virtual const Scenario& scenario() const = 0;
  virtual const ProblemOptions& options() const = 0;
  virtual int threads() const = 0;  // the evaluation's threads: options().threads, 0 resolved
  virtual int variable_count() const = 0;
  virtual int constraint_count() const = 0;
  virtual int jacobian_nonzeros() const = 0;

  // Bounds with the current margins (a solve keeps them fixed).
  virtual void bounds(double* z_lower, double* z_upper, double* g_lower, double* g_upper) const = 0;
  virtual Eigen::VectorXd variables(const TrajectoryGuess& guess) const = 0;
  virtual Eigen::VectorXd variables(const Plan& plan) const = 0;

  // Evaluations at z (cached: values and the Jacobian at the same z evaluate the intervals once).
  // Return false when the dynamics cannot be evaluated there (a singular contact distribution).
  virtual bool objective(const double* z, double& f) = 0;
  virtual bool gradient(const double* z, double* grad) = 0;
  virtual bool constraints(const double* z, double* g) = 0;
  virtual void jacobian_structure(int* rows, int* columns) const = 0;
  virtual bool jacobian(const double* z, double* values) = 0;

  // The cost as squares and its time term: f = Σ r_i² + c Σ_k T_k, the residuals r being the
  // torque term's (√(a h) Lᵀρ_j per joint and interval, G = L Lᵀ), the contact regularisation's
  // and the jerks' (docs/planner.md). Their Gauss–Newton Hessian H = 2 Σ ∇r_i ∇r_iᵀ is the lower
  // triangle of a structure computed once from the layout: IPOPT's hessian_approximation=exact
  // with it leaves out the curvature of the residuals and of the constraints.
  virtual int cost_residual_count() const = 0;
  virtual bool cost_residuals(const double* z, double* r) = 0;
  virtual int hessian_nonzeros() const = 0;
  virtual void hessian_structure(int* rows, int* columns) const = 0;
  virtual bool hessian(const double* z, double* values) = 0;

  // The Lagrangian's Hessian approximation σ H_GN + Σ_v B_v in the structure above: the cost's
  // Gauss–Newton Hessian times obj_factor σ, plus per interval a partitioned quasi-Newton (SR1)
  // block for the curvature of its rows, Σ_{i ∈ v} λ_i ∇²g_i, updated from the last point this
  // was called at (docs/convergence.md). lambda: IPOPT's constraint multipliers (scaled rows).
  // The blocks persist across solves of this problem (a warm start keeps them) until
  // reset_hessian_memory().
  virtual bool lagrangian_hessian(const double* z, double obj_factor, const double* lambda,
                                  double* values) = 0;
  virtual void reset_hessian_memory() = 0;
  // Element updates applied and skipped since the last reset.
  virtual std::pair<long, long> hessian_updates() const = 0;

  // Recomputes the truncation margins at z (taylor only). With `cap`, each margin is limited to
  // options().margin_cap of its limit's range (a margin measured at an infeasible start could
  // otherwise make the problem infeasible). Returns, in scaled row units, the largest amount by
  // which a row's value at z breaks its new bound beyond a third of its new margin (so that the
  // measured gap stays covered at least twice): > 0 asks for a re-solve with the new margins.
  virtual double update_margins(const double* z, bool cap) = 0;
  // The rows with the largest shortfalls at the last update_margins, largest first (at most
  // `count`, and only rows whose margin changed or that break their bound).
  virtual std::vector<MarginShortfall> margin_shortfalls(int count) const = 0;

  virtual ConstraintInfo describe(int row) const = 0;
  // The plan at z: a const read (it uses no evaluation state), safe to call from another thread
  // while a solve evaluates the problem.
  virtual Plan plan(const double* z) const = 0;

  // The cost at z split into its parts (their sum is objective(z)). Throws std::runtime_error
  // where the dynamics cannot be evaluated. Not for real-time paths (it allocates).
  virtual CostBreakdown cost_breakdown(const double* z) = 0;

  virtual EvaluationTimes times() const = 0;
  virtual void reset_times() = 0;

  // Takes `scenario` as this problem's data when it has the problem's shape: a window of the same
  // scenario phases, placements, free components and rows, with another start state, remainder
  // or measured placements (the preview controller's next cycle). The structure, the evaluators
  // and their workspaces, the threads and the Hessian memory are kept; so are the truncation
  // margins, interval by interval (the same scenario phase and interval), with keep_margins,
  // else they restart at zero as in a new problem. Returns false, the problem unchanged, for a
  // scenario of another shape (build a new problem for it). Not during a solve of this problem.
  virtual bool rebase(const Scenario& scenario, bool keep_margins = true) = 0;

  // The problem's shape: what is fixed for it (the variables' and rows' structure, the
  // intervals' locals, the Jacobian's and Hessian's sparsity), built once by the first problem
  // of the shape and never changed (rebase() keeps the same object); shared by the problems
  // created with it.
  virtual std::shared_ptr<const ProblemShape> shape() const = 0;
};

}  // namespace mcpc::planner
