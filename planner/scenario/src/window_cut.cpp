#include "mcpc/planner/window_cut.hpp"

#include <algorithm>
#include <stdexcept>
#include <string>

namespace mcpc::planner {
namespace {

// A footstep: a sole (planar contact body) whose name says it is a foot, placed with every
// component imposed (a scenario that frees some of its components chose them itself).
bool is_footstep(const Scenario& full, const Placement& placement) {
  const ContactBody& body = full.contacts[static_cast<std::size_t>(placement.body)];
  return body.planar && body.name.find("foot") != std::string::npos &&
         std::all_of(placement.kappa.begin(), placement.kappa.end(), [](bool k) { return k; });
}

}  // namespace

bool made_before_window(const Scenario& full, const CutRequest& request, int placement) {
  const Placement& p = full.placements[static_cast<std::size_t>(placement)];
  return p.first_phase < request.first_phase ||
         (request.elapsed_s > 0.0 && p.first_phase == request.first_phase);
}

Scenario cut_scenario(const Scenario& full, const CutRequest& request,
                      const std::vector<Eigen::Matrix<double, 6, 1>>& made_poses) {
  if (full.cut.active) throw std::invalid_argument("cut_scenario: the scenario is a cut already");
  const int P = static_cast<int>(full.phases.size());
  const int first = request.first_phase, count = request.phase_count;
  if (first < 0 || count < 1 || first + count > P)
    throw std::invalid_argument("window: phases " + std::to_string(first) + ".." +
                                std::to_string(first + count - 1) + " are not in scenario '" +
                                full.name + "' (" + std::to_string(P) + " phases)");
  if (made_poses.size() != full.placements.size())
    throw std::invalid_argument("window: one pose per placement of scenario '" + full.name +
                                "' expected, got " + std::to_string(made_poses.size()));
  const int n = full.coordinate_count();
  if (request.x.size() != n || request.dx.size() != n || request.ddx.size() != n)
    throw std::invalid_argument("window: the start state needs " + std::to_string(n) +
                                " coordinates and their derivatives");
  const Phase& phase0 = full.phases[static_cast<std::size_t>(first)];
  if (!(request.elapsed_s >= 0.0) || request.elapsed_s >= phase0.duration_max_s)
    throw std::invalid_argument("window: elapsed time " + std::to_string(request.elapsed_s) +
                                " s is outside phase " + std::to_string(first));

  Scenario cut = full;
  cut.phases.assign(full.phases.begin() + first, full.phases.begin() + first + count);
  cut.placements.clear();
  std::vector<int> index(full.placements.size(), -1);
  for (std::size_t p = 0; p < full.placements.size(); ++p) {
    const Placement& source = full.placements[p];
    const bool kept = source.first_phase < first + count && source.last_phase >= first;
    const bool before =
        first > 0 && source.first_phase <= first - 1 && first - 1 <= source.last_phase;
    if (!kept && !before) continue;
    Placement placement = source;
    if (kept) {
      placement.first_phase = std::max(0, source.first_phase - first);
      placement.last_phase = std::min(count - 1, source.last_phase - first);
    } else {
      placement.first_phase = placement.last_phase = -1;  // active in no phase of the cut
    }
    if (made_before_window(full, request, static_cast<int>(p))) {
      placement.target = made_poses[p];
      placement.kappa.fill(true);
    } else if (kept && request.footstep_region_m > 0.0 && is_footstep(full, source)) {
      for (const int c : {PlacementComponent::px, PlacementComponent::py}) {
        placement.kappa[static_cast<std::size_t>(c)] = false;
        placement.free_lower(c) = source.target(c) - request.footstep_region_m;
        placement.free_upper(c) = source.target(c) + request.footstep_region_m;
      }
    }
    index[p] = static_cast<int>(cut.placements.size());
    cut.cut.source_placements.push_back(static_cast<int>(p));
    if (before) cut.cut.before.push_back(index[p]);
    cut.placements.push_back(placement);
  }
  for (Phase& phase : cut.phases)
    for (int& p : phase.placements) p = index[static_cast<std::size_t>(p)];
  Phase& first_phase = cut.phases.front();
  first_phase.duration_min_s =
      std::max(phase0.duration_min_s - request.elapsed_s, kWindowMinimumDuration);
  first_phase.duration_max_s = phase0.duration_max_s - request.elapsed_s;
  first_phase.duration_initial_s =
      std::clamp(phase0.duration_initial_s - request.elapsed_s, first_phase.duration_min_s,
                 first_phase.duration_max_s);
  cut.cut.active = true;
  cut.cut.first_phase = first;
  cut.cut.phase_count = count;
  cut.cut.start_time_s = request.start_time_s;
  cut.cut.elapsed_s = request.elapsed_s;
  cut.cut.x = request.x;
  cut.cut.dx = request.dx;
  cut.cut.ddx = request.ddx;
  cut.cut.footstep_region_m = request.footstep_region_m;
  return cut;
}

}  // namespace mcpc::planner
