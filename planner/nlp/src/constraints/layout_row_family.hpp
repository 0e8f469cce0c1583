// A constraint family of the rows that are not per interval (joint position limits of the
// points continuity computes, joint velocity limits, the final rest, the force-share sums): each
// row a function of a few control points, durations or shares of the layout (problem_layout.hpp),
// its variables listed once when the layout is built. Families are stateless (a row's data is in
// its SmallRow) and registered in families.cpp (docs/planner.md, "How to add a family").
// Private to planner/nlp.
#pragma once

#include <algorithm>
#include <string>
#include <vector>

namespace mcpc::planner::detail {

class ProblemLayout;
struct SmallRow;

class LayoutRowFamily {
 public:
  virtual ~LayoutRowFamily() = default;
  // ConstraintInfo::family of its rows.
  virtual const char* name() const = 0;
  // Appends the family's rows (their variables sorted and unique, their bounds unscaled).
  virtual void add_rows(const ProblemLayout& layout, std::vector<SmallRow>& rows) const = 0;
  // The row's unscaled value at the loaded z.
  virtual double value(const SmallRow& row, const ProblemLayout& layout, const double* z) const = 0;
  // Adds the row's scaled Jacobian entries (in row.vars order) into out, zeroed by the caller.
  virtual void jacobian(const SmallRow& row, const ProblemLayout& layout, double* out) const = 0;
};

// The registered families, in the order of their rows (families.cpp).
const std::vector<const LayoutRowFamily*>& layout_row_families();

// The sorted, unique variables of a row.
inline std::vector<int> unique_variables(std::vector<int> v) {
  std::sort(v.begin(), v.end());
  v.erase(std::unique(v.begin(), v.end()), v.end());
  return v;
}

}  // namespace mcpc::planner::detail
