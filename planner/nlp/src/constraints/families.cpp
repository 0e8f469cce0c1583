// The registration of the constraint families (the layout's rows, then the per-interval ones), and
// the walk that builds a phase's
// rows with them (the rows of one entity together, in the order of RowScope, then of this list
// within a scope). A new family: its file in this folder, its factory in families.hpp, one line
// here (docs/planner.md, "How to add a family").
#include "families.hpp"

#include <stdexcept>

namespace mcpc::planner::detail {

const std::vector<const LayoutRowFamily*>& layout_row_families() {
  static const std::vector<const LayoutRowFamily*> families = {
      &joint_position_rows(), &joint_velocity_rows(), &final_rest_rows(), &share_sum_rows()};
  return families;
}

std::vector<std::unique_ptr<RowFamily>> make_row_families() {
  std::vector<std::unique_ptr<RowFamily>> families;
  families.push_back(make_torque_rows());
  families.push_back(make_normal_force_rows());
  families.push_back(make_friction_rows());
  families.push_back(make_contact_position_rows());
  families.push_back(make_contact_orientation_rows());
  families.push_back(make_swing_clearance_rows());
  families.push_back(make_collision_rows());
  return families;
}

int PhaseRows::add_point_frame(int frame) {
  setup_.frames.push_back({frame, false});
  const int first = setup_.kinematic_outputs;
  setup_.kinematic_outputs += 3;
  return first;
}

int PhaseRows::add_pose_frame(int frame) {
  int first = 0;
  for (const KinematicFrame& f : setup_.frames) {
    if (f.frame == frame && f.orientation) return first;
    first += f.orientation ? 12 : 3;
  }
  setup_.frames.push_back({frame, true});
  setup_.kinematic_outputs += 12;
  return first;
}

int PhaseRows::add_collision(CollisionOutput output) {
  setup_.collisions.push_back(std::move(output));
  return static_cast<int>(setup_.collisions.size()) - 1;
}

int PhaseRows::add_once(RowSpec spec, const std::vector<Term>& terms) {
  const int first = static_cast<int>(setup_.rows.size());
  spec.family = family_;
  spec.m = 0;
  spec.term_begin = static_cast<int>(setup_.terms.size());
  spec.term_count = static_cast<int>(terms.size());
  setup_.terms.insert(setup_.terms.end(), terms.begin(), terms.end());
  if (varying_) setup_.varying_rows.push_back(first);
  setup_.rows.push_back(spec);
  return first;
}

int PhaseRows::add(RowSpec spec, const std::vector<Term>& terms) {
  const int first = static_cast<int>(setup_.rows.size());
  spec.family = family_;
  for (int m = 0; m < rows_per_output_; ++m) {
    RowSpec r = spec;
    r.m = m;
    r.term_begin = static_cast<int>(setup_.terms.size());
    r.term_count = static_cast<int>(terms.size());
    setup_.terms.insert(setup_.terms.end(), terms.begin(), terms.end());
    if (varying_) setup_.varying_rows.push_back(static_cast<int>(setup_.rows.size()));
    setup_.rows.push_back(r);
  }
  return first;
}

PhaseSetup build_phase(const Scenario& s, const ProblemLayout& layout,
                       std::vector<std::unique_ptr<RowFamily>>& families, int k,
                       int rows_per_output) {
  const Phase& phase = s.phases[static_cast<std::size_t>(k)];
  PhaseSetup ph;
  ph.torque_outputs = s.robot.model.joint_count();
  PhaseRows rows(s, layout, k, rows_per_output, ph);
  // The sources' entities: per active placement its contact surface (the dynamics' forces) and
  // its contact frame with orientation (the kinematics' first outputs, 12 each).
  for (const int p : phase.placements) {
    const Placement& placement = s.placements[static_cast<std::size_t>(p)];
    const ContactBody& body = s.contacts[static_cast<std::size_t>(placement.body)];
    ph.surfaces.push_back({body.points, 1000.0});
    ph.frames.push_back({body.frame, true});
    ph.kinematic_outputs += 12;
  }
  auto walk = [&](RowScope scope, const RowScopeSite& site) {
    for (std::size_t f = 0; f < families.size(); ++f) {
      RowFamily& family = *families[f];
      if (family.scope() != scope) continue;
      rows.set_family(static_cast<int>(f), family.varying_coefficients());
      family.add_rows(rows, site);
    }
  };
  for (int j = 0; j < ph.torque_outputs; ++j) {
    RowScopeSite site;
    site.joint = j;
    walk(RowScope::joint, site);
  }
  int force_point = 0;
  for (std::size_t a = 0; a < phase.placements.size(); ++a) {
    const int p = phase.placements[a];
    const ContactBody& body =
        s.contacts[static_cast<std::size_t>(s.placements[static_cast<std::size_t>(p)].body)];
    for (std::size_t q = 0; q < body.points.size(); ++q, ++force_point) {
      RowScopeSite site;
      site.active = static_cast<int>(a);
      site.placement = p;
      site.point = static_cast<int>(q);
      site.force_point = force_point;
      walk(RowScope::contact_point, site);
    }
  }
  for (std::size_t a = 0; a < phase.placements.size(); ++a) {
    RowScopeSite site;
    site.active = static_cast<int>(a);
    site.placement = phase.placements[a];
    site.frame_output = 12 * static_cast<int>(a);
    walk(RowScope::placement, site);
  }
  for (std::size_t b = 0; b < s.contacts.size(); ++b) {
    bool active = false;
    for (const int p : phase.placements)
      active = active || s.placements[static_cast<std::size_t>(p)].body == static_cast<int>(b);
    if (active) continue;
    RowScopeSite site;
    site.body = static_cast<int>(b);
    walk(RowScope::free_body, site);
  }
  walk(RowScope::phase, RowScopeSite{});
  for (const RowSpec& spec : ph.rows)
    ph.regularised_rows += families[static_cast<std::size_t>(spec.family)]->regularised();
  return ph;
}

}  // namespace mcpc::planner::detail
