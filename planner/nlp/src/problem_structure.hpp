// What is fixed for a problem's shape and does not depend on the Taylor order: an interval's
// locals and row structure, the Hessian's sparsity over the intervals, a row's description.
// Built once when the problem is; compiled once for every order. Private to planner/nlp.
#pragma once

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
