// The closed loop's latency (issue 26): from a state sample's arrival at the controller to the
// first reference sent from a plan that used it, over a closed-loop run on the mock through DDS.
// `mcpc bench latency [--json] [--scenario walk_4_steps|weight_shift|...] [--lookahead S]
// [--replan-deadline S] [--replan-period S] [--plan PLAN.json --solution SOLUTION.json]
// [--keep DIR]` (--plan: that plan instead of planning the scenario, its first window shifted from
// the solution mcpc run wrote beside it).
//
// The run is `mcpc run SCENARIO --backend mock --controller preview` (this program's directory
// holds mcpc), the bridge in its own process (`mcpc bridge`, DDS over the loopback profile). The
// run session stamps each state its sampler takes from the bridge client (CLOCK_MONOTONIC: the
// state's arrival at the controller, at most one sampler period after DDS delivered it), the
// controller's replan carries that stamp to the window it plans, and the sampler stamps the first
// reference of each plan as it hands it to the client; run.json's `latency.plans` has one entry per
// accepted window that was sent. A window starts at t + δ (--lookahead) by design, so the
// latency is about δ plus the wait for the next replan; windows accepted but superseded before
// their start are never sent and not counted (`accepted_not_sent`).
//
// JSON (stdout, --json): {"p50_ms", "p99_ms", "max_ms", "cycles"} (cycles: the windows measured;
// the figures are null when there is none), then "measurement_p50_ms" (from the robot side's
// stamp of the base state instead of the arrival), "ready_p50_ms" and "ready_max_ms" (from the
// arrival to the end of the cycle that accepted the window: the compute part), "accepted_not_sent",
// "replans", "accepted",
// "deadline_misses", "completed", "scenario", "lookahead_s", "run_dir". The machine goes to
// stderr.
#include <fcntl.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "bench_support.hpp"

extern char** environ;

namespace {

namespace fs = std::filesystem;

nlohmann::json summary_of(std::vector<double> ms) {
  if (ms.empty()) return {{"p50_ms", nullptr}, {"p99_ms", nullptr}, {"max_ms", nullptr}};
  return {{"p50_ms", mcpc::bench::percentile(ms, 0.5)},
          {"p99_ms", mcpc::bench::percentile(ms, 0.99)},
          {"max_ms", mcpc::bench::percentile(ms, 1.0)}};
}

// Runs the command, its output to `log`; the exit status (128 + signal when killed).
int run_logged(std::vector<std::string> args, const fs::path& log) {
  posix_spawn_file_actions_t files;
  posix_spawn_file_actions_init(&files);
  posix_spawn_file_actions_addopen(&files, STDOUT_FILENO, log.c_str(), O_WRONLY | O_CREAT | O_TRUNC,
                                   0644);
  posix_spawn_file_actions_adddup2(&files, STDOUT_FILENO, STDERR_FILENO);
  std::vector<char*> argv;
  for (auto& arg : args) argv.push_back(arg.data());
  argv.push_back(nullptr);
  pid_t child = -1;
  const int error = posix_spawn(&child, argv[0], &files, nullptr, argv.data(), environ);
  posix_spawn_file_actions_destroy(&files);
  if (error != 0) throw std::runtime_error("cannot start " + args[0]);
  int status = 0;
  if (waitpid(child, &status, 0) != child) throw std::runtime_error("waitpid failed");
  return WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
}

}  // namespace

