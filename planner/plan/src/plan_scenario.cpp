// read_plan with its scenario: a translation unit of its own, so a program that reads only the
// plan's own structure (read_plan(path)) needs no scenario reader.
#include <stdexcept>
#include <string>

#include "mcpc/planner/plan.hpp"
#include "mcpc/planner/window_cut.hpp"

namespace mcpc::planner {

Plan read_plan(const std::string& path, Scenario& scenario) {
  Plan plan = read_plan(path);
  try {
    scenario = load_scenario_text(plan.scenario_text, plan.scenario_file);
  } catch (const std::exception& e) {
    throw std::runtime_error(path + ": scenario.text: " + e.what());
  }
  if (plan.window.active) scenario = window_scenario(scenario, plan, path);
  check_plan(plan, scenario, path);
  return plan;
}

Scenario window_scenario(const Scenario& full, const Plan& plan, const std::string& where) {
  const PlanWindow& w = plan.window;
  CutRequest request;
  request.first_phase = w.first_phase;
  request.phase_count = w.phase_count;
  request.elapsed_s = w.elapsed_s;
  request.start_time_s = w.start_time_s;
  request.x = w.x;
  request.dx = w.dx;
  request.ddx = w.ddx;
  std::vector<Eigen::Matrix<double, 6, 1>> poses;
  for (const Placement& p : full.placements) poses.push_back(p.target);
  Scenario cut;
  try {
    cut = cut_scenario(full, request, poses);
  } catch (const std::exception& e) {
    throw std::runtime_error(where + ": window: " + e.what());
  }
  if (plan.placements.size() != cut.placements.size())
    throw std::runtime_error(where + ": placements: expected " +
                             std::to_string(cut.placements.size()) + " (the window's), got " +
                             std::to_string(plan.placements.size()));
  for (std::size_t i = 0; i < cut.placements.size(); ++i)
    if (made_before_window(full, request, cut.cut.source_placements[i]))
      cut.placements[i].target = plan.placements[i];
  return cut;
}

}  // namespace mcpc::planner
