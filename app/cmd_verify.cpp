// `mcpc verify PLAN.json [--rate HZ] [--json]`: the independent dense check of every constraint of
// a plan (planner/verify, the plain double model at every sample).
#include <CLI/CLI.hpp>
#include <algorithm>
#include <iostream>
#include <string>
#include <vector>

#include "command.hpp"
#include "mcpc/planner/plan.hpp"
#include "mcpc/planner/verify.hpp"

namespace mcpc::app {
namespace {

constexpr const char* usage_text =
    "usage: mcpc verify PLAN.json [--rate HZ] [--json]\n"
    "\n"
    "Evaluates every constraint of a plan with the plain double model (no Taylor arithmetic, no\n"
    "code of the optimiser) at every 1/HZ s (default 1000 Hz) and at the end: joint positions,\n"
    "velocities, torques, normal-force bounds, the friction cone, contact placement position and\n"
    "orientation errors, swing clearance, imposed placement components. Prints per family the\n"
    "worst margin (>= 0: satisfied) and where it occurs (time, phase, joint or contact);\n"
    "--json prints the report as JSON instead (docs/plans.md).\n"
    "Exit status 0 when every constraint holds, 1 on any violation, 2 on a bad plan or option.\n";

struct VerifyOptions {
  std::string plan;
  double rate_hz = 1000.0;
  bool json = false;
};

void add_options(CLI::App& app, VerifyOptions& options) {
  app.add_option("plan", options.plan, "plan.json written by mcpc plan")->required();
  app.add_option("--rate", options.rate_hz, "samples per second (Hz)")->check(CLI::PositiveNumber);
  app.add_flag("--json", options.json, "print the report as JSON");
}

int run_verify(int argc, char** argv) {
  CLI::App app{"mcpc verify", "mcpc verify"};
  VerifyOptions options;
  add_options(app, options);
  std::vector<std::string> args(argv, argv + argc);
  std::reverse(args.begin(), args.end());
  try {
    app.parse(args);
  } catch (const CLI::ParseError& e) {
    std::cerr << "mcpc verify: " << e.what() << "\n" << usage_text;
    return 2;
  }
  planner::Scenario scenario;
  planner::VerificationReport report;
  try {
    const planner::Plan plan = planner::read_plan(options.plan, scenario);
    report = planner::verify_plan(plan, scenario, options.rate_hz);
  } catch (const std::exception& e) {
    std::cerr << "mcpc verify: " << e.what() << "\n";
    return 2;
  }
  if (options.json)
    std::cout << planner::report_json(report, scenario).dump(2) << "\n";
  else
    std::cout << planner::format_report(report, scenario);
  return report.passed ? 0 : 1;
}

}  // namespace

MCPC_REGISTER_COMMAND(verify, "verify", "check every constraint of a plan densely (1 kHz)",
                      usage_text, run_verify);

}  // namespace mcpc::app
