// The force-share family: at each phase end, the shares σ of the phase's placements sum to 1
// (the scale the forces do not depend on; motion_problem.hpp).
#include "../problem_layout.hpp"
#include "families.hpp"

namespace mcpc::planner::detail {
namespace {

class ShareSumRows final : public LayoutRowFamily {
 public:
  const char* name() const override { return "force shares"; }
  void add_rows(const ProblemLayout& layout, std::vector<SmallRow>& rows) const override {
    const Scenario& s = layout.scenario();
    for (int k = 0; k < layout.phases(); ++k)
      for (int end = 0; end < 2; ++end) {
        SmallRow row;
        const std::size_t count = s.phases[static_cast<std::size_t>(k)].placements.size();
        for (std::size_t a = 0; a < count; ++a)
          row.vars.push_back(layout.share_var(k, static_cast<int>(a), end != 0));
        row.vars = unique_variables(row.vars);
        row.lower = row.upper = 1.0;
        row.info = {name(), k, -1, end ? "phase end" : "phase start"};
        row.family = this;
        row.phase = k;
        row.end = end != 0;
        rows.push_back(row);
      }
  }
  double value(const SmallRow& row, const ProblemLayout& layout, const double* z) const override {
    const std::size_t count =
        layout.scenario().phases[static_cast<std::size_t>(row.phase)].placements.size();
    double value = 0.0;
    for (std::size_t a = 0; a < count; ++a)
      value += layout.share(row.phase, static_cast<int>(a), row.end, z);
    return value;
  }
  void jacobian(const SmallRow& row, const ProblemLayout&, double* out) const override {
    for (const int v : row.vars) row.add_entry(out, v, 1.0);
  }
};

}  // namespace

const LayoutRowFamily& share_sum_rows() {
  static const ShareSumRows family;
  return family;
}

}  // namespace mcpc::planner::detail
