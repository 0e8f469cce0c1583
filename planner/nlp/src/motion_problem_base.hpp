// The part of MotionProblem that does not depend on the Taylor order, compiled once
// (motion_problem_base.cpp) for every order and the grid: the problem's data (its own scenario,
// the layout, the families' rows, the cost terms, the margins), its shape (ProblemShape, shared
// and immutable), the bounds, the copies out of the evaluation cache, the Hessians' assembly, the
// margins' bookkeeping, the descriptions, the plan and rebase(). MotionProblemImpl<N, Grid>
// (motion_problem_impl.hpp) adds what uses N: the interval evaluators, their workspaces and the
// evaluation. Private to planner/nlp.
#pragma once

#include <array>
#include <memory>
#include <utility>
#include <vector>

#include <Eigen/Core>

#include "constraints/constraint_family.hpp"
#include "costs/cost_term.hpp"
#include "mcpc/planner/interval_jacobian.hpp"
#include "mcpc/planner/motion_problem.hpp"
#include "mcpc/planner/thread_pool.hpp"
#include "partitioned_quasi_newton.hpp"
#include "posture_cost.hpp"
#include "problem_layout.hpp"
#include "problem_structure.hpp"

namespace mcpc::planner::detail {

class MotionProblemBase : public MotionProblem {
 public:
  // The order-dependent cost term (the torque term's Gram matrix), made by the implementation.
  using TorqueCostFactory = std::unique_ptr<CostTerm> (*)(double weight);

  const Scenario& scenario() const override { return scenario_; }
  const ProblemOptions& options() const override { return options_; }
  int threads() const override { return pool_.size(); }
  int variable_count() const override { return layout_.variable_count(); }
  int constraint_count() const override { return shape_->rows; }
  int jacobian_nonzeros() const override { return shape_->nonzeros; }
  void bounds(double* z_lower, double* z_upper, double* g_lower, double* g_upper) const override;
  Eigen::VectorXd variables(const TrajectoryGuess& guess) const override {
    return layout_.variables(guess);
  }
  Eigen::VectorXd variables(const Plan& plan) const override { return layout_.variables(plan); }
  bool objective(const double* z, double& f) override;
  bool gradient(const double* z, double* grad) override;
  bool constraints(const double* z, double* g) override;
  void jacobian_structure(int* rows, int* columns) const override;
  bool jacobian(const double* z, double* values) override;
  int cost_residual_count() const override { return shape_->residuals; }
  bool cost_residuals(const double* z, double* r) override;
  int hessian_nonzeros() const override { return static_cast<int>(shape_->hessian_rows.size()); }
  void hessian_structure(int* rows, int* columns) const override;
  bool hessian(const double* z, double* values) override;
  bool lagrangian_hessian(const double* z, double obj_factor, const double* lambda,
                          double* values) override;
  void reset_hessian_memory() override { quasi_newton_.reset(); }
  std::pair<long, long> hessian_updates() const override {
    return {quasi_newton_.statistics().updates, quasi_newton_.statistics().skipped};
  }
  double update_margins(const double* z, bool cap) override;
  std::vector<MarginShortfall> margin_shortfalls(int count) const override;
  ConstraintInfo describe(int row) const override;
  Plan plan(const double* z) const override { return layout_.plan(z); }
  CostBreakdown cost_breakdown(const double* z) override;
  EvaluationTimes times() const override { return times_; }
  void reset_times() override { times_ = {}; }
  bool rebase(const Scenario& scenario, bool keep_margins) override;
  std::shared_ptr<const ProblemShape> shape() const override { return shape_; }

 protected:
  // The scenario's data: its copy, the layout, the posture terms, the families, the cost terms
  // and every phase's rows (order: the implementation's N; grid: its discretisation).
  MotionProblemBase(const Scenario& scenario, const ProblemOptions& options, int order, bool grid,
                    TorqueCostFactory torque_cost);

  // The interval evaluation at z (the implementation's): values, and with_jacobian the Jacobian,
  // gradient (and, in Hessian mode, the Gauss–Newton blocks), into the cache below.
  virtual bool evaluate(const double* z, bool with_jacobian) = 0;
  // Measures every interval's truncation margins at z into margins_ (the implementation's).
  virtual bool measure_margins(const double* z) = 0;

  // Whether the problem's data (layout, posture terms, phases) has the structure of `shape`.
  bool fits(const ProblemShape& shape) const;
  // Completes a shape whose intervals the implementation has set up (their locals and row
  // locals): the row and entry offsets, the schedule, the Hessian's structure, the sizes.
  void complete_shape(ProblemShape& shape) const;
  // Takes the shape (built, or given and fitting) and sizes the data and caches for it.
  void adopt_shape(std::shared_ptr<const ProblemShape> shape);

