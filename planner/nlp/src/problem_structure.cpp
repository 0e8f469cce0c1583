#include "problem_structure.hpp"

#include <algorithm>
#include <stdexcept>

namespace mcpc::planner::detail {

void build_hessian_structure(std::vector<IntervalSetup>& intervals, int variables,
                             std::vector<int>& rows, std::vector<int>& columns) {
  const long n = variables;
  std::vector<long> keys;
  for (const IntervalSetup& iv : intervals)
    for (std::size_t a = 0; a < iv.locals.size(); ++a)
      for (std::size_t b = 0; b <= a; ++b) keys.push_back(iv.locals[a] * n + iv.locals[b]);
  std::sort(keys.begin(), keys.end());
  keys.erase(std::unique(keys.begin(), keys.end()), keys.end());
  if (keys.size() > 2'000'000'000UL) throw std::invalid_argument("problem too large");
  for (const long key : keys) {
    rows.push_back(static_cast<int>(key / n));
    columns.push_back(static_cast<int>(key % n));
  }
  for (IntervalSetup& iv : intervals) {
    iv.hessian_index.clear();
    for (std::size_t a = 0; a < iv.locals.size(); ++a)
      for (std::size_t b = 0; b <= a; ++b)
        iv.hessian_index.push_back(static_cast<int>(
            std::lower_bound(keys.begin(), keys.end(), iv.locals[a] * n + iv.locals[b]) -
            keys.begin()));
  }
}

ConstraintInfo describe_row(int row, const std::vector<SmallRow>& small_rows,
                            const std::vector<IntervalSetup>& intervals,
                            const std::vector<PhaseSetup>& phases,
                            const std::vector<std::unique_ptr<RowFamily>>& families) {
  if (row < static_cast<int>(small_rows.size()))
    return small_rows[static_cast<std::size_t>(row)].info;
  const auto it = std::upper_bound(intervals.begin(), intervals.end(), row,
                                   [](int r, const IntervalSetup& iv) { return r < iv.row_begin; });
  const IntervalSetup& iv = *(it - 1);
  const RowSpec& spec =
      phases[static_cast<std::size_t>(iv.phase)].rows[static_cast<std::size_t>(row - iv.row_begin)];
  return {families[static_cast<std::size_t>(spec.family)]->name(), iv.phase, iv.index,
          iv.end_knot ? spec.what + " at the phase end" : spec.what};
}

}  // namespace mcpc::planner::detail
