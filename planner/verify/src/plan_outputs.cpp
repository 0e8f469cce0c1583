#include "mcpc/planner/plan_outputs.hpp"

#include "mcpc/planner/sampler.hpp"

#include <sys/wait.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>
#include <stdexcept>
#include <vector>

namespace mcpc::planner {
namespace {

// Runs `python3 script args…` and waits; false when it could not run or failed. The Debian
// interpreter has python3-matplotlib; a python3 earlier in PATH may not.
bool run_python(const std::string& script, const std::vector<std::string>& args) {
  const std::string python =
      std::filesystem::exists("/usr/bin/python3") ? "/usr/bin/python3" : "python3";
  std::vector<std::string> argv_s = {python, script};
  argv_s.insert(argv_s.end(), args.begin(), args.end());
  std::vector<char*> argv;
  for (std::string& a : argv_s) argv.push_back(a.data());
  argv.push_back(nullptr);
  const pid_t pid = fork();
  if (pid < 0) return false;
  if (pid == 0) {
    execvp(argv[0], argv.data());
    _exit(127);
  }
  int status = 0;
  if (waitpid(pid, &status, 0) < 0) return false;
  return WIFEXITED(status) && WEXITSTATUS(status) == 0;
}

void write_limits(const Scenario& scenario, const std::string& path) {
  nlohmann::json limits;
  const model::Model& model = scenario.robot.model;
  for (int j = 0; j < model.joint_count(); ++j) {
    const model::JointLimits& lim = model.limits[static_cast<std::size_t>(j)];
    limits["joints"][model.bodies[static_cast<std::size_t>(j + 1)].joint_name] = {
        {"effort", std::isfinite(lim.effort_max) ? nlohmann::json(lim.effort_max) : nullptr},
        {"velocity", std::isfinite(lim.velocity_max) ? nlohmann::json(lim.velocity_max) : nullptr}};
  }
  for (const ContactBody& body : scenario.contacts)
    limits["contacts"][body.name] = {{"friction", body.friction}, {"points", body.points.size()}};
  // Safety distance per `dist_` column of plan.csv (the plots' dashed lines).
  for (const CollisionPair& pair : scenario.collision_pairs)
    limits["collisions"]["dist_" + pair.link + "_" + pair.other] = pair.safety_distance_m;
  std::ofstream out(path);
  out << limits.dump(1) << "\n";
  if (!out) throw std::runtime_error(path + ": cannot write");
}

}  // namespace

PlanOutputs write_plan_outputs(Plan plan, const Scenario& scenario, const std::string& dir,
                               const std::string& plot_script) {
  namespace fs = std::filesystem;
  std::error_code error;
  fs::create_directories(dir, error);
  if (error)
    throw std::runtime_error(dir + ": cannot create the directory (" + error.message() + ")");
  PlanOutputs outputs;
  std::ostringstream summary;
  try {
    outputs.report = verify_plan(plan, scenario, 1000.0);
    outputs.verified = outputs.report.passed;
    plan.verification = summarize(outputs.report, scenario);
    write_verification_report(outputs.report, scenario,
                              (fs::path(dir) / "verification.json").string());
    summary << format_report(outputs.report, scenario);
  } catch (const std::exception& e) {
    summary << "verification could not run: " << e.what() << "\n";
  }
  const std::string plan_json = (fs::path(dir) / "plan.json").string();
  write_plan(plan, plan_json);
  summary << "wrote " << plan_json;
  try {
    write_samples_csv((fs::path(dir) / "plan.csv").string(), plan, scenario, 200.0);
    summary << ", plan.csv (200 Hz)";
  } catch (const std::exception& e) {
    summary << "\nplan.csv not written: " << e.what();
  }
  write_limits(scenario, (fs::path(dir) / "limits.json").string());
  if (!plot_script.empty()) {
    if (run_python(plot_script, {dir}))
      summary << ", plan_torques.png, plan_forces.png"
              << (scenario.collision_pairs.empty() ? "" : ", plan_distances.png");
    else
      summary << "\nplots not written (" << plot_script << " failed; python3-matplotlib?)";
  }
  summary << (outputs.verified ? "" : "\nverification FAILED: the plan violates a constraint");
  outputs.summary = summary.str();
  return outputs;
}

}  // namespace mcpc::planner
