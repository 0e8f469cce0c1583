// `mcpc sample PLAN.json [--rate HZ]`: the plan's states, torques and contact forces as CSV on
// standard output (columns: README.md, docs/plans.md).
#include <CLI/CLI.hpp>

#include <exception>
#include <iostream>
#include <memory>
#include <string>

#include "cli_parse.hpp"
#include "command.hpp"
#include "mcpc/planner/plan.hpp"
#include "mcpc/planner/sampler.hpp"

namespace mcpc::app {
namespace {

struct SampleOptions {
  std::string plan;
  double rate_hz = 200.0;
};

int sample(const SampleOptions& options) {
  planner::Scenario scenario;
  planner::Plan plan;
  try {
    plan = planner::read_plan(options.plan, scenario);
  } catch (const std::exception& e) {
    std::cerr << "mcpc sample: " << e.what() << "\n";
    return 2;  // a bad plan, like a bad option
  }
  std::ios::sync_with_stdio(false);
  planner::write_samples_csv(std::cout, plan, scenario, options.rate_hz);
  std::cout.flush();
  return std::cout ? 0 : 1;
}

Action setup_sample(CLI::App& cli) {
  auto o = std::make_shared<SampleOptions>();
  cli.description(
      "Samples a plan (mcpc plan's DIR/plan.json) at HZ from 0 to its end, the end included, and\n"
      "prints CSV on standard output: t_s, phase, the base pose (position, quaternion wxyz),\n"
      "velocity and acceleration of its origin, per joint q_ v_ a_ tau_, per contact body active_\n"
      "and per contact point its world position p_ and the force f_ of the environment on the\n"
      "robot (world frame). Columns: README.md and docs/plans.md. The output replays with\n"
      "`mcpc replay` as it is.\n"
      "Exit status 2 on a bad plan or option.");
  cli.add_option("PLAN", o->plan, "plan.json written by mcpc plan")->required();
  cli.add_option("--rate", o->rate_hz, "samples per second (Hz)")
      ->check(mcpc::cli::positive)
      ->capture_default_str();
  return [o] { return sample(*o); };
}

}  // namespace

MCPC_REGISTER_CLI_COMMAND(sample, "sample",
                          "sample a plan: states, torques and contact forces as CSV", setup_sample);

}  // namespace mcpc::app
