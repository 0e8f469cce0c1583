#include "mcpc/planner/keys.hpp"

#include <map>
#include <stdexcept>
#include <tuple>

#include "problem_layout.hpp"

namespace mcpc::planner {
namespace {

int scenario_phase(const Scenario& s, int k) {
  return s.cut.active ? s.cut.first_phase + k : k;
}
int scenario_placement(const Scenario& s, int p) {
  return s.cut.active ? s.cut.source_placements[static_cast<std::size_t>(p)] : p;
}

}  // namespace

double first_phase_key_time(const Scenario& scenario) {
  return scenario.cut.active && scenario.cut.elapsed_s > 0.0 ? scenario.cut.start_time_s : 0.0;
}

std::vector<VariableKey> variable_keys(const MotionProblem& problem) {
  const Scenario& s = problem.scenario();
  const detail::ProblemLayout layout(s, problem.options());
  std::vector<VariableKey> keys(static_cast<std::size_t>(layout.variable_count()));
  const double first_start = first_phase_key_time(s);
  const auto set = [&](int var, VariableKey key) {
    if (var >= 0) keys[static_cast<std::size_t>(var)] = key;
  };
  for (int k = 0; k < layout.phases(); ++k) {
    const int phase = scenario_phase(s, k);
    const double start = k == 0 ? first_start : 0.0;
    for (int c = 0; c < layout.coordinates(); ++c)
      for (int j = 0; j < kControlPointsPerPhase; ++j)
        set(layout.point_var(k, c, j), {VariableKey::control_point, phase, c, j, start});
    set(layout.duration_var(k), {VariableKey::duration, phase, -1, -1, start});
    const auto& placements = s.phases[static_cast<std::size_t>(k)].placements;
    for (std::size_t a = 0; a < placements.size(); ++a) {
      const int p = scenario_placement(s, placements[a]);
      set(layout.share_var(k, static_cast<int>(a), false),
          {VariableKey::share_start, phase, p, -1, start});
      set(layout.share_var(k, static_cast<int>(a), true),
          {VariableKey::share_end, phase, p, -1, 0.0});
    }
  }
  for (std::size_t p = 0; p < s.placements.size(); ++p)
    for (int e = 0; e < 6; ++e)
      set(layout.free_var(static_cast<int>(p), e),
          {VariableKey::placement, -1, scenario_placement(s, static_cast<int>(p)), e, 0.0});
  return keys;
}

std::vector<RowKey> row_keys(const MotionProblem& problem) {
  const Scenario& s = problem.scenario();
  std::vector<RowKey> keys;
  keys.reserve(static_cast<std::size_t>(problem.constraint_count()));
  std::map<std::tuple<std::string, int, int, std::string>, int> seen;
  for (int r = 0; r < problem.constraint_count(); ++r) {
    const ConstraintInfo info = problem.describe(r);
    RowKey key;
    key.family = info.family;
    key.phase = info.phase >= 0 ? scenario_phase(s, info.phase) : -1;
    key.interval = info.interval;
    key.what = info.what;
    key.ordinal = seen[{key.family, key.phase, key.interval, key.what}]++;
    keys.push_back(std::move(key));
  }
  return keys;
}

}  // namespace mcpc::planner
