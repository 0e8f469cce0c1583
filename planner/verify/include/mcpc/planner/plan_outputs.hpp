// What `mcpc plan` leaves in its output directory, written in one place so the preview controller
// can write the same: plan.json (with the verification summary), plan.csv (`mcpc sample` at
// 200 Hz), verification.json (the dense check at 1 kHz), limits.json and the plots of the paper's
// figures 5–6 (torques against their limits, contact forces against their cones' bounds).
#pragma once

#include <string>

#include "mcpc/planner/plan.hpp"
#include "mcpc/planner/scenario.hpp"
#include "mcpc/planner/verify.hpp"

namespace mcpc::planner {

struct PlanOutputs {
  bool verified = false;  // the verifier found no violation
  VerificationReport report;
  std::string summary;  // the verifier's table and the files written, for the terminal
};

// Verifies `plan` densely, fills its verification summary and writes the files into `dir`
// (created when missing). `plot_script` is scripts/plot_plan.py (run with python3 and an argument
// vector; empty: no plots). A plan whose solve failed is written with its failed status: nothing
// written claims a success it did not have. Throws std::runtime_error naming a file it could not
// write.
PlanOutputs write_plan_outputs(Plan plan, const Scenario& scenario, const std::string& dir,
                               const std::string& plot_script = "");

}  // namespace mcpc::planner
