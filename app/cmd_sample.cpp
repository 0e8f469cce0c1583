// `mcpc sample PLAN.json [--rate HZ]`: the plan's states, torques and contact forces as CSV on
// standard output (columns: README.md, docs/plans.md).
#include <CLI/CLI.hpp>
#include <algorithm>
#include <iostream>
#include <string>
#include <vector>

#include "command.hpp"
#include "mcpc/planner/plan.hpp"
#include "mcpc/planner/sampler.hpp"

namespace mcpc::app {
namespace {

constexpr const char* usage_text =
    "usage: mcpc sample PLAN.json [--rate HZ]\n"
    "\n"
    "Samples a plan (mcpc plan's DIR/plan.json) at HZ (default 200) from 0 to its end, the end\n"
    "included, and prints CSV on standard output: t_s, phase, the base pose (position,\n"
    "quaternion wxyz), velocity and acceleration of its origin, per joint q_ v_ a_ tau_, per\n"
    "contact body active_ and per contact point its world position p_ and the force f_ of the\n"
    "environment on the robot (world frame). Columns: README.md and docs/plans.md. The output\n"
    "replays with `mcpc replay` as it is.\n"
    "Exit status 2 on a bad plan or option.\n";

struct SampleOptions {
  std::string plan;
  double rate_hz = 200.0;
};

void add_options(CLI::App& app, SampleOptions& options) {
  app.add_option("plan", options.plan, "plan.json written by mcpc plan")->required();
  app.add_option("--rate", options.rate_hz, "samples per second (Hz)")->check(CLI::PositiveNumber);
}

int run_sample(int argc, char** argv) {
  CLI::App app{"mcpc sample", "mcpc sample"};
  SampleOptions options;
  add_options(app, options);
  std::vector<std::string> args(argv, argv + argc);
  std::reverse(args.begin(), args.end());
  try {
    app.parse(args);
  } catch (const CLI::ParseError& e) {
    std::cerr << "mcpc sample: " << e.what() << "\n" << usage_text;
    return 2;
  }
  planner::Scenario scenario;
  planner::Plan plan;
  try {
    plan = planner::read_plan(options.plan, scenario);
  } catch (const std::exception& e) {
    std::cerr << "mcpc sample: " << e.what() << "\n";
    return 2;
  }
  std::ios::sync_with_stdio(false);
  planner::write_samples_csv(std::cout, plan, scenario, options.rate_hz);
  std::cout.flush();
  return std::cout ? 0 : 1;
}

}  // namespace

MCPC_REGISTER_COMMAND(sample, "sample", "sample a plan: states, torques and contact forces as CSV",
                      usage_text, run_sample);

}  // namespace mcpc::app
