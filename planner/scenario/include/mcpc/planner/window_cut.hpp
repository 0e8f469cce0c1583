// A scenario cut out of a longer one: the phases of a preview window (docs/windows.md). The cut is
// a Scenario of its own (its `cut` field says where it came from), so the problem, the plan files,
// the sampler and the verifier treat a window like any scenario; the boundary rules
// (Scenario::made_at_start, broken_at_end, placement_before) read the context the cut carries.
#pragma once

#include <vector>

#include <Eigen/Core>

#include "mcpc/planner/scenario.hpp"

namespace mcpc::planner {

// The shortest remainder a window's first phase may be shortened to (s); a window is not started
// in a phase with less left than kWindowMinimumRemainder (window.hpp) either.
inline constexpr double kWindowMinimumDuration = 0.03;

struct CutRequest {
  int first_phase = 0;         // the full scenario's phase the window starts in
  int phase_count = 1;         // phases kept, first_phase included
  double elapsed_s = 0.0;      // time already spent in first_phase (0: at its start)
  double start_time_s = 0.0;   // scenario time at the window's start
  Eigen::VectorXd x, dx, ddx;  // state at the window's start, coordinates (6 base, joints)
  // > 0: the footsteps not yet made (sole placements made after the window's start) get their x
  // and y free within ± this (m) of the scenario's target, their height and orientation kept —
  // the preview controller's room to step where a push moves the capture point
  // (docs/windows.md). A placement free in the scenario keeps its own components and bounds.
  double footstep_region_m = 0.0;
};

// Cuts `full` (a scenario read from its file, not a cut itself): phases first_phase ..
// first_phase + phase_count − 1; the placements active in them and those of the phase before
// (kept, active in no phase, for the swing rows' ground), first/last phases re-indexed. A
// placement already made at the window's start (active before first_phase, or in it when
// elapsed_s > 0) is where it is: every component imposed (κ = 1) at `made_poses[its full index]`
// (the executing plan's solved pose, or a measured one). Phase 0's duration bounds become the
// remainder's: [max(min − elapsed, kWindowMinimumDuration), max − elapsed], its initial value the
// full scenario's initial remainder, clamped. Throws std::invalid_argument naming what is wrong.
Scenario cut_scenario(const Scenario& full, const CutRequest& request,
                      const std::vector<Eigen::Matrix<double, 6, 1>>& made_poses);

// Whether the full scenario's placement `p` is made before a window of `request` starts.
bool made_before_window(const Scenario& full, const CutRequest& request, int placement);

}  // namespace mcpc::planner
