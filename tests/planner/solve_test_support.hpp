// Plans a shipped scenario cold and checks the plan with the independent verifier: the solve
// tests of the NLP (test_motion_problem.cpp) and the long ones (test_long_plans.cpp).
#pragma once

#include <cstdio>
#include <string>

#include "mcpc/planner/ipopt_solver.hpp"
#include "mcpc/planner/verify.hpp"

namespace mcpc::planner::test {

// A scenario of config/scenarios by its name.
inline Scenario shipped_scenario(const std::string& name) {
  return load_scenario(std::string(MCPC_CONFIG_DIR) + "/scenarios/" + name + ".yaml");
}

inline PlanningOutcome plan_and_verify(const std::string& name, Discretisation discretisation,
                                       VerificationReport& report) {
  const Scenario s = shipped_scenario(name);
  ProblemOptions options;
  options.discretisation = discretisation;
  SolveSettings settings;
  settings.max_iterations = 3000;  // the kick's first round takes about 1,600 (docs/planner.md)
  PlanningOutcome outcome = plan_scenario(s, options, settings);
  const SolveResult& r = outcome.result;
  std::printf("%s (%s): %s in %d iterations, %d rounds, %.1f s (intervals %.1f s), cost %.4f\n",
              name.c_str(), discretisation == Discretisation::taylor ? "taylor" : "grid",
              r.status.c_str(), r.iterations, r.rounds, r.seconds, r.times.intervals, r.cost);
  for (const Violation& v : r.worst)
    std::printf("  not met: %s phase %d interval %d %s by %.3g\n", v.info.family.c_str(),
                v.info.phase, v.info.interval, v.info.what.c_str(), v.amount);
  report = verify_plan(outcome.plan, s, 1000.0);
  std::printf("%s", format_report(report, s).c_str());
  return outcome;
}

}  // namespace mcpc::planner::test