  // What follows from the scenario's data, not its shape (the constructor's and rebase()'s).
  void make_families_and_costs();
  void reset_coefficients();
  void setup_phase(int k);
  // The structure a phase's rows give the problem: equal for two windows of the same shape.
  static bool same_structure(const PhaseSetup& a, const PhaseSetup& b);
  void fill_parameters(const IntervalSetup& iv, IntervalParameters& in, const double* z) const;
  void phase_coefficients(const double* z);
  double row_margin(const IntervalSetup& iv, const RowSpec& spec) const;
  const RowFamily& family_of(const RowSpec& spec) const {
    return *families_[static_cast<std::size_t>(spec.family)];
  }
  bool regularised(const RowSpec& spec) const {
    return regularised_[static_cast<std::size_t>(spec.family)];
  }
  // Where a row of an interval is evaluated, for its family's hooks.
  RowSite row_site(const IntervalSetup& iv, const RowSpec& spec) const {
    RowSite site;
    site.phase = iv.phase;
    site.interval = iv.index;
    site.end_knot = iv.end_knot;
    site.phase_start = iv.index == 0 && spec.m == 0 && !iv.end_knot;
    site.phase_end = grid_ ? iv.end_knot : iv.index == kIntervalsPerPhase - 1 && spec.m == order_;
    return site;
  }
  static constexpr int kDyn = source_index(IntervalSource::dynamics);
  static constexpr int kKin = source_index(IntervalSource::kinematics);
  static constexpr int kCol = source_index(IntervalSource::collision);

  const int order_;   // N
  const bool grid_;   // the grid discretisation
  const int points_;  // N + 1: ρ's control points per output (the grid reads the first)
  TorqueCostFactory torque_cost_;
  // The problem's own copy: the layout and the families refer to it; rebase() replaces its
  // contents (never the object).
  Scenario scenario_;
  const ProblemOptions options_;
  ProblemLayout layout_;
  // The posture and final-posture terms: their residuals follow the intervals', their Hessian
  // entries are the diagonal ones of their variables (the shape's posture_hessian_index).
  PostureCost posture_;
  // The constraint families (constraints/families.cpp) and, per family, whether the contact
  // regularisation penalises its rows.
  std::vector<std::unique_ptr<RowFamily>> families_;
  std::vector<bool> regularised_;
  std::vector<std::unique_ptr<CostTerm>> costs_;
  std::vector<const CostTerm*> row_costs_;  // the terms that take a part of the rows' entries
  std::vector<PhaseSetup> phases_;          // the data: this scenario's rows, bounds, terms
  std::shared_ptr<const ProblemShape> shape_;
  ThreadPool pool_;
  // Current coefficients of the orientation rows (per phase, parallel to terms) and their
  // derivatives with respect to the placement's roll, pitch, yaw.
  std::vector<std::vector<double>> coefficients_;
  std::vector<std::vector<std::array<double, 3>>> coefficient_derivatives_;
  // Per interval: the margins of its dynamics and kinematics outputs.
  std::vector<std::array<Eigen::VectorXd, kIntervalSources>> margins_;  // [interval][source]
  bool margins_capped_ = false;
  bool measured_at_solution_ = false;  // the margins were last measured uncapped (at a solution)
  // Per row, at the last update_margins: (shortfall, margin before, margin after), scaled.
  std::vector<std::array<double, 3>> shortfalls_;
  // Cache of the last evaluation.
  Eigen::VectorXd z_cached_;
  bool values_valid_ = false, jacobian_valid_ = false, eval_ok_ = false;
  double cost_ = 0.0;
  Eigen::VectorXd g_, grad_, jac_;
  // The cost's residuals and, once hessian() has been asked for, its Gauss–Newton Hessian: per
  // interval a dense block over its locals (evaluated with the Jacobian), summed into the entries.
  Eigen::VectorXd residual_;
  std::vector<Eigen::MatrixXd> hess_blocks_;
  // Per interval: its share of the cost and of the gradient (costs/cost_term.hpp).
  std::vector<IntervalCost> interval_costs_;
  bool hessian_mode_ = false, hessian_valid_ = false;
  // The constraints' curvature, one element per interval (lagrangian_hessian).
  PartitionedQuasiNewton quasi_newton_;
  EvaluationTimes times_;
};

}  // namespace mcpc::planner::detail
