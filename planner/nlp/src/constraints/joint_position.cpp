// The joint-position family of the layout's rows: the position limits of the control points
// continuity computes (p_0..p_2 of a phase after the first; the free points have bounds), and of
// a window's p_1, p_2 in phase 0 (the start map; p_0 is the state, which make_window checks).
#include <cmath>

#include "../problem_layout.hpp"
#include "families.hpp"
#include "mcpc/planner/plan.hpp"

namespace mcpc::planner::detail {
namespace {

constexpr double kInfinity = 2e19;  // IPOPT's default "no bound"

class JointPositionRows final : public LayoutRowFamily {
 public:
  const char* name() const override { return "joint position"; }
  void add_rows(const ProblemLayout& layout, std::vector<SmallRow>& rows) const override {
    const model::Model& model = layout.scenario().robot.model;
    const std::vector<std::string> names = coordinate_names(model);
    for (int k = layout.has_start_map() ? 0 : 1; k < layout.phases(); ++k)
      for (int c = 6; c < layout.coordinates(); ++c) {
        if (layout.locked(c)) continue;
        const model::JointLimits& lim = model.limits[static_cast<std::size_t>(c - 6)];
        if (!std::isfinite(lim.position_min) && !std::isfinite(lim.position_max)) continue;
        for (int j = k == 0 ? 1 : 0; j < kSharedControlPoints; ++j) {
          SmallRow row;
          row.vars = unique_variables(layout.point_structure(k, c, j));
          row.lower = std::isfinite(lim.position_min) ? lim.position_min : -kInfinity;
          row.upper = std::isfinite(lim.position_max) ? lim.position_max : kInfinity;
          row.info = {name(), k, -1, names[static_cast<std::size_t>(c)]};
          row.family = this;
          row.phase = k;
          row.coordinate = c;
          row.index = j;
          rows.push_back(row);
        }
      }
  }
  double value(const SmallRow& row, const ProblemLayout& layout, const double*) const override {
    return layout.points(row.phase)(row.coordinate, row.index);
  }
  void jacobian(const SmallRow& row, const ProblemLayout& layout, double* out) const override {
    const PointExpression e = layout.point(row.phase, row.coordinate, row.index);
    for (int t = 0; t < e.count; ++t) row.add_entry(out, e.vars[t], e.grads[t]);
  }
};

}  // namespace

const LayoutRowFamily& joint_position_rows() {
  static const JointPositionRows family;
  return family;
}

}  // namespace mcpc::planner::detail
