// The friction family: per contact point of an active placement, the pyramid inscribed in the
// friction cone, μ/√2 f_z ± f_x ≥ 0 and μ/√2 f_z ± f_y ≥ 0 (four rows), scaled by m·g.
#include <cmath>

#include "contact_force_rows.hpp"
#include "families.hpp"

namespace mcpc::planner::detail {
namespace {

class FrictionRows final : public ContactForceRows {
 public:
  const char* name() const override { return "friction"; }
  void add_rows(PhaseRows& rows, const RowScopeSite& site) override {
    const Scenario& s = rows.scenario();
    const double mu =
        s.placements[static_cast<std::size_t>(site.placement)].friction / std::sqrt(2.0);
    RowSpec spec = point_spec(rows, site);
    spec.lower = 0.0;
    spec.upper = 2e19;
    const int fx = rows.force_output(site.force_point, 0);
    const int fy = rows.force_output(site.force_point, 1);
    const int fz = rows.force_output(site.force_point, 2);
    constexpr IntervalSource dyn = IntervalSource::dynamics;
    rows.add(spec, {{dyn, fz, mu}, {dyn, fx, -1.0}});
    rows.add(spec, {{dyn, fz, mu}, {dyn, fx, 1.0}});
    rows.add(spec, {{dyn, fz, mu}, {dyn, fy, -1.0}});
    rows.add(spec, {{dyn, fz, mu}, {dyn, fy, 1.0}});
  }
};

}  // namespace

std::unique_ptr<RowFamily> make_friction_rows() {
  return std::make_unique<FrictionRows>();
}

}  // namespace mcpc::planner::detail
