// `mcpc bench warmstart --json` (tests/bench/bench_warmstart.cpp) on a tiny run: two replans of
// the weight shift, warm and cold, and the JSON issue 24 asks for.
#include <gtest/gtest.h>

#include <unistd.h>
#include <array>

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <memory>
#include <nlohmann/json.hpp>
#include <string>

namespace {

std::string run(const std::string& command, int& status) {
  std::string out;
  FILE* pipe = ::popen(command.c_str(), "r");
  if (pipe == nullptr) return out;
  std::array<char, 4096> buffer{};
  for (std::size_t n; (n = std::fread(buffer.data(), 1, buffer.size(), pipe)) > 0;)
    out.append(buffer.data(), n);
  status = ::pclose(pipe);
  return out;
}

TEST(BenchWarmstart, PrintsTheJsonOfIssue24OnATinyRun) {
  const std::string program = std::string(MCPC_BINARY_DIR) + "/bin/mcpc_bench_warmstart";
  int status = -1;
  const std::string out = run(program +
                                  " --json --scenario weight_shift --cycles 2 --max-iterations 60"
                                  " --cold-max-iterations 20 2>/dev/null",
                              status);
  ASSERT_EQ(status, 0) << out;
  const nlohmann::json j = nlohmann::json::parse(out);
  for (const char* arm : {"warm", "cold"}) {
    ASSERT_TRUE(j.contains(arm)) << out;
    const nlohmann::json& a = j[arm];
    EXPECT_EQ(a.size(), 5u) << a.dump();
    for (const char* key : {"p50_ms", "p99_ms", "iterations_p50", "iterations_p99"}) {
      ASSERT_TRUE(a.contains(key) && a[key].is_number()) << arm << "." << key << ": " << out;
      EXPECT_GE(a[key].get<double>(), 0.0);
    }
    ASSERT_TRUE(a.contains("failed") && a["failed"].is_number_integer()) << out;
    EXPECT_LE(a["failed"].get<int>(), 2);
    EXPECT_GT(a["p50_ms"].get<double>(), 0.0) << arm << ": a replan takes time";
    EXPECT_LE(a["p50_ms"].get<double>(), a["p99_ms"].get<double>());
  }
  EXPECT_EQ(j["cycles"].get<int>(), 2);
  EXPECT_TRUE(j["check_failures"].is_number_integer());
  EXPECT_NE(j["solver"].get<std::string>().find("IPOPT"), std::string::npos);
  EXPECT_EQ(j.size(), 5u) << j.dump();
  // The cold arm capped at 20 iterations cannot solve a weight-shift window (hundreds needed):
  // both of its replans count as failed, which the figure must show.
  EXPECT_EQ(j["cold"]["failed"].get<int>(), 2) << j.dump();
}

// --solver own: the same JSON, its "solver" naming the own interior-point solver (and IPOPT, the
// first window's and the recovery's), the cold arm still IPOPT's.
TEST(BenchWarmstart, NamesTheOwnSolverInTheJson) {
  const std::string program = std::string(MCPC_BINARY_DIR) + "/bin/mcpc_bench_warmstart";
  int status = -1;
  const std::string out = run(program +
                                  " --json --scenario weight_shift --cycles 2 --solver own"
                                  " --max-iterations 60 --no-cold 2>/dev/null",
                              status);
  ASSERT_EQ(status, 0) << out;
  const nlohmann::json j = nlohmann::json::parse(out);
  const std::string solver = j["solver"].get<std::string>();
  EXPECT_NE(solver.find("own interior-point solver"), std::string::npos) << solver;
  EXPECT_NE(solver.find("IPOPT"), std::string::npos) << solver;
  EXPECT_EQ(j["cycles"].get<int>(), 2);
  EXPECT_GT(j["warm"]["p50_ms"].get<double>(), 0.0);
  EXPECT_EQ(j["cold"]["p50_ms"].get<double>(), 0.0);  // --no-cold
}

// --plans DIR: the first run plans the offline plan and keeps it (plan.json, solution.json), the
// second reads it instead of planning; a kept plan of another scenario is refused.
TEST(BenchWarmstart, KeepsTheOfflinePlanInThePlansDirectory) {
  const std::string program = std::string(MCPC_BINARY_DIR) + "/bin/mcpc_bench_warmstart";
  const std::string dir = ::testing::TempDir() + "mcpc_bench_plans_" + std::to_string(::getpid());
  const std::string args =
      " --json --scenario weight_shift --cycles 1 --solver own --no-cold"
      " --max-iterations 60 --plans " +
      dir;
  int status = -1;
  const std::string first = run(program + args + " 2>&1 >/dev/null", status);
  ASSERT_EQ(status, 0) << first;
  EXPECT_EQ(first.find("read from"), std::string::npos) << first;
  for (const char* f : {"/weight_shift/plan.json", "/weight_shift/solution.json"})
    EXPECT_TRUE(std::ifstream(dir + f).good()) << dir + f;
  const std::string second = run(program + args + " 2>&1 >/dev/null", status);
  ASSERT_EQ(status, 0) << second;
  EXPECT_NE(second.find("read from " + dir + "/weight_shift"), std::string::npos) << second;
  // The weight shift's plan kept under another scenario's name.
  std::filesystem::create_directories(dir + "/walk_4_steps");
  for (const char* f : {"plan.json", "solution.json"})
    std::filesystem::copy_file(dir + "/weight_shift/" + f, dir + "/walk_4_steps/" + f);
  const std::string other =
      run(program + " --json --scenario walk_4_steps --cycles 1 --no-cold --plans " + dir +
              " 2>&1 >/dev/null",
          status);
  EXPECT_NE(status, 0);
  EXPECT_NE(other.find("is a plan of weight_shift, not of walk_4_steps"), std::string::npos)
      << other;
  std::filesystem::remove_all(dir);
}

TEST(BenchWarmstart, RefusesABadOption) {
  const std::string program = std::string(MCPC_BINARY_DIR) + "/bin/mcpc_bench_warmstart";
  int status = -1;
  const std::string out = run(program + " --cycles 0 2>&1", status);
  EXPECT_NE(status, 0);
  EXPECT_NE(out.find("--cycles"), std::string::npos) << out;
  const std::string solver = run(program + " --solver gurobi 2>&1", status);
  EXPECT_NE(status, 0);
  EXPECT_NE(solver.find("--solver"), std::string::npos) << solver;
  const std::string option = run(program + " --ipopt-option mu_init 2>&1", status);
  EXPECT_NE(status, 0);
  EXPECT_NE(option.find("NAME=VALUE"), std::string::npos) << option;
}

}  // namespace
