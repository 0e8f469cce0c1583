// The independent dense verifier (`mcpc verify`): every constraint of the planner evaluated with
// the plain double model (PlanSampler) at every sample of a fine grid, never through the
// optimiser's Taylor or NLP code (this target does not link it).
//
// Families and their signed margins (≥ 0: satisfied), at every sample t = k / rate and at the end:
//   joint_position       min(q − q_min, q_max − q)               per joint (locked ones too), rad
//   joint_velocity       v_max − |q̇|                             per joint, rad/s
//   torque               τ_max − |τ|                             per joint, N·m
//   normal_force         f_n − f_n,min and f_n,max − f_n         per point of an active contact, N
//   friction             μ f_n − √(f_tx² + f_ty²)                the true cone, same points, N
//                        (f in the point's frame: tangent x, tangent y, normal = its +z)
//   contact_position     ε_p − |p_frame − p_target|_k            per active contact, k = x, y, z, m
//   contact_orientation  ε_R − |e_k|, e = ½ (E₃₂ − E₂₃, E₁₃ − E₃₁, E₂₁ − E₁₂), E = R_targetᵀ
//   R_frame
//                                                                per active contact, rad
//   swing_clearance      z − ground(x, y) − c                    per point of a contact body not
//                        active in the phase; c = swing_clearance_m, but 0 in the phase's first
//                        interval (1/6 of it) when the body was in contact in the phase before
//                        (it leaves) and in its last one when it is in contact in the phase after
//                        (it lands), as the NLP relaxes them, m
//   placement_target     −|pose_k − target_k|                    per imposed (κ = 1) component of
//                        every placement: the plan's pose must be the scenario's target, m or rad
//   self_collision       d − d_safe                              per self-collision pair of the
//   environment_collision                                        scenario (`collisions:`); d the
//                        FCL signed distance of the two links' primitives (the smallest over
//                        their members, negative when they overlap), d_safe the pair's safety
//                        distance, 0 in the last interval before a phase where a robot–environment
//                        pair touches and in the first one after; not checked while it touches, m
//   start_state          δ − |x⁽ᵈ⁾(0) − wanted|                  per coordinate and derivative d:
//                        a window's plan (Plan::window) starts at its own state (positions,
//                        velocities, accelerations), a whole plan at rest (d = 1, 2: zero);
//                        δ = 1e-6 · max(1, |wanted|), units of the coordinate per s^d
//   swing_height         top + h − z                             per point of a contact body not
//                        active in the phase: top the higher of ground(surface left) and
//                        ground(surface landed on), at the plan's poses of those placements (in
//                        phase 0 also the point's height at t = 0), h the scenario's
//                        max_swing_height; after phase 0, not checked where the body neither
//                        leaves nor lands on a surface around the phase, m
// The frame is the contact body's (ContactBody::frame), the target the plan's solved pose of the
// placement (Plan::placements). ground(x, y) is the highest of the horizontal planes (the floor; z
// = 0 when the scenario has none) and of the tops of the boxes whose footprint holds (x, y) and
// whose bottom lies below the point (a platform under the foot, not a table over it).
// A margin is a violation when it is below −1e-9 · max(1, |bound|) (the bound: the limit, ε, μ f_n
// or the target); a negative margin within that tolerance is round-off and counts as 0. The joint
// families keep the scenario's locked joints apart from the moving ones. A singular contact
// distribution at a sample fails the plan as well.
#pragma once

#include <limits>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "mcpc/planner/plan.hpp"
#include "mcpc/planner/scenario.hpp"

namespace mcpc::planner {

enum class ConstraintFamily {
  joint_position,
  joint_velocity,
  torque,
  normal_force,
  friction,
  contact_position,
  contact_orientation,
  swing_clearance,
  placement_target,
  self_collision,
  environment_collision,
  start_state,
  swing_height,
};
inline constexpr int kConstraintFamilies = 13;

const char* family_name(ConstraintFamily family);
const char* family_unit(ConstraintFamily family);

// Where a margin occurs. Indices, not names, so the sample loop allocates nothing.
struct MarginLocation {
  double t_s = 0.0;
  int phase = -1;
  int joint = -1;       // model joint index
  int contact = -1;     // Scenario::contacts index
  int point = -1;       // index in that contact's points
  int placement = -1;   // Scenario::placements index
  int component = -1;   // family-specific: x, y, z (0..2), min/max (0, 1), pose component (0..5)
  int coordinate = -1;  // start_state: the trajectory coordinate (6 base, then the joints)
  int pair = -1;        // Scenario::collision_pairs index
};

struct FamilyReport {
  ConstraintFamily family = ConstraintFamily::joint_position;
  double worst_margin = std::numeric_limits<double>::infinity();  // +inf: nothing to check
  MarginLocation where;
  long checks = 0;      // (sample, item) pairs evaluated
  long violations = 0;  // of them, beyond the tolerance (locked joints' included)
  // Joint families: the scenario's locked joints apart (their position limits are their initial
  // value, so their position margin is 0 by construction; worst_margin and where above are the
  // moving joints'). locked_checks == 0: no locked joint was checked.
  double locked_worst_margin = std::numeric_limits<double>::infinity();
  MarginLocation locked_where;
  long locked_checks = 0;
  bool violated() const { return violations > 0; }
};

struct VerificationReport {
  double rate_hz = 0.0;
  long samples = 0;
  std::vector<FamilyReport> families;  // ConstraintFamily order, all of them
  long singular_samples = 0;           // samples whose contact distribution was singular
  double first_singular_t_s = 0.0;
  bool passed = false;

  const FamilyReport& family(ConstraintFamily f) const {
    return families[static_cast<std::size_t>(f)];
  }
};

// Checks every family at every sample_times(plan.duration(), rate_hz). Throws
// std::invalid_argument on a bad rate, std::runtime_error when the plan does not fit the scenario.
VerificationReport verify_plan(const Plan& plan, const Scenario& scenario, double rate_hz = 1000.0);

// "t=0.512 s, phase 1, joint RLEG_JOINT3" and the like.
std::string describe(const MarginLocation& where, ConstraintFamily family,
                     const Scenario& scenario);
// The table `mcpc verify` prints: per family the worst margin with its unit, where, violations;
// then PASS or FAIL.
std::string format_report(const VerificationReport& report, const Scenario& scenario);
// The report as JSON (docs/plans.md): {"passed", "rate_hz", "samples", "singular_samples",
// "families": [{"name", "unit", "worst_margin" (null: nothing checked), "violations", "checks",
// "where": {"text", "t_s", "phase", "joint", "contact", "point", "placement", "component"}}]}.
nlohmann::json report_json(const VerificationReport& report, const Scenario& scenario);
// plan.json's `verification` object.
VerificationSummary summarize(const VerificationReport& report, const Scenario& scenario);
// Writes report_json to `path` (e.g. DIR/verification.json); throws std::runtime_error naming it.
void write_verification_report(const VerificationReport& report, const Scenario& scenario,
                               const std::string& path);

}  // namespace mcpc::planner
