// A window of the preview controller (docs/windows.md): at scenario time t in phase k of an
// executing plan, the rest of phase k (its duration a variable) and the phases of the next N
// transitions, from a state (the executing plan's at t, or a measured one), ending at rest on the
// last phase's placements. The window is a cut of the scenario (window_cut.hpp) that
// MotionProblem::create builds like any scenario; its first control points follow from the state.
#pragma once

#include <string>
#include <vector>

#include "mcpc/planner/motion_problem.hpp"
#include "mcpc/planner/plan.hpp"
#include "mcpc/planner/scenario.hpp"
#include "mcpc/planner/state.hpp"

namespace mcpc::planner {

// A window is not started in a phase with less than this left (s): it starts at the next
// boundary, from the state the executing plan predicts there.
inline constexpr double kWindowMinimumRemainder = 0.06;

struct WindowOptions {
  int transitions = 3;  // phase boundaries after the current phase (≥ 1)
  // > 0: the footsteps the window makes (not yet made at its start) have x and y free within
  // ± this (m) of the scenario's targets (CutRequest::footstep_region_m); 0: as the scenario has
  // them.
  double footstep_region_m = 0.0;
  // A given state's stance contacts must not slide: their velocities are projected onto the
  // active contacts' constraints (the least change of (v, ω, q̇)) when the slide before it is at
  // most this (m/s for the contact frame's origin, rad/s for its rotation), refused beyond.
  double slide_limit = 0.05;
  // Slides up to these are kept as they are (the plans' own contacts move this much within their
  // tolerance ε: a state sampled from a plan is not changed), m/s and rad/s.
  double slide_kept_mps = 5e-3;
  double slide_kept_rad_s = 2e-2;
};

// What the window changed of the given state, for the user.
struct StateCorrection {
  std::string contact;       // the contact body
  double slide_mps = 0.0;    // its frame's speed in the given state
  double slide_rad_s = 0.0;  // and its rotation rate (planar contacts)
  bool projected = false;    // beyond the kept slides: the velocities were projected
};

struct Window {
  Scenario scenario;          // the cut: phases, placements, boundary context, start state
  TrajectoryGuess guess;      // from the executing plan (phase 0 fitted to its remainder)
  double start_time_s = 0.0;  // scenario time of the window's start
  int first_phase = 0;        // the scenario's phase it starts in
  int phase_count = 0;
  bool at_boundary = false;  // moved to the next boundary (less than kWindowMinimumRemainder)
  bool state_given = false;  // started from a given state (else the executing plan's)
  std::vector<StateCorrection> corrections;  // per stance contact of a given state: its slide
  double velocity_correction = 0.0;          // ‖Δ(v, ω, q̇)‖ of the projection (0: none)
};

// The window at scenario time t_s of `executing` (a whole plan of `full`, or a window plan whose
// scenario is its cut), from `state` (nullptr: the executing plan's own state at t_s). The state's
// accelerations are not used: the executing plan's at t_s are (torques stay continuous across the
// switch). Throws std::invalid_argument naming what is wrong (t outside the plan, a joint of the
// state beyond its position or velocity limit, a state that slides a contact beyond the limit,
// naming the contact and the slide).
// An orthonormal basis (its columns) of the span of the rows of `blocks` stacked, each `columns`
// wide: the directions contact rows J u = 0 forbid (the consistency projection removes u's part
// in it). A rank-revealing QR of the stacked rows' transpose, so that a row repeated by another
// block counts once; no blocks, no columns.
Eigen::MatrixXd row_space_basis(const std::vector<Eigen::MatrixXd>& blocks, Eigen::Index columns);

Window make_window(const Scenario& full, const Plan& executing, const Scenario& executing_scenario,
                   double t_s, const State* state, const WindowOptions& options = {});

}  // namespace mcpc::planner
