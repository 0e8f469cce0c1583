// The part of MotionProblem that does not depend on the Taylor order: the variable layout, the
// control points as functions of the variables, the rows that are not per interval (their
// families: constraints/layout_row_family.hpp), and the conversion to and from plans. Private to
// planner/nlp.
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
  bool has_start_map() const { return start_active_; }

  // What load computes from z: durations, continuity maps, the start map and all 9 control
  // points of every phase.
  struct Loaded {
    std::vector<double> durations;
    std::vector<ContinuityMap> continuity;  // continuity[k]: from phase k−1 into phase k (k ≥ 1)
    std::vector<Eigen::MatrixXd> points;
    StartMap start;
  };
  // Loads z into the layout's own state, which the accessors below read (the evaluation's), or
  // into `into` (a const read: plan()).
  void load(const double* z) { load(z, loaded_); }
  void load(const double* z, Loaded& into) const;
  const Eigen::MatrixXd& points(int phase) const {
    return loaded_.points[static_cast<std::size_t>(phase)];
  }
  double duration(int phase) const { return loaded_.durations[static_cast<std::size_t>(phase)]; }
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

  void variable_bounds(double* lower, double* upper) const;
  Eigen::VectorXd variables(const TrajectoryGuess& guess) const;
  Eigen::VectorXd variables(const Plan& plan) const;
  // The plan at z: a const read of z and the structure (the layout's own state is not used, so
  // another thread may evaluate meanwhile).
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
  bool start_active_ = false;
  std::vector<SmallRow> rows_;
  Loaded fresh_;   // sized, for a load into a new state
  Loaded loaded_;  // the evaluation's state
};

}  // namespace mcpc::planner::detail
