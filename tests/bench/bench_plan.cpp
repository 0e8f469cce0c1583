// The planner's speed: the cold solve of every shipped scenario with both discretisations, and one
// NLP evaluation (all constraints and the Jacobian) of the four-step walk on one thread and on
// all; and the first 30 IPOPT iterations of the walk with each KKT solver (mcpc's condensed one
// and MUMPS). `mcpc bench plan [--json] [--scenarios a,b] [--hessians a,b] [--no-solves]
// [--max-iterations N]`; tests/planner/test_bench_plan_command.cpp checks the JSON's shape.
//
// JSON: {"scenarios": [{"scenario", "discretisation", "hessian", "seconds", "iterations",
// "variables", "constraints", "status", "cost", "regularisation", "eval_fraction"}, …] (each
// scenario with its own Hessian), "hessian_comparison": [the same fields, taylor, for every other
// Hessian of --hessians], "parallel": {"threads", "one_thread_ms",
// "all_threads_ms"}, "linear_solvers": {"iterations", "repetitions", "condensed_s", "mumps_s",
// "condensed_ipopt_s", "mumps_ipopt_s", …_max}}; eval_fraction is the share of the solve spent
// in the NLP's evaluation, *_ipopt_s the time inside IPOPT (its linear algebra above all); `cost`
// is eq. (6.1) alone (the paper's), `regularisation` the other terms (contact, posture, final
// posture: docs/scenarios.md).
#include <benchmark/benchmark.h>

#include <algorithm>
#include <cstdio>
#include <filesystem>
#include <iostream>
#include <map>
#include <nlohmann/json.hpp>
#include <sstream>
#include <thread>

#include "bench_support.hpp"
#include "mcpc/planner/initial_guess.hpp"
#include "mcpc/planner/ipopt_solver.hpp"
#include "mcpc/planner/motion_problem.hpp"
#include "mcpc/planner/scenario.hpp"

