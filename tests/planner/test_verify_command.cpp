// `mcpc verify` and `mcpc sample` as programs: exit status 0 for a plan that holds, 1 on a
// violation, 2 on bad input; the JSON report; the CSV header. The plan stands still on both feet
// of the shipped stand_both_feet scenario, embedded as plan.json does.
#include <gtest/gtest.h>
#include <sys/wait.h>

#include <cstdlib>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>
#include <string>

#include "mcpc/planner/plan.hpp"
#include "mcpc/planner/sampler.hpp"
#include "plan_test_support.hpp"

namespace mcpc::planner {
namespace {

const std::string kScenario = MCPC_CONFIG_DIR "/scenarios/stand_both_feet.yaml";

std::string path_in_build(const std::string& name) {
  return std::string(MCPC_BINARY_DIR) + "/" + name;
}

std::string read_text(const std::string& path) {
  std::ifstream in(path);
  std::stringstream text;
  text << in.rdbuf();
  return text.str();
}

// Runs `mcpc ARGS`, standard output into `out`, error output into `err`; the exit status.
int mcpc(const std::string& args, std::string& out, std::string& err) {
  // Files of their own per test: ctest runs this program's tests in parallel processes.
  const std::string stem = std::string("mcpc_command_test_") +
                           ::testing::UnitTest::GetInstance()->current_test_info()->name();
  const std::string out_path = path_in_build(stem + ".out");
  const std::string err_path = path_in_build(stem + ".err");
  const std::string command =
      std::string(MCPC_BINARY_DIR) + "/bin/mcpc " + args + " > " + out_path + " 2> " + err_path;
  const int status = std::system(command.c_str());
  out = read_text(out_path);
  err = read_text(err_path);
  return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
}

// A static plan of the shipped scenario, written to `name`.
std::string write_static_plan(const std::string& name, double shift_right_foot_x = 0.0) {
  const Scenario s = load_scenario(kScenario);
  Plan plan = test::static_plan(s);
  plan.scenario_file = kScenario;
  plan.scenario_text = read_text(kScenario);
  plan.placements[0](0) += shift_right_foot_x;
  const std::string path = path_in_build(name);
  write_plan(plan, path);
  return path;
}

TEST(VerifyCommand, ExitStatusSaysWhetherThePlanHolds) {
  std::string out, err;
  const std::string good = write_static_plan("plan_cmd_good.json");
  EXPECT_EQ(mcpc("verify " + good, out, err), 0) << out << err;
  EXPECT_NE(out.find("PASS"), std::string::npos) << out;
  EXPECT_NE(out.find("torque"), std::string::npos) << out;

  // The imposed x of the right foot's placement 2 mm off the scenario's target.
  const std::string bad = write_static_plan("plan_cmd_bad.json", 0.002);
  EXPECT_EQ(mcpc("verify " + bad + " --rate 100", out, err), 1) << out << err;
  EXPECT_NE(out.find("FAIL"), std::string::npos) << out;
  EXPECT_EQ(mcpc("verify " + bad + " --json", out, err), 1) << out << err;
  const nlohmann::json report = nlohmann::json::parse(out);
  EXPECT_FALSE(report["passed"].get<bool>());
  bool found = false;
  for (const auto& family : report["families"])
    if (family["name"] == "placement_target") {
      found = true;
      EXPECT_GT(family["violations"].get<long>(), 0);
      EXPECT_NE(family["where"]["text"].get<std::string>().find("right_foot_0"), std::string::npos)
          << family.dump();
    }
  EXPECT_TRUE(found) << out;

  EXPECT_EQ(mcpc("verify " + path_in_build("no_such_plan.json"), out, err), 2);
  EXPECT_NE(err.find("no_such_plan.json"), std::string::npos) << err;
  const std::string broken = path_in_build("plan_cmd_broken.json");
  std::ofstream(broken) << "{\"format\": \"mcpc-plan\"";
  EXPECT_EQ(mcpc("verify " + broken, out, err), 2) << err;
  EXPECT_EQ(mcpc("verify " + good + " --rate -5", out, err), 2) << err;
  EXPECT_EQ(mcpc("verify", out, err), 2) << err;
}

TEST(PlanCommand, StallIterationsEndARoundWhoseFeasibleCostStopsFalling) {
  // The stance converges in 30 iterations; with a stall window of one iteration its first
  // feasible iterate whose cost fell by less than 1 % ends the round, as the status says.
  std::string out, err;
  const std::string dir = path_in_build("plan_cmd_stall");
  ASSERT_EQ(mcpc("plan " + kScenario + " -o " + dir + " --quiet", out, err), 0) << out << err;
  EXPECT_NE(out.find("Solve_Succeeded"), std::string::npos) << out;
  ASSERT_EQ(mcpc("plan " + kScenario + " -o " + dir + " --quiet --stall-iterations 1", out, err), 0)
      << out << err;
  EXPECT_NE(out.find("Feasible_Cost_Stalled"), std::string::npos) << out;
  EXPECT_NE(read_text(dir + "/plan.json").find("Feasible_Cost_Stalled"), std::string::npos);
  EXPECT_EQ(mcpc("plan " + kScenario + " -o " + dir + " --stall-iterations -1", out, err), 2);
  EXPECT_NE(err.find("--stall-iterations"), std::string::npos) << err;
}

TEST(SampleCommand, PrintsTheDocumentedHeaderAndEveryRow) {
  std::string out, err;
  const std::string good = write_static_plan("plan_cmd_sample.json");
  ASSERT_EQ(mcpc("sample " + good + " --rate 100", out, err), 0) << err;
  std::istringstream lines(out);
  std::string header;
  ASSERT_TRUE(std::getline(lines, header));
  std::string expected;
  for (const auto& column : sample_csv_columns(load_scenario(kScenario)))
    expected += (expected.empty() ? "" : ",") + column;
  EXPECT_EQ(header, expected);
  int rows = 0;
  for (std::string line; std::getline(lines, line);) ++rows;
  EXPECT_EQ(rows, 101);  // 1 s at 100 Hz, both ends
  EXPECT_EQ(mcpc("sample " + good + " --rate 0", out, err), 2);
}

}  // namespace
}  // namespace mcpc::planner
