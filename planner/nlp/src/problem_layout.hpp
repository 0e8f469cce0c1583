// The part of MotionProblem that does not depend on the Taylor order: the variable layout, the
// control points as functions of the variables, the rows that are not per interval, the jerk and
// time costs, and the conversion to and from plans. Private to planner/nlp.
#pragma once

#include <array>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "constraints/layout_row_family.hpp"
#include "mcpc/planner/bspline.hpp"
#include "mcpc/planner/motion_problem.hpp"

namespace mcpc::planner::detail {

// A control point as a function of the variables: value + Σ grad · z[var] (at most 5 terms: three
// control points of the previous phase and the two durations, for a point continuity computes).
struct PointExpression {
  double value = 0.0;
  int count = 0;
  std::array<int, 5> vars{};
  std::array<double, 5> grads{};
};

// A row that is not per interval: its variables (unique, sorted), bounds, and what its family
// (constraints/layout_row_family.hpp) needs to compute it.
struct SmallRow {
  std::vector<int> vars;
  double lower = 0.0, upper = 0.0;
  double scale = 1.0;
  ConstraintInfo info;
  const LayoutRowFamily* family = nullptr;
  int phase = 0, coordinate = 0, index = 0;  // the control point it concerns
  bool end = false;                          // share sums: the phase's end (else its start)
  // Adds d (unscaled) to the entry of variable var, one of vars, in out (vars order).
  void add_entry(double* out, int var, double d) const {
    const auto it = std::lower_bound(vars.begin(), vars.end(), var);
    out[it - vars.begin()] += d * scale;
  }
};

// Phase 0's first three control points of a window (Scenario::cut): from the state at its start,
// p_{0..2} = E⁻¹ (x, h ẋ, h² ẍ) with h = T_0 / 6 (bspline.hpp's phase_start_matrix), so they depend
// on phase 0's duration like the continuity maps on theirs.
struct StartMap {
  bool active = false;
  Eigen::MatrixXd value, derivative;  // coordinates × 3: p_j and ∂p_j/∂T_0
  void load(const ScenarioCut& cut, double T);
  double d_dT(int coordinate, int index) const { return derivative(coordinate, index); }
};

class ProblemLayout {
 public:
  ProblemLayout(const Scenario& scenario, const ProblemOptions& options);

  const Scenario& scenario() const { return *scenario_; }
  int coordinates() const { return coordinates_; }
  int phases() const { return static_cast<int>(scenario_->phases.size()); }
  int variable_count() const { return variables_; }

  int point_var(int phase, int coordinate, int index) const {
    return point_vars_[static_cast<std::size_t>((phase * coordinates_ + coordinate) * 9 + index)];
  }
  int duration_var(int phase) const { return duration_vars_[static_cast<std::size_t>(phase)]; }
  // Share of the a-th active placement of a phase at its start (end = false) or end.
  int share_var(int phase, int active, bool end) const {
    return share_vars_[static_cast<std::size_t>(phase)][static_cast<std::size_t>(2 * active + end)];
  }
  int free_var(int placement, int component) const {
    return free_vars_[static_cast<std::size_t>(6 * placement + component)];
  }
  bool locked(int coordinate) const {
    return coordinate >= 6 && scenario_->locked[static_cast<std::size_t>(coordinate - 6)];
  }
  const Eigen::VectorXd& initial_coordinates() const { return initial_; }
  // A window: phase 0's first control points follow from its start state (StartMap).
  bool has_start_map() const { return start_.active; }

  // Loads z: durations, continuity maps and all 9 control points of every phase.
  void load(const double* z);
  const Eigen::MatrixXd& points(int phase) const {
    return points_[static_cast<std::size_t>(phase)];
  }
  double duration(int phase) const { return durations_[static_cast<std::size_t>(phase)]; }
  double share(int phase, int active, bool end, const double* z) const;
  // Pose of a placement at z (imposed components from the scenario, free ones from z).
  Eigen::Matrix<double, 6, 1> placement_pose(int placement, const double* z) const;
  // Control point `index` of coordinate c in a phase, with its dependence on z (after load).
  PointExpression point(int phase, int coordinate, int index) const;
  // The variables a point can depend on (structure only).
  std::vector<int> point_structure(int phase, int coordinate, int index) const;

  // Rows that are not per interval (the layout row families'), and their values and Jacobian
  // entries (in `vars` order).
  const std::vector<SmallRow>& small_rows() const { return rows_; }
  void small_row_values(const double* z, double* g) const;
  void small_row_jacobian(const double* z, double* values) const;

  // Jerk and time cost (eq. 6.1 without the torque term) and its gradient (added into grad).
  double jerk_and_time_cost(double* grad) const;

  void variable_bounds(double* lower, double* upper) const;
  Eigen::VectorXd variables(const TrajectoryGuess& guess) const;
  Eigen::VectorXd variables(const Plan& plan) const;
  Plan plan(const double* z) const;

 private:
  const Scenario* scenario_;
  ProblemOptions options_;
  int coordinates_;
  int variables_ = 0;
  std::vector<int> point_vars_;  // (phase, coordinate, index) -> variable or −1
  std::vector<int> duration_vars_;
  std::vector<std::vector<int>> share_vars_;
  std::vector<int> free_vars_;
  Eigen::VectorXd initial_;
  StartMap start_;
  // Loaded state.
  std::vector<double> durations_;
  std::vector<ContinuityMap> continuity_;  // continuity_[k]: from phase k−1 into phase k (k ≥ 1)
  std::vector<Eigen::MatrixXd> points_;
  std::vector<SmallRow> rows_;
};

}  // namespace mcpc::planner::detail
