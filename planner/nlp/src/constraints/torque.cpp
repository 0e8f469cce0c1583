// The torque family: per joint with a finite effort limit, |τ_j| ≤ τ_max on every control point
// of the joint's torque polynomial (taylor) or at each knot (grid), scaled by τ_max.
#include <cmath>

#include "constraint_family.hpp"
#include "families.hpp"

namespace mcpc::planner::detail {
namespace {

class TorqueRows final : public RowFamily {
 public:
  const char* name() const override { return "torque"; }
  RowScope scope() const override { return RowScope::joint; }
  void add_rows(PhaseRows& rows, const RowScopeSite& site) override {
    const model::Model& model = rows.scenario().robot.model;
    const int j = site.joint;
    const double limit = model.limits[static_cast<std::size_t>(j)].effort_max;
    if (!std::isfinite(limit)) return;
    RowSpec spec;
    spec.lower = -limit;
    spec.upper = limit;
    spec.scale = 1.0 / limit;
    spec.range = 2.0 * limit;
    spec.what = model.bodies[static_cast<std::size_t>(j + 1)].joint_name;
    rows.add(spec, {{IntervalSource::dynamics, rows.torque_output(j), 1.0}});
  }
};

}  // namespace

std::unique_ptr<RowFamily> make_torque_rows() {
  return std::make_unique<TorqueRows>();
}

}  // namespace mcpc::planner::detail
