// What is fixed for a problem's shape and does not depend on the Taylor order: an interval's
// locals and row structure, the Hessian's sparsity over the intervals, a row's description, and
// the ProblemShape that holds them. Built once by the first problem of a shape; compiled once
// for every order. Private to planner/nlp.
#pragma once

#include <algorithm>
#include <memory>
#include <vector>

#include "constraints/constraint_family.hpp"

namespace mcpc::planner::detail {

struct IntervalSetup {
  int phase = 0, index = 0;
  bool end_knot = false;  // grid: the rows of the phase's final knot, on its last interval
  int row_begin = 0;
  long jac_begin = 0;
  std::vector<int> locals;                   // L: sorted global variables
  std::vector<std::vector<int>> row_locals;  // per row: indices into locals
  int residual_begin = 0;                    // its cost residuals (the cost terms', in order)
  std::vector<int> hessian_index;  // per local pair l ≥ l' (packed l(l+1)/2 + l'): entry
};

// The index of variable `var` in an interval's locals, or −1.
inline int local_of(const IntervalSetup& iv, int var) {
  const auto it = std::lower_bound(iv.locals.begin(), iv.locals.end(), var);
  return it != iv.locals.end() && *it == var ? static_cast<int>(it - iv.locals.begin()) : -1;
}

// The Hessian's entries, the lower triangle of every pair of variables that share an interval
// (sorted by row, then column), and each interval's hessian_index into them.
void build_hessian_structure(std::vector<IntervalSetup>& intervals, int variables,
                             std::vector<int>& rows, std::vector<int>& columns);

// Row `row` of the problem: a layout row (before small_rows.size()) or an interval's.
ConstraintInfo describe_row(int row, const std::vector<SmallRow>& small_rows,
                            const std::vector<IntervalSetup>& intervals,
                            const std::vector<PhaseSetup>& phases,
                            const std::vector<std::unique_ptr<RowFamily>>& families);

}  // namespace mcpc::planner::detail

namespace mcpc::planner {

// What is fixed for a window's (or a scenario's) shape: the variables and rows it has, their
// structure, the intervals' locals and row locals, the Jacobian's and Hessian's sparsity, the
// order in which the thread pool takes the intervals. Built once, by the first problem of the
// shape, and never changed after: held by std::shared_ptr<const ProblemShape>, shared by every
// problem of the shape (MotionProblem::create with a shape, ProblemCache), kept as it is by
// MotionProblem::rebase, which only replaces data (the scenario, the layout's values and bounds,
// the rows' bounds, targets and coefficients, the margins). Only the structural parts of
// `phases` are read (same_structure: families, records, points, terms' sources and outputs, the
// interval sources' outputs; describe: the rows' names); their bounds are the first window's.
struct ProblemShape {
  int order = 0;      // Taylor order N of the implementation that built it (grid: 3)
  bool grid = false;  // the grid discretisation
  int variables = 0;
  int small_rows = 0;  // the layout's rows, first
  long small_nonzeros = 0;
  int rows = 0;
  int nonzeros = 0;
  int residuals = 0;  // the cost's residuals: the intervals', then the posture terms'
  int posture_residual_begin = 0;
  int most_locals = 0;                           // the largest interval's local variables
  int most_residuals = 0;                        // the largest interval's cost residuals
  std::vector<std::vector<int>> small_row_vars;  // per layout row: its variables
  std::vector<int> posture_vars;                 // per posture term: its variable
  std::vector<detail::PhaseSetup> phases;
  std::vector<detail::IntervalSetup> intervals;
  std::vector<int> schedule;  // the intervals in the order the pool takes them
  std::vector<int> hessian_rows, hessian_columns;
  std::vector<int> posture_hessian_index;  // per posture term: its diagonal Hessian entry
};

}  // namespace mcpc::planner
