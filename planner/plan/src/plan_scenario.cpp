// read_plan with its scenario, and the robot digest it checks: a translation unit of its own, so
// a program that reads only the plan's own structure (read_plan(path)) needs no scenario reader.
#include <cstdint>
#include <cstdio>
#include <fstream>
#include <sstream>
#include <stdexcept>
#include <string>

#include "mcpc/planner/plan.hpp"
#include "mcpc/planner/window_cut.hpp"

namespace mcpc::planner {
namespace {

void digest_file(std::uint64_t& hash, const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw std::runtime_error(path + ": cannot read the robot file for its digest");
  std::ostringstream text;
  text << in.rdbuf();
  for (const char c : text.str()) {
    hash ^= static_cast<unsigned char>(c);
    hash *= 1099511628211ULL;  // the FNV-1a 64-bit prime
  }
  hash ^= 0xffU;  // a separator, so moving bytes from one file to the other changes the digest
  hash *= 1099511628211ULL;
}

}  // namespace

std::string robot_digest(const model::Robot& robot) {
  std::uint64_t hash = 14695981039346656037ULL;  // the FNV-1a 64-bit offset basis
  digest_file(hash, robot.config_path);
  if (robot.model.source != robot.config_path) digest_file(hash, robot.model.source);
  char text[17];
  std::snprintf(text, sizeof text, "%016llx", static_cast<unsigned long long>(hash));
  return text;
}

Plan read_plan(const std::string& path, Scenario& scenario) {
  Plan plan = read_plan(path);
  try {
    scenario = load_scenario_text(plan.scenario_text, plan.scenario_file);
  } catch (const std::exception& e) {
    throw std::runtime_error(path + ": scenario.text: " + e.what());
  }
  if (!plan.robot_digest.empty()) {
    const std::string now = robot_digest(scenario.robot);
    if (now != plan.robot_digest) {
      throw std::runtime_error(path + ": robot.digest: the robot's files (" +
                               scenario.robot.config_path + ", " + scenario.robot.model.source +
                               ") changed since this plan was made (digest " + plan.robot_digest +
                               ", now " + now + "): plan it again");
    }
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
  request.footstep_region_m = w.footstep_region_m;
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
