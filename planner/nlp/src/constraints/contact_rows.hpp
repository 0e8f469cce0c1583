// What the two contact families (position, orientation) share: |error component| ≤ ε of an
// active placement's contact frame against the placement's pose, scaled by ε, and the contact
// regularisation of their values (cost_terms.hpp). Private to planner/nlp.
#pragma once

#include <string>

#include "constraint_family.hpp"

namespace mcpc::planner::detail {

const char* component_name(int e);

class ContactRows : public RowFamily {
 public:
  RowScope scope() const override { return RowScope::placement; }
  bool regularised() const override { return true; }
  bool has_extra_variables() const override { return true; }

 protected:
  static RowSpec contact_spec(const PhaseRows& rows, const RowScopeSite& site, double tolerance,
                              int component) {
    const Scenario& s = rows.scenario();
    const Placement& placement = s.placements[static_cast<std::size_t>(site.placement)];
    RowSpec spec;
    spec.lower = -tolerance;
    spec.upper = tolerance;
    spec.scale = 1.0 / tolerance;
    spec.range = 2.0 * tolerance;
    spec.placement = site.placement;
    spec.component = component;
    spec.what = placement.name + " (" + s.contacts[static_cast<std::size_t>(placement.body)].name +
                ") " + component_name(component);
    return spec;
  }
};

}  // namespace mcpc::planner::detail
