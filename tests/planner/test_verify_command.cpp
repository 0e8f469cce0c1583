// `mcpc verify` and `mcpc sample` as programs: exit status 0 for a plan that holds, 1 on a
// violation, 2 on bad input; the JSON report; the CSV header; the moving joints' margins apart
// from the locked ones; a plan made from a relative path used from another directory; a window
// planned by `mcpc plan --from --at --state`. The static plan stands still on both feet of the
// shipped stand_both_feet scenario, embedded as plan.json does.
#include <gtest/gtest.h>
#include <sys/wait.h>

#include <algorithm>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>
#include <string>
#include <vector>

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
// `prefix` goes before the program (e.g. `cd DIR && `).
int mcpc(const std::string& args, std::string& out, std::string& err,
         const std::string& prefix = "", const std::string& more_args = "") {
  // Files of their own per test: ctest runs this program's tests in parallel processes.
  const std::string stem = std::string("mcpc_command_test_") +
                           ::testing::UnitTest::GetInstance()->current_test_info()->name();
  const std::string out_path = path_in_build(stem + ".out");
  const std::string err_path = path_in_build(stem + ".err");
  const std::string command = prefix + std::string(MCPC_BINARY_DIR) + "/bin/mcpc " + args +
                              more_args + " > " + out_path + " 2> " + err_path;
  const int status = std::system(command.c_str());
  out = read_text(out_path);
  err = read_text(err_path);
  return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
}