namespace {

using namespace mcpc::planner;

const std::string kScenarioDir = std::string(MCPC_CONFIG_DIR) + "/scenarios";

struct Evaluation {
  Scenario scenario;
  std::unique_ptr<MotionProblem> problem;
  Eigen::VectorXd z;
  std::vector<double> g, jac;
};

Evaluation& walk(int threads) {
  static std::map<int, std::unique_ptr<Evaluation>> cache;
  auto& e = cache[threads];
  if (!e) {
    e = std::make_unique<Evaluation>();
    e->scenario = load_scenario(kScenarioDir + "/walk_4_steps.yaml");
    ProblemOptions options;
    options.threads = threads;
    e->problem = MotionProblem::create(e->scenario, options);
    const InitialGuess guess = quasi_static_guess(e->scenario);
    e->z = e->problem->variables(
        TrajectoryGuess{guess.durations_s, guess.control_points, guess.placements});
    e->g.resize(static_cast<std::size_t>(e->problem->constraint_count()));
    e->jac.resize(static_cast<std::size_t>(e->problem->jacobian_nonzeros()));
  }
  return *e;
}

// One evaluation of all constraints with the Jacobian; the point alternates so nothing is cached.
void BM_WalkEvaluation(benchmark::State& state) {
  Evaluation& e = walk(static_cast<int>(state.range(0)));
  int flip = 0;
  for (auto _ : state) {
    e.z(0) += (flip++ % 2 ? -1e-9 : 1e-9);
    e.problem->constraints(e.z.data(), e.g.data());
    e.problem->jacobian(e.z.data(), e.jac.data());
    benchmark::DoNotOptimize(e.jac.data());
  }
}
BENCHMARK(BM_WalkEvaluation)
    ->Arg(1)
    ->Arg(static_cast<int>(std::max(1u, std::thread::hardware_concurrency())))
    ->MinTime(0.2)
    ->Unit(benchmark::kMillisecond);

// The walk's first `iterations` IPOPT iterations, cold, with each KKT solver, the two alternating
// (with L-BFGS).
nlohmann::json linear_solvers(int iterations, int repetitions, bool quiet) {
  const Scenario scenario = load_scenario(kScenarioDir + "/walk_4_steps.yaml");
  std::map<LinearSolver, std::vector<double>> wall, ipopt;
  for (int r = 0; r < repetitions; ++r)
    for (const LinearSolver solver : {LinearSolver::condensed, LinearSolver::mumps}) {
      SolveSettings settings;
      settings.max_iterations = iterations;
      settings.max_margin_rounds = 1;
      settings.linear_solver = solver;
      // L-BFGS, whatever the walk ships: its multi-solves (a system per column of the low-rank
      // update) are what the MA57 interface was chosen for, and the figures stay comparable
      // with those of docs/planner.md.
      settings.hessian = Hessian::limited_memory;
      const PlanningOutcome o = plan_scenario(scenario, ProblemOptions{}, settings);
      wall[solver].push_back(o.result.seconds);
      ipopt[solver].push_back(o.result.solver_seconds);
      if (!quiet)
        std::fprintf(stderr, "walk_4_steps, %d iterations, %-9s %6.2f s (IPOPT %.2f s)\n",
                     o.result.iterations, solver == LinearSolver::condensed ? "condensed" : "mumps",
                     o.result.seconds, o.result.solver_seconds);
    }
  auto median = [](std::vector<double>& v) { return mcpc::bench::percentile(v, 0.5); };
  auto worst = [](std::vector<double>& v) { return mcpc::bench::percentile(v, 1.0); };
  const LinearSolver c = LinearSolver::condensed, m = LinearSolver::mumps;
  return {{"scenario", "walk_4_steps"},
          {"iterations", iterations},
          {"repetitions", repetitions},
          {"condensed_s", median(wall[c])},
          {"condensed_s_max", worst(wall[c])},
          {"mumps_s", median(wall[m])},
          {"mumps_s_max", worst(wall[m])},
          {"condensed_ipopt_s", median(ipopt[c])},
          {"condensed_ipopt_s_max", worst(ipopt[c])},
          {"mumps_ipopt_s", median(ipopt[m])},
          {"mumps_ipopt_s_max", worst(ipopt[m])}};
}

nlohmann::json solve_row(const std::string& name, const Scenario& scenario, Discretisation d,
                         Hessian hessian, int max_iterations, bool quiet) {
  ProblemOptions options;
  options.discretisation = d;
  options.taylor_order = scenario.taylor_order;
  SolveSettings settings;
  settings.max_iterations = max_iterations;
  settings.hessian = hessian;
  const PlanningOutcome o = plan_scenario(scenario, options, settings);
  const double eval = o.result.times.intervals + o.result.times.rest;
  nlohmann::json row = {{"scenario", name},
                        {"discretisation", d == Discretisation::taylor ? "taylor" : "grid"},
                        {"hessian", hessian_name(hessian)},
                        {"seconds", o.result.seconds},
                        {"iterations", o.result.iterations},
                        {"variables", o.variables},
                        {"constraints", o.constraints},
                        {"status", o.result.status},
                        {"cost", o.cost.paper()},
                        {"regularisation", o.cost.regularisation()},
                        {"eval_fraction", o.result.seconds > 0 ? eval / o.result.seconds : 0.0}};
  if (!quiet)
    std::fprintf(stderr,
                 "%-20s %-6s %-24s %-30s %5d iterations %8.1f s cost %.4g + %.3g (evaluation "
                 "%.0f %%)\n",
                 name.c_str(), row["discretisation"].get<std::string>().c_str(),
                 hessian_name(hessian), o.result.status.c_str(), o.result.iterations,
                 o.result.seconds, o.cost.paper(), o.cost.regularisation(),
                 100.0 * row["eval_fraction"].get<double>());
  return row;
}

}  // namespace

