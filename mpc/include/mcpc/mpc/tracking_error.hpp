// A seeded model of what a robot tracking a plan measures: the plan's state at t with joint
// position and velocity errors of the size the mock robot's PD servos leave, made consistent with
// the contacts the plan has active at t — the stance soles neither move nor slide. It feeds the
// preview controller's tests and `mcpc bench warmstart` (docs/controller.md, "The tracking-error
// model", with the measurement the defaults come from: tests/mpc/tracking_errors.py over the
// open-loop runs of the weight shift, the walk and the kick on the mock).
//
// The model. Per free (unlocked) joint, of the group its name starts with, δq ~ N(0, σ_q)
// truncated to ±max_q, δq̇ ~ N(0, σ_v) truncated to ±max_v. The contacts, linearised at the plan's
// configuration: the first sole of the active contacts is the anchor; its 6 rows of the
// world-aligned frame Jacobian J = [B | Q] (base | joints) give the base error δb = −B⁻¹ Q δq (the
// base derived from the stance foot); every other active contact's rows, after eliminating the
// base, C = Q_i − B_i B⁻¹ Q, must see no motion: δq is projected onto {C δq = 0} (least change;
// the locked joints stay exact); the residual displacement of a contact is second order in δq.
// The velocities (the plan's plus δq̇) are treated the same way with the Jacobian at the perturbed
// configuration, so the stance soles do not slide at all (their velocity is 0, where the plan's
// own move within ε at about 1 mm/s).
#pragma once

#include <random>
#include <string>
#include <vector>

#include "mcpc/planner/sampler.hpp"
#include "mcpc/planner/scenario.hpp"
#include "mcpc/planner/state.hpp"

namespace mcpc::mpc {

// The errors of the joints whose names start with `prefix` ("" matches every joint).
struct JointGroupError {
  std::string prefix;
  double joint_sigma_rad = 0.0;       // σ_q
  double joint_max_rad = 0.0;         // truncation of δq
  double velocity_sigma_rad_s = 0.0;  // σ_v
  double velocity_max_rad_s = 0.0;    // truncation of δq̇
};

// The mock robot's measured servo errors per joint group (docs/controller.md): σ the largest RMS
// of the three open-loop runs, the truncation their largest error.
std::vector<JointGroupError> mock_servo_errors();

struct TrackingErrorModel {
  // A joint takes the first group whose prefix its name starts with; a joint of no group has no
  // error.
  std::vector<JointGroupError> groups = mock_servo_errors();
  // Every joint's σ and truncation scaled by it (1: the measured errors).
  double scale = 1.0;
};

// The state of `sample` (of a plan of `scenario`, phase sample.phase) perturbed by the model.
// Joint positions stay 1e-6 rad inside their limits and velocities within theirs (clamped after
// the projection). Throws std::invalid_argument when the active contacts have no sole to anchor
// the base (a state on point contacts only), the anchor's base block is singular, or a group's
// σ or truncation is negative or not finite (naming the group).
planner::State perturbed_state(const planner::Scenario& scenario, const planner::PlanSample& sample,
                               const TrackingErrorModel& model, std::mt19937_64& rng);

// The fastest stance contact of `phase` in `state`: its frame origin's speed (m/s) and, for a
// sole, its rotation rate (rad/s), from the world-aligned frame Jacobians.
struct ContactSlide {
  double mps = 0.0, rad_s = 0.0;
};
ContactSlide stance_slide(const planner::Scenario& scenario, int phase,
                          const planner::State& state);

// The state's velocities made consistent with the active contacts of `phase` (of `scenario`) at
// its configuration: the joints' projected onto the non-anchor contacts' constraint {C q̇ = 0}
// (least change), the base's from the anchor sole, so that no stance contact moves; the joints
// then clamped to their velocity limits (the locked ones left). Throws std::invalid_argument as
// perturbed_state does (no sole to anchor the base, a singular anchor).
void project_onto_contacts(const planner::Scenario& scenario, int phase, planner::State& state);

}  // namespace mcpc::mpc