int main(int argc, char** argv) {
  try {
    CLI::App cli(
        "The closed loop's latency: from a state's arrival at the controller to the first\n"
        "reference of a window planned from it, over `mcpc run SCENARIO --controller preview`\n"
        "on the mock through DDS (tests/bench/bench_latency.cpp).",
        "mcpc bench latency");
    bool json = false;
    std::string scenario = "walk_4_steps", keep, plan, solution;
    double lookahead_s = 0.5, deadline_s = 0.4, period_s = 0.1;
    cli.add_flag("--json", json, "print the figures as one JSON object");
    cli.add_option("--scenario", scenario,
                   "a shipped scenario (config/scenarios/NAME.yaml) or a scenario file")
        ->capture_default_str();
    cli.add_option("--lookahead", lookahead_s, "mcpc run --lookahead (s)")
        ->check(CLI::Range(0.0, 5.0))
        ->capture_default_str();
    cli.add_option("--replan-deadline", deadline_s, "mcpc run --replan-deadline (s)")
        ->check(CLI::Range(0.0, 60.0))
        ->capture_default_str();
    cli.add_option("--replan-period", period_s, "mcpc run --replan-period (s)")
        ->check(CLI::Range(0.01, 10.0))
        ->capture_default_str();
    cli.add_option("--plan", plan, "run this plan.json (mcpc run --plan) instead of planning");
    cli.add_option("--solution", solution, "with --plan: its solution.json (mcpc run --solution)");
    cli.add_option("--keep", keep, "the run's directory (default: a temporary one, removed)");
    if (const auto done = mcpc::bench::parse_command_line(cli, argc, argv, false)) return *done;

    fs::path file = scenario;
    if (!fs::exists(file)) file = fs::path(MCPC_CONFIG_DIR) / "scenarios" / (scenario + ".yaml");
    if (!solution.empty() && plan.empty()) {
      std::cerr << "mcpc bench latency: --solution goes with --plan\n";
      return 2;
    }
    if (!plan.empty() && !fs::exists(plan)) {
      std::cerr << "mcpc bench latency: --plan " << plan << ": no such file\n";
      return 2;
    }
    if (plan.empty() && !fs::exists(file)) {
      std::cerr << "mcpc bench latency: --scenario " << scenario << ": no such scenario ("
                << file.string() << ")\n";
      return 2;
    }
    const fs::path mcpc = fs::read_symlink("/proc/self/exe").parent_path() / "mcpc";
    if (!fs::exists(mcpc)) {
      std::cerr << "mcpc bench latency: " << mcpc.string() << " is not built\n";
      return 2;
    }
    const bool temporary = keep.empty();
    const fs::path dir =
        temporary ? fs::temp_directory_path() / ("mcpc_bench_latency_" + std::to_string(getpid()))
                  : fs::path(keep);
    fs::create_directories(dir);
    const fs::path run_dir = dir / "run";
    if (std::getenv("CYCLONEDDS_URI") == nullptr) {
      const std::string uri = "file://" + (fs::path(MCPC_CONFIG_DIR) / "dds/loopback.xml").string();
      setenv("CYCLONEDDS_URI", uri.c_str(), 1);
    }
    std::vector<std::string> command{mcpc.string(), "run"};
    if (plan.empty()) {
      command.push_back(file.string());
    } else {
      command.insert(command.end(), {"--plan", plan});
      if (!solution.empty()) command.insert(command.end(), {"--solution", solution});
    }
    command.insert(command.end(), {"--backend", "mock", "--controller", "preview", "--lookahead",
                                   std::to_string(lookahead_s), "--replan-deadline",
                                   std::to_string(deadline_s), "--replan-period",
                                   std::to_string(period_s), "--no-plots", "-o", run_dir.string()});
    std::fprintf(stderr, "mcpc bench latency: %s %s in closed loop (log %s)\n",
                 plan.empty() ? "planning and running" : "running",
                 plan.empty() ? file.c_str() : plan.c_str(), (dir / "run.log").c_str());
    const int status = run_logged(command, dir / "run.log");
    std::ifstream in(run_dir / "run.json");
    if (!in) {
      std::cerr << "mcpc bench latency: the run wrote no run.json (exit status " << status
                << "); see " << (dir / "run.log").string() << "\n";
      return 1;
    }
    const nlohmann::json r = nlohmann::json::parse(in);
    std::vector<double> arrival, measurement, ready;
    for (const nlohmann::json& p : r["latency"]["plans"]) {
      arrival.push_back(p["state_to_reference_ms"].get<double>());
      ready.push_back(p["state_to_ready_ms"].get<double>());
      if (p.contains("measurement_to_reference_ms"))
        measurement.push_back(p["measurement_to_reference_ms"].get<double>());
    }
    nlohmann::json out = summary_of(arrival);
    out["cycles"] = arrival.size();
    out["measurement_p50_ms"] = summary_of(measurement)["p50_ms"];
    out["ready_p50_ms"] = summary_of(ready)["p50_ms"];
    out["ready_max_ms"] = summary_of(ready)["max_ms"];
    out["accepted_not_sent"] = r["latency"]["accepted_not_sent"];
    out["replans"] = r["controller_status"]["cycles"];
    out["accepted"] = r["controller_status"]["accepted"];
    out["deadline_misses"] = r["controller_status"]["deadline_misses"];
    out["completed"] = r["completed"];
    out["scenario"] = r["scenario"];
    out["lookahead_s"] = lookahead_s;
    out["run_dir"] = temporary ? nlohmann::json(nullptr) : nlohmann::json(run_dir.string());
    std::fprintf(stderr, "%s\n", mcpc::bench::machine_text().c_str());
    if (status != 0)
      std::fprintf(stderr, "mcpc bench latency: the run ended with status %d (completed %s)\n",
                   status, r["completed"].get<bool>() ? "yes" : "no");
    if (json) {
      std::cout << out.dump() << std::endl;
    } else {
      std::cout << "closed-loop latency (state arrival -> first reference of its window), "
                << out["cycles"] << " windows: p50 " << out["p50_ms"] << " ms, p99 "
                << out["p99_ms"] << " ms, max " << out["max_ms"] << " ms\n"
                << "  " << out["replans"] << " replans, " << out["accepted"] << " accepted, "
                << out["deadline_misses"] << " deadline misses, " << out["accepted_not_sent"]
                << " accepted but superseded before their start\n";
    }
    if (temporary) fs::remove_all(dir);
    return 0;
  } catch (const std::exception& e) {
    std::cerr << "mcpc bench latency: " << e.what() << "\n";
    return 1;
  }
}
