// `mcpc verify PLAN.json [--rate HZ] [--json]`: the independent dense check of every constraint of
// a plan (planner/verify, the plain double model at every sample).
#include <CLI/CLI.hpp>

#include <exception>
#include <iostream>
#include <memory>
#include <string>

#include "cli_parse.hpp"
#include "command.hpp"
#include "mcpc/planner/plan.hpp"
#include "mcpc/planner/verify.hpp"

namespace mcpc::app {
namespace {

struct VerifyOptions {
  std::string plan;
  double rate_hz = 1000.0;
  bool json = false;
};

int verify(const VerifyOptions& options) {
  planner::Scenario scenario;
  planner::VerificationReport report;
  try {
    const planner::Plan plan = planner::read_plan(options.plan, scenario);
    report = planner::verify_plan(plan, scenario, options.rate_hz);
  } catch (const std::exception& e) {
    std::cerr << "mcpc verify: " << e.what() << "\n";
    return 2;  // a bad plan, like a bad option
  }
  if (options.json)
    std::cout << planner::report_json(report, scenario).dump(2) << "\n";
  else
    std::cout << planner::format_report(report, scenario);
  return report.passed ? 0 : 1;
}

Action setup_verify(CLI::App& cli) {
  auto o = std::make_shared<VerifyOptions>();
  cli.description(
      "Evaluates every constraint of a plan with the plain double model (no Taylor arithmetic, no\n"
      "code of the optimiser) at every 1/HZ s and at the end: joint positions, velocities,\n"
      "torques, normal-force bounds, the friction cone, contact placement position and\n"
      "orientation errors, swing clearance, imposed placement components. Prints per family the\n"
      "worst margin (>= 0: satisfied) and where it occurs (time, phase, joint or contact);\n"
      "--json prints the report as JSON instead (docs/plans.md).\n"
      "Exit status 0 when every constraint holds, 1 on any violation, 2 on a bad plan or option.");
  cli.add_option("PLAN", o->plan, "plan.json written by mcpc plan")->required();
  cli.add_option("--rate", o->rate_hz, "samples per second (Hz)")
      ->check(mcpc::cli::positive)
      ->capture_default_str();
  cli.add_flag("--json", o->json, "print the report as JSON");
  return [o] { return verify(*o); };
}

}  // namespace

MCPC_REGISTER_CLI_COMMAND(verify, "verify", "check every constraint of a plan densely (1 kHz)",
                          setup_verify);

}  // namespace mcpc::app
