// The joint-velocity family: |q̇| ≤ v_max on the derivative's control points of every phase
// (appendix B, eq. .12–.13), r_j = (w_j / h)(p_{j+1} − p_j) with h = T/6, scaled by v_max.
#include <cmath>

#include "../problem_layout.hpp"
#include "families.hpp"
#include "mcpc/planner/plan.hpp"

namespace mcpc::planner::detail {
namespace {

class JointVelocityRows final : public LayoutRowFamily {
 public:
  const char* name() const override { return "joint velocity"; }
  void add_rows(const ProblemLayout& layout, std::vector<SmallRow>& rows) const override {
    const model::Model& model = layout.scenario().robot.model;
    const std::vector<std::string> names = coordinate_names(model);
    for (int k = 0; k < layout.phases(); ++k)
      for (int c = 6; c < layout.coordinates(); ++c) {
        if (layout.locked(c)) continue;
        const double v = model.limits[static_cast<std::size_t>(c - 6)].velocity_max;
        if (!std::isfinite(v)) continue;
        for (int j = 0; j < kControlPointsPerPhase - 1; ++j) {
          std::vector<int> vars = layout.point_structure(k, c, j);
          const std::vector<int> next = layout.point_structure(k, c, j + 1);
          vars.insert(vars.end(), next.begin(), next.end());
          vars.push_back(layout.duration_var(k));
          SmallRow row;
          row.vars = unique_variables(vars);
          row.lower = -v;
          row.upper = v;
          row.scale = 1.0 / v;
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
    const Eigen::MatrixXd& pts = layout.points(row.phase);
    const double h = layout.duration(row.phase) / kIntervalsPerPhase;
    return velocity_weights()[static_cast<std::size_t>(row.index)] / h *
           (pts(row.coordinate, row.index + 1) - pts(row.coordinate, row.index));
  }
  void jacobian(const SmallRow& row, const ProblemLayout& layout, double* out) const override {
    const double T = layout.duration(row.phase);
    const double h = T / kIntervalsPerPhase;
    const double w = velocity_weights()[static_cast<std::size_t>(row.index)];
    const PointExpression a = layout.point(row.phase, row.coordinate, row.index);
    const PointExpression b = layout.point(row.phase, row.coordinate, row.index + 1);
    for (int t = 0; t < a.count; ++t) row.add_entry(out, a.vars[t], -w / h * a.grads[t]);
    for (int t = 0; t < b.count; ++t) row.add_entry(out, b.vars[t], w / h * b.grads[t]);
    // ∂/∂T of (w/h)(b − a) with h = T/6: −(w/h)(b − a)/T.
    row.add_entry(out, layout.duration_var(row.phase), -w / h * (b.value - a.value) / T);
  }
};

}  // namespace

const LayoutRowFamily& joint_velocity_rows() {
  static const JointVelocityRows family;
  return family;
}

}  // namespace mcpc::planner::detail