// Runs `mcpc ARGS` from the directory `cwd`.
int mcpc_in(const std::string& cwd, const std::string& args, std::string& out, std::string& err) {
  return mcpc("", out, err, "cd '" + cwd + "' && ", args);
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

// A CSV's header and rows, split at commas.
std::vector<std::vector<std::string>> csv_cells(const std::string& text) {
  std::vector<std::vector<std::string>> rows;
  std::istringstream lines(text);
  for (std::string line; std::getline(lines, line);) {
    if (line.empty()) continue;
    std::vector<std::string> cells;
    std::istringstream fields(line);
    for (std::string cell; std::getline(fields, cell, ',');) cells.push_back(cell);
    rows.push_back(std::move(cells));
  }
  return rows;
}

// `mcpc plan --from PLAN --at T --state STATE.csv`: the weight shift planned whole, a row of its
// `mcpc sample` (the middle of its single support, the swinging right leg's knee 0.1 rad/s
// faster: consistent with the stance foot) as the state; the window's plan.json says where it
// starts, `mcpc verify` passes it, and the first row of its `mcpc sample` is the given state
// (positions and velocities within 1e-6).
TEST(PlanCommand, AWindowFromAGivenStatePlansVerifiesAndSamplesFromThatState) {
  const std::string scenario = MCPC_CONFIG_DIR "/scenarios/weight_shift.yaml";
  std::string out, err;
  const std::string whole = path_in_build("plan_cmd_window_whole");
  const std::string window = path_in_build("plan_cmd_window");
  ASSERT_EQ(mcpc("plan " + scenario + " -o " + whole + " --quiet", out, err), 0) << out << err;
  ASSERT_EQ(mcpc("sample " + whole + "/plan.json", out, err), 0) << err;
  const auto samples = csv_cells(out);
  ASSERT_GT(samples.size(), 10u);
  const std::vector<std::string>& header = samples.front();
  const auto column = [&](const std::string& name) {
    const auto it = std::find(header.begin(), header.end(), name);
    return it == header.end() ? -1 : static_cast<int>(it - header.begin());
  };
  ASSERT_EQ(column("t_s"), 0);
  const Plan plan = read_plan(whole + "/plan.json");
  ASSERT_EQ(plan.phases.size(), 2u);
  const double t_target = plan.phases[0].duration_s + 0.5 * plan.phases[1].duration_s;
  std::size_t row = 1;
  while (row + 1 < samples.size() && std::stod(samples[row][0]) < t_target) ++row;
  std::vector<std::string> state = samples[row];
  const int knee = column("v_RLEG_JOINT3");
  ASSERT_GE(knee, 0);
  state[static_cast<std::size_t>(knee)] =
      std::to_string(std::stod(state[static_cast<std::size_t>(knee)]) + 0.1);
  const std::string state_path = path_in_build("plan_cmd_window_state.csv");
  {
    std::ofstream csv(state_path);
    for (std::size_t c = 0; c < header.size(); ++c) csv << (c ? "," : "") << header[c];
    csv << "\n";
    for (std::size_t c = 0; c < state.size(); ++c) csv << (c ? "," : "") << state[c];
    csv << "\n";
  }
  const std::string at = state[0];
  ASSERT_EQ(mcpc("plan " + scenario + " --from " + whole + "/plan.json --at " + at + " --state " +
                     state_path + " -o " + window + " --quiet",
                 out, err),
            0)
      << out << err;
  const nlohmann::json written = nlohmann::json::parse(read_text(window + "/plan.json"));
  ASSERT_TRUE(written.contains("window")) << written.dump().substr(0, 400);
  EXPECT_EQ(written["window"]["first_phase"].get<int>(), 1);
  EXPECT_NEAR(written["window"]["start_time_s"].get<double>(), std::stod(at), 1e-9);
  EXPECT_EQ(mcpc("verify " + window + "/plan.json", out, err), 0) << out << err;
  ASSERT_EQ(mcpc("sample " + window + "/plan.json", out, err), 0) << err;
  const auto window_samples = csv_cells(out);
  ASSERT_GT(window_samples.size(), 1u);
  ASSERT_EQ(window_samples.front(), header);
  int compared = 0;
  for (std::size_t c = 0; c < header.size(); ++c)
    if (header[c].rfind("q_", 0) == 0 || header[c].rfind("v_", 0) == 0) {
      EXPECT_NEAR(std::stod(window_samples[1][c]), std::stod(state[c]), 1e-6) << header[c];
      ++compared;
    }
  EXPECT_GT(compared, 20);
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

// A real plan of the shipped stance, made from a relative scenario path in the repository root.
std::string plan_stance_from_relative_path(const std::string& name) {
  std::string out, err;
  const std::string dir = path_in_build(name);
  const std::string repository = std::filesystem::path(MCPC_CONFIG_DIR).parent_path().string();
  EXPECT_EQ(mcpc_in(repository, "plan config/scenarios/stand_both_feet.yaml -o " + dir + " --quiet",
                    out, err),
            0)
      << out << err;
  return dir;
}

TEST(PlanCommand, APlanFromARelativePathVerifiesSamplesAndReportsFromAnotherDirectory) {
  const std::string dir = plan_stance_from_relative_path("plan_cmd_relative");
  const std::string plan = dir + "/plan.json";
  const nlohmann::json written = nlohmann::json::parse(read_text(plan));
  EXPECT_EQ(written["scenario"]["file"],
            std::string(MCPC_CONFIG_DIR) + "/scenarios/stand_both_feet.yaml");
  EXPECT_EQ(written["robot"]["digest"].get<std::string>().size(), 16u) << written["robot"].dump();

  std::string out, err;
  EXPECT_EQ(mcpc_in("/", "verify " + plan, out, err), 0) << out << err;
  EXPECT_NE(out.find("PASS"), std::string::npos) << out;
  ASSERT_EQ(mcpc_in("/", "sample " + plan + " --rate 50", out, err), 0) << err;
  EXPECT_EQ(out.rfind("t_s,phase,base_x", 0), 0u) << out.substr(0, 200);
#if defined(MCPC_TEST_HAVE_REPORT)
  const std::string report = dir + "/report_from_root.html";
  EXPECT_EQ(mcpc_in("/", "report " + dir + " -o " + report, out, err), 0) << out << err;
  EXPECT_NE(read_text(report).find("\"kind\":\"plan\""), std::string::npos);
#endif

  // A robot whose files changed since the plan (here: the digest the plan recorded) is refused.
  nlohmann::json changed = written;
  changed["robot"]["digest"] = "0123456789abcdef";
  const std::string stale = dir + "/stale.json";
  std::ofstream(stale) << changed.dump(1);
  EXPECT_EQ(mcpc_in("/", "verify " + stale, out, err), 2) << out;
  EXPECT_NE(err.find("robot.digest: the robot's files"), std::string::npos) << err;
  EXPECT_NE(err.find("changed since this plan was made"), std::string::npos) << err;
}

TEST(VerifyCommand, NamesTheMovingJointsAndTheLockedOnesApart) {
  // The stance locks chest, head and arms at half-sitting: their position margins are 0 by
  // construction (±2e-16 of round-off before), so the summary's joint lines must name leg joints.
  const std::string dir = plan_stance_from_relative_path("plan_cmd_locked");
  std::string out, err;
  ASSERT_EQ(mcpc("verify " + dir + "/plan.json --json", out, err), 0) << out << err;
  const nlohmann::json report = nlohmann::json::parse(out);
  for (const auto& family : report["families"]) {
    const std::string name = family["name"];
    if (name != "joint_position" && name != "joint_velocity" && name != "torque") continue;
    const std::string joint = family["where"]["joint"];
    EXPECT_TRUE(joint.rfind("RLEG_", 0) == 0 || joint.rfind("LLEG_", 0) == 0) << family.dump();
    EXPECT_GE(family["worst_margin"].get<double>(), 0.0) << family.dump();
    ASSERT_TRUE(family.contains("locked_joints")) << family.dump();
    const std::string locked = family["locked_joints"]["where"];
    EXPECT_EQ(locked.find("LEG_"), std::string::npos) << locked;
    EXPECT_GE(family["locked_joints"]["worst_margin"].get<double>(), 0.0) << family.dump();
    if (name == "joint_position") {  // the locked joints sit on their limits: 0, not −2e-16
      EXPECT_EQ(family["locked_joints"]["worst_margin"].get<double>(), 0.0) << family.dump();
    }
  }
  ASSERT_EQ(mcpc("verify " + dir + "/plan.json", out, err), 0) << out << err;
  EXPECT_NE(out.find("  locked joints"), std::string::npos) << out;
  EXPECT_EQ(out.find("e-16"), std::string::npos) << out;
  EXPECT_EQ(out.find("e-17"), std::string::npos) << out;
}

}  // namespace
}  // namespace mcpc::planner
