// The NLP's initial guess: a kinematics-only pre-solve giving a quasi-static posture per control
// point that keeps every active contact exactly on its placement.
//
// Why: the contact forces of the Taylor intervals are distributed analytically from the base
// wrench (appendix A), and they diverge when the contact frames slide or tilt (docs/taylor.md). A
// guess that interpolates postures naively lets the feet slide between control points; IPOPT then
// starts far from feasibility, with forces it cannot make sense of. This guess starts it with
// every contact constraint satisfied at every control point, the motion at rest at every phase
// transition, the centre of mass over the support, and the swing feet above the floor.
//
// What: for each phase k and each free control point j = 3..8 (p_0..p_2 of phase 0 are the initial
// posture at rest; those of a later phase follow from continuity), a damped least-squares inverse
// kinematics (Levenberg–Marquardt, analytic frame Jacobians, double model) in the trajectory
// coordinates (base x y z roll pitch yaw, then the joints that are not locked) solves
//   min_Δ  Σ_tasks w ‖e − J Δ‖² + λ ‖Δ‖²   subject to   J_c Δ = e_c   (the contacts, as equalities)
// through the Schur complement of H = Σ w JᵀJ + λI, with the equalities softened by δ ≈ 1e-10 so
// that an unreachable target does not make the system singular. The tasks:
//   - contacts (equalities): every placement active in phase k, and for j = 6..8 those active in
//     phase k+1 too, so a foot lands on its next placement within the phase and p_6 = p_7 = p_8
//     (the motion is at rest at each transition). The κ = 1 components of the target are imposed;
//     free (κ = 0) components are chosen by the first solve that sees the placement, then held.
//     Orientation error: log(R_target R_frameᵀ) when all three angles are imposed, the masked
//     roll-pitch-yaw differences otherwise;
//   - centre of mass, ground projection: towards a target moving linearly over the control points
//     (j = 3, 4, 5, 6 at 1/4, 1/2, 3/4, 1) from the CoM at the phase start to the centroid of the
//     support that carries the transition (the placements active in both k and k+1; in the last
//     phase, its own), kept inside the convex hull of the phase's contact points;
//   - swing bodies (not active in k, active before and after): their pose interpolated between
//     the previous and the next placement, lifted by swing_clearance + 0.03 m at j = 4, 5 (half
//     of it at j = 3, so the spline leaves the floor). A body released for good is held that
//     much above its last placement; one not yet placed, above its first, in the phase before;
//   - posture: the joints towards the initial joints, the base roll and pitch towards theirs
//     (small weights).
// Locked joints stay at their initial values; the others stay within their limits less 0.05 rad
// (an active set: a joint that would leave its range is fixed at the bound and the step
// re-solved). A step is accepted when it decreases the exact penalty Σ w‖e‖² + ν‖e_c‖. When the
// soft tasks keep a placement from converging (an unreachable swing target), the control point is
// solved again from its start with the placements and the posture only. Every solve is checked:
// each imposed placement within 1e-6 m / 1e-6 rad.
#pragma once

#include <vector>

#include <Eigen/Core>

#include "mcpc/planner/scenario.hpp"

namespace mcpc::planner {

struct InitialGuess {
  std::vector<double> durations_s;              // per phase (Phase::duration_initial_s)
  std::vector<Eigen::MatrixXd> control_points;  // per phase: coordinates × 9, shared ones included
  // Per placement: its target with the free (κ = 0) components as the guess chose them.
  std::vector<Eigen::Matrix<double, 6, 1>> placements;
  Eigen::Matrix<double, Eigen::Dynamic, 1> initial_coordinates;  // base + initial joints, t = 0
};

// Base coordinates (x, y, z, roll, pitch, yaw) that put the contact frame of the first planar
// placement of phase 0 exactly on its target with the scenario's initial joints (the initial
// posture at rest). Without a planar placement in phase 0, the first placement's frame position is
// matched with the robot's half-sitting base orientation. Throws std::runtime_error when phase 0
// has no placement.
Eigen::Matrix<double, 6, 1> initial_base_coordinates(const Scenario& scenario);

// The quasi-static guess described above. Throws std::runtime_error naming the phase, the control
// point, the placement and its residual when a placement cannot be reached (e.g. `initial guess:
// phase 2, control point 6, placement lf2: left_foot 0.31 m / 0 rad from its target, out of
// reach`; the worst first, then any others the failure leaves off), or when the initial posture
// does not meet a phase-0 placement within the scenario's tolerances.
InitialGuess quasi_static_guess(const Scenario& scenario);

}  // namespace mcpc::planner
