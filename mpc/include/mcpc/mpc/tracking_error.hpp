// A seeded model of what a robot tracking a plan measures: the plan's state at t with joint
// position and velocity errors of the order the mock robot's PD servos leave (docs/run.md: 0.005 to
// 0.013 rad of tracking error), made consistent with the contacts the plan has active at t — the
// stance soles neither move nor slide. It feeds the preview controller's tests and
// `mcpc bench warmstart` (docs/controller.md).
//
// The model. Per free (unlocked) joint, δq ~ N(0, σ_q) truncated to ±max_q, δq̇ ~ N(0, σ_v)
// truncated to ±max_v. The contacts, linearised at the plan's configuration: the first sole of the
// active contacts is the anchor; its 6 rows of the world-aligned frame Jacobian J = [B | Q] (base
// | joints) give the base error δb = −B⁻¹ Q δq (the base derived from the stance foot); every other
// active contact's rows, after eliminating the base, C = Q_i − B_i B⁻¹ Q, must see no motion:
// δq is projected onto {C δq = 0} (least change; the locked joints stay exact); the residual
// displacement of a contact is second order in δq (≈ 0.1 mm for 0.013 rad). The velocities
// (the plan's plus δq̇) are treated the same way with the Jacobian at the perturbed
// configuration, so the stance soles do not slide at all (their velocity is 0, where the plan's
// own move within ε at about 1 mm/s).
#pragma once

#include <random>

#include "mcpc/planner/sampler.hpp"
#include "mcpc/planner/scenario.hpp"
#include "mcpc/planner/state.hpp"

namespace mcpc::mpc {

struct TrackingErrorModel {
  double joint_sigma_rad = 0.005;      // σ_q
  double joint_max_rad = 0.013;        // truncation of δq
  double velocity_sigma_rad_s = 0.03;  // σ_v
  double velocity_max_rad_s = 0.08;    // truncation of δq̇
};

// The state of `sample` (of a plan of `scenario`, phase sample.phase) perturbed by the model.
// Joint positions stay 1e-6 rad inside their limits and velocities within theirs (clamped after
// the projection). Throws std::invalid_argument when the active contacts have no sole to anchor
// the base (a state on point contacts only) or the anchor's base block is singular.
planner::State perturbed_state(const planner::Scenario& scenario, const planner::PlanSample& sample,
                               const TrackingErrorModel& model, std::mt19937_64& rng);

}  // namespace mcpc::mpc
