// The normal-force family: per contact point of an active placement, f_min ≤ f_z ≤ f_max (the
// contact body's bounds; f_z ≥ 0 keeps the contact unilateral), scaled by m·g.
#include <cmath>

#include "contact_force_rows.hpp"
#include "families.hpp"

namespace mcpc::planner::detail {
namespace {

class NormalForceRows final : public ContactForceRows {
 public:
  const char* name() const override { return "normal force"; }
  void add_rows(PhaseRows& rows, const RowScopeSite& site) override {
    const RowSpec spec = point_spec(rows, site);
    rows.add(spec, {{IntervalSource::dynamics, rows.force_output(site.force_point, 2), 1.0}});
  }
};

}  // namespace

std::unique_ptr<RowFamily> make_normal_force_rows() {
  return std::make_unique<NormalForceRows>();
}

}  // namespace mcpc::planner::detail
