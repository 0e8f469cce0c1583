// `mcpc bench plan --json` as a program (tests/bench/bench_plan.cpp): the shape of its JSON on the
// cheapest shipped scenario, and each row's `cost` (eq. 6.1 alone) and `regularisation` (the
// other cost terms) against the same plan made here; bad arguments exit 1 naming them.
#include <gtest/gtest.h>
#include <sys/wait.h>

#include <cmath>
#include <cstdlib>
#include <fstream>
#include <nlohmann/json.hpp>
#include <set>
#include <sstream>
#include <string>

#include "mcpc/planner/ipopt_solver.hpp"
#include "mcpc/planner/scenario.hpp"

namespace mcpc::planner {
namespace {

const std::string kScenario = "stand_both_feet";
const int kMaxIterations = 40;

std::string read_text(const std::string& path) {
  std::ifstream in(path);
  std::stringstream text;
  text << in.rdbuf();
  return text.str();
}

// Runs `mcpc bench plan ARGS`; standard output into `out`, error output into `err`; the exit
// status.
int bench_plan(const std::string& args, std::string& out, std::string& err) {
  const std::string stem = std::string(MCPC_BINARY_DIR) + "/mcpc_bench_plan_test_" +
                           ::testing::UnitTest::GetInstance()->current_test_info()->name();
  const std::string command = std::string(MCPC_BINARY_DIR) + "/bin/mcpc bench plan " + args +
                              " > " + stem + ".out 2> " + stem + ".err";
  const int status = std::system(command.c_str());
  out = read_text(stem + ".out");
  err = read_text(stem + ".err");
  return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
}

// The same cold solve as the benchmark's row.
PlanningOutcome plan(const Scenario& s, Discretisation d, Hessian h) {
  ProblemOptions options;
  options.discretisation = d;
  options.taylor_order = s.taylor_order;
  SolveSettings settings;
  settings.max_iterations = kMaxIterations;
  settings.hessian = h;
  return plan_scenario(s, options, settings);
}

void expect_row(const nlohmann::json& row, const Scenario& s, const char* discretisation,
                Hessian hessian) {
  SCOPED_TRACE(row.dump());
  for (const char* field : {"scenario", "discretisation", "hessian", "status"})
    ASSERT_TRUE(row.contains(field) && row[field].is_string()) << field;
  for (const char* field : {"iterations", "variables", "constraints"})
    ASSERT_TRUE(row.contains(field) && row[field].is_number_integer()) << field;
  for (const char* field : {"seconds", "cost", "regularisation", "eval_fraction"})
    ASSERT_TRUE(row.contains(field) && row[field].is_number()) << field;
  EXPECT_EQ(row["scenario"], kScenario);
  EXPECT_EQ(row["discretisation"], discretisation);
  EXPECT_EQ(row["hessian"], hessian_name(hessian));
  EXPECT_GT(row["iterations"].get<int>(), 0);
  EXPECT_LE(row["iterations"].get<int>(), kMaxIterations);
  EXPECT_GT(row["seconds"].get<double>(), 0.0);
  EXPECT_GE(row["eval_fraction"].get<double>(), 0.0);
  EXPECT_LE(row["eval_fraction"].get<double>(), 1.0);
  // The solve is the same to the bit on any number of threads (docs/planner.md): the row's
  // figures are those of the same plan made here, eq. (6.1) apart from the regularisation.
  const PlanningOutcome o = plan(
      s, std::string(discretisation) == "taylor" ? Discretisation::taylor : Discretisation::grid,
      hessian);
  EXPECT_EQ(row["status"], o.result.status);
  EXPECT_EQ(row["iterations"].get<int>(), o.result.iterations);
  EXPECT_EQ(row["variables"].get<int>(), o.variables);
  EXPECT_EQ(row["constraints"].get<int>(), o.constraints);
  const double cost = row["cost"].get<double>(), regularisation = row["regularisation"];
  EXPECT_NEAR(cost, o.cost.paper(), 1e-12 * std::abs(o.cost.paper()));
  EXPECT_NEAR(regularisation, o.cost.regularisation(), 1e-12 * std::abs(o.cost.regularisation()));
  EXPECT_GT(cost, 0.0);
  EXPECT_GT(regularisation, 0.0);  // the stand has a posture term, whatever it plans
  EXPECT_NEAR(cost + regularisation, o.result.cost, 1e-9 * std::abs(o.result.cost))
      << "eq. (6.1) and the regularisation add up to the solver's cost";
}

// One taylor row per scenario with its own Hessian (and a grid row), the other Hessians asked for
// under hessian_comparison (the scenario's own is not repeated there), the walk's evaluation.
TEST(BenchPlanCommand, TheJsonHasOneTaylorRowPerScenarioAndTheOtherHessiansApart) {
  std::string out, err;
  ASSERT_EQ(bench_plan("--json --scenarios " + kScenario +
                           " --hessians gauss-newton,partitioned-quasi-newton --repetitions 1 "
                           "--max-iterations " +
                           std::to_string(kMaxIterations),
                       out, err),
            0)
      << err;
  const nlohmann::json j = nlohmann::json::parse(out);
  const Scenario s =
      load_scenario(std::string(MCPC_CONFIG_DIR) + "/scenarios/" + kScenario + ".yaml");
  ASSERT_EQ(s.hessian, Hessian::gauss_newton);  // what the rows below assume

  ASSERT_TRUE(j.contains("scenarios") && j["scenarios"].is_array());
  int taylor = 0, grid = 0;
  for (const nlohmann::json& row : j["scenarios"]) {
    const std::string d = row.value("discretisation", "");
    if (d == "taylor") ++taylor;
    if (d == "grid") ++grid;
    expect_row(row, s, d.c_str(), s.hessian);
  }
  EXPECT_EQ(taylor, 1);
  EXPECT_EQ(grid, 1);

  ASSERT_TRUE(j.contains("hessian_comparison") && j["hessian_comparison"].is_array());
  ASSERT_EQ(j["hessian_comparison"].size(), 1u);
  expect_row(j["hessian_comparison"][0], s, "taylor", Hessian::partitioned_quasi_newton);

  ASSERT_TRUE(j.contains("parallel"));
  for (const char* field : {"one_thread_ms", "all_threads_ms"})
    EXPECT_GT(j["parallel"].value(field, 0.0), 0.0) << field;
  EXPECT_FALSE(j.contains("linear_solvers"));  // the walk's KKT comparison: only with the walk
}

TEST(BenchPlanCommand, AnUnknownScenarioOrHessianExitsOneNamingIt) {
  std::string out, err;
  EXPECT_EQ(bench_plan("--json --scenarios no_such_scenario --repetitions 1", out, err), 1);
  EXPECT_NE(err.find("no_such_scenario"), std::string::npos) << err;
  EXPECT_EQ(bench_plan("--json --scenarios " + kScenario + " --hessians newton --repetitions 1",
                       out, err),
            1);
  EXPECT_NE(err.find("--hessians: unknown Hessian 'newton'"), std::string::npos) << err;
}

}  // namespace
}  // namespace mcpc::planner
