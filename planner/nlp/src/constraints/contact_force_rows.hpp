// What the two force families (normal force, friction) share: a contact point's force rows, and
// the rule for their margins at a phase end where the contact is made or broken. There the
// contact's force share is fixed at zero (problem_layout.cpp's variable bounds), so the force is
// zero on the true model and its control point carries only the truncation error: the margin
// widens the row instead of tightening it (docs/planner.md). Private to planner/nlp.
#pragma once

#include <string>
#include <vector>

#include "constraint_family.hpp"

namespace mcpc::planner::detail {

class ContactForceRows : public RowFamily {
 public:
  RowScope scope() const override { return RowScope::contact_point; }
  bool margin_widens(const RowSpec& spec, const RowSite& site) const override {
    const Record& r = records_[static_cast<std::size_t>(spec.record)];
    return (r.made && site.phase_start) || (r.broken && site.phase_end);
  }

 protected:
  // The row spec of a contact point's force rows (normal-force bounds, scaled by m·g), its
  // record of the boundary rule filled in.
  RowSpec point_spec(const PhaseRows& rows, const RowScopeSite& site) {
    const Scenario& s = rows.scenario();
    const Placement& placement = s.placements[static_cast<std::size_t>(site.placement)];
    const ContactBody& body = s.contacts[static_cast<std::size_t>(placement.body)];
    RowSpec spec;
    spec.lower = body.min_normal_force_N;
    spec.upper = std::isfinite(body.max_normal_force_N) ? body.max_normal_force_N : 2e19;
    spec.scale = 1.0 / rows.weight_N();
    spec.range = rows.weight_N();
    spec.placement = site.placement;
    spec.what = body.name + " point " + std::to_string(site.point);
    spec.record = static_cast<int>(records_.size());
    records_.push_back({s.made_at_start(site.placement, rows.phase()),
                        s.broken_at_end(site.placement, rows.phase())});
    return spec;
  }

 private:
  struct Record {
    bool made = false;    // the contact is made at the phase's start
    bool broken = false;  // and broken at its end
  };
  std::vector<Record> records_;
};

}  // namespace mcpc::planner::detail