int main(int argc, char** argv) {
  try {
    CLI::App cli(
        "Cold solves of the shipped scenarios (taylor and grid), the walk's NLP evaluation on 1 "
        "and all threads, and the walk's first 30 IPOPT iterations with each KKT solver.",
        "mcpc bench plan");
    bool json = false, no_solves = false;
    int max_iterations = 3000, repetitions = 9;
    std::string scenarios, hessians = "limited-memory,gauss-newton,partitioned-quasi-newton";
    mcpc::bench::add_summary_options(cli, json, repetitions);
    cli.add_flag("--no-solves", no_solves, "skip the cold solves");
    cli.add_option("--max-iterations", max_iterations, "IPOPT iterations per solve")
        ->check(mcpc::cli::positive)
        ->capture_default_str();
    cli.add_option("--scenarios", scenarios, "a,b: these scenarios (default: every shipped one)");
    cli.add_option("--hessians", hessians,
                   "a,b: the Hessians compared (taylor) beside each scenario's own; empty: none")
        ->capture_default_str();
    if (const auto done = mcpc::bench::parse_command_line(cli, argc, argv, true)) return *done;
    std::vector<std::string> names = mcpc::bench::split_list(scenarios);
    if (names.empty())
      for (const auto& entry : std::filesystem::directory_iterator(kScenarioDir))
        if (entry.path().extension() == ".yaml") names.push_back(entry.path().stem().string());
    std::sort(names.begin(), names.end());
    nlohmann::json out;
    out["scenarios"] = nlohmann::json::array();
    std::vector<Hessian> compared;
    for (const std::string& h : mcpc::bench::split_list(hessians)) {
      bool known = false;
      for (const Hessian c :
           {Hessian::limited_memory, Hessian::gauss_newton, Hessian::partitioned_quasi_newton})
        if (h == hessian_name(c)) {
          compared.push_back(c);
          known = true;
        }
      if (!known) throw std::invalid_argument("--hessians: unknown Hessian '" + h + "'");
    }
    out["hessian_comparison"] = nlohmann::json::array();
    if (!no_solves)
      for (const std::string& name : names) {
        const Scenario scenario = load_scenario(kScenarioDir + "/" + name + ".yaml");
        for (const Discretisation d : {Discretisation::taylor, Discretisation::grid})
          out["scenarios"].push_back(
              solve_row(name, scenario, d, scenario.hessian, max_iterations, json));
        for (const Hessian h : compared)
          if (h != scenario.hessian)
            out["hessian_comparison"].push_back(
                solve_row(name, scenario, Discretisation::taylor, h, max_iterations, json));
      }
    if (!no_solves && std::find(names.begin(), names.end(), "walk_4_steps") != names.end())
      out["linear_solvers"] = linear_solvers(30, 3, json);
    // The 1- and 2-thread repetitions interleaved: on a shared machine whose speed drifts over
    // minutes their ratio is then measured under the same conditions (1.47–2.16× in five runs
    // one after the other, 1.77–1.91× in three interleaved ones).
    std::vector<char*> args(argv, argv + argc);
    std::string interleave = "--benchmark_enable_random_interleaving=true";
    args.push_back(interleave.data());
    const auto results =
        mcpc::bench::run_benchmarks(static_cast<int>(args.size()), args.data(), repetitions, json);
    const int threads = static_cast<int>(std::max(1u, std::thread::hardware_concurrency()));
    const auto& one = results.at("BM_WalkEvaluation/1");
    const auto& all = results.at("BM_WalkEvaluation/" + std::to_string(threads));
    out["parallel"] = {{"threads", threads},
                       {"one_thread_ms", one.median_ns * 1e-6},
                       {"all_threads_ms", all.median_ns * 1e-6},
                       {"one_thread_ms_max", one.max_ns * 1e-6},
                       {"all_threads_ms_max", all.max_ns * 1e-6}};
    if (json) {
      std::printf("%s\n", out.dump().c_str());
    } else {
      std::printf(
          "walk_4_steps, one evaluation of all constraints and the Jacobian (%d reps):\n"
          "  1 thread  median %.1f ms, worst %.1f ms\n  %d threads median %.1f ms, "
          "worst %.1f ms (speed-up %.2f, bar 1.7)\n",
          one.repetitions, one.median_ns * 1e-6, one.max_ns * 1e-6, threads, all.median_ns * 1e-6,
          all.max_ns * 1e-6, one.median_ns / all.median_ns);
      if (out.contains("linear_solvers")) {
        const nlohmann::json& k = out["linear_solvers"];
        std::printf(
            "walk_4_steps, 30 IPOPT iterations (median of 3): condensed %.2f s (IPOPT %.2f s), "
            "mumps %.2f s (IPOPT %.2f s)\n",
            k["condensed_s"].get<double>(), k["condensed_ipopt_s"].get<double>(),
            k["mumps_s"].get<double>(), k["mumps_ipopt_s"].get<double>());
      }
    }
  } catch (const std::exception& error) {
    std::cerr << "mcpc bench plan: " << error.what() << "\n";
    return 1;
  }
  return 0;
}
