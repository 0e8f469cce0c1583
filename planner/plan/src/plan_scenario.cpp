// read_plan with its scenario: a translation unit of its own, so a program that reads only the
// plan's own structure (read_plan(path)) needs no scenario reader.
#include <stdexcept>
#include <string>

#include "mcpc/planner/plan.hpp"

namespace mcpc::planner {

Plan read_plan(const std::string& path, Scenario& scenario) {
  Plan plan = read_plan(path);
  try {
    scenario = load_scenario_text(plan.scenario_text, plan.scenario_file);
  } catch (const std::exception& e) {
    throw std::runtime_error(path + ": scenario.text: " + e.what());
  }
  check_plan(plan, scenario, path);
  return plan;
}

}  // namespace mcpc::planner
