// The final-rest family: the motion ends at rest, p_7 = p_6 and p_8 = p_6 of the last phase for
// every free coordinate (a window ends so as well: docs/windows.md's terminal condition).
#include "../problem_layout.hpp"
#include "families.hpp"
#include "mcpc/planner/plan.hpp"

namespace mcpc::planner::detail {
namespace {

class FinalRestRows final : public LayoutRowFamily {
 public:
  const char* name() const override { return "final rest"; }
  void add_rows(const ProblemLayout& layout, std::vector<SmallRow>& rows) const override {
    const std::vector<std::string> names = coordinate_names(layout.scenario().robot.model);
    const int last = layout.phases() - 1;
    for (int c = 0; c < layout.coordinates(); ++c) {
      if (layout.locked(c)) continue;
      for (int j = 7; j <= 8; ++j) {
        SmallRow row;
        row.vars = unique_variables({layout.point_var(last, c, 6), layout.point_var(last, c, j)});
        row.info = {name(), last, -1, names[static_cast<std::size_t>(c)]};
        row.family = this;
        row.phase = last;
        row.coordinate = c;
        row.index = j;
        rows.push_back(row);
      }
    }
  }
  double value(const SmallRow& row, const ProblemLayout& layout, const double*) const override {
    const Eigen::MatrixXd& pts = layout.points(row.phase);
    return pts(row.coordinate, row.index) - pts(row.coordinate, 6);
  }
  void jacobian(const SmallRow& row, const ProblemLayout& layout, double* out) const override {
    row.add_entry(out, layout.point_var(row.phase, row.coordinate, row.index), 1.0);
    row.add_entry(out, layout.point_var(row.phase, row.coordinate, 6), -1.0);
  }
};

}  // namespace

const LayoutRowFamily& final_rest_rows() {
  static const FinalRestRows family;
  return family;
}

}  // namespace mcpc::planner::detail
