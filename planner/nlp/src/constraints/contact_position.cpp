// The contact-position family: per active placement and axis, the contact frame's position
// minus the placement's (a free component of the placement is a variable), |·| ≤ ε.
#include "contact_rows.hpp"
#include "families.hpp"

namespace mcpc::planner::detail {
namespace {

class ContactPositionRows final : public ContactRows {
 public:
  const char* name() const override { return "contact position"; }
  void add_rows(PhaseRows& rows, const RowScopeSite& site) override {
    const double tolerance = rows.scenario().position_tolerance_m;
    for (int e = 0; e < 3; ++e)
      rows.add(contact_spec(rows, site, tolerance, e),
               {{IntervalSource::kinematics, site.frame_output + e, 1.0}});
  }
  bool has_target() const override { return true; }
  double target(const RowSpec& spec, const ProblemLayout& layout, const double* z) const override {
    return layout.placement_pose(spec.placement, z)(spec.component);
  }
  void extra_variables(const RowSpec& spec, const ProblemLayout& layout,
                       std::vector<int>& vars) const override {
    const int var = layout.free_var(spec.placement, spec.component);
    if (var >= 0) vars.push_back(var);
  }
  void add_extra_derivative(const RowSpec& spec, int var, const RowEvaluation& at,
                            double& d) const override {
    if (var == at.layout->free_var(spec.placement, spec.component)) d -= 1.0;
  }
};

}  // namespace

std::unique_ptr<RowFamily> make_contact_position_rows() {
  return std::make_unique<ContactPositionRows>();
}

}  // namespace mcpc::planner::detail
