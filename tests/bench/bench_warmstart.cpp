// The preview controller's replans, warm against cold on the same windows (issue 24).
// `mcpc bench warmstart [--json] [--scenario a,b] [--cycles N] [--seed S] [--deadline S]
// [--solver ipopt|own] [--ipopt-option NAME=VALUE] ...`.
//
// Per scenario: the offline plan (IPOPT from the quasi-static guess), then N cycles spread evenly
// along it (period = the plan's duration less its last lookahead + 60 ms, over N); with --plans
// DIR the offline plans are kept there between runs. Each cycle the robot's measured state is that
// of the plan executing at t (the last accepted window once it has started) perturbed by the
// seeded tracking-error model of mpc/tracking_error.hpp (the mock robot's measured servo errors per
// joint group, scaled by --error-scale; the base derived from the stance soles, which neither move
// nor slide); the controller replans from it (prediction to t + δ, the window, the
// previous window's solution shifted, IPOPT, the check). Cold: the same window, its problem built
// anew, from the executing plan's values with IPOPT's default initialisation and no multipliers,
// then the same check. Milliseconds: the whole replan (window and problem built, shift, solve,
// check); iterations: Newton steps (one KKT factorisation of the search direction each) of either
// solver. `--solver own`: the warm windows after the first by mcpc's own interior-point solver
// (planner/solver/online_solver.hpp; IPOPT for the first and when it fails); `--cold-solver own`:
// the cold arm by the own solver from the same cold start (its barrier from mu_cold).
//
// JSON (stdout, --json): {"warm": {"p50_ms", "p99_ms", "iterations_p50", "iterations_p99",
// "failed"}, "cold": {the same}, "cycles", "check_failures", "solver"}; `failed`: replans that
// ended without an accepted window (for cold: not solved or refused by the check);
// `check_failures`: warm windows the solver reported solved that the check refused. The cycles
// where the window changes shape, the time split and the machine go to stderr.
#include <Eigen/Core>
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <ctime>
#include <filesystem>
#include <iostream>
#include <nlohmann/json.hpp>
#include <optional>
#include <random>
#include <sstream>
#include <string>
#include <vector>

#include "bench_support.hpp"
#include "mcpc/mpc/preview_controller.hpp"
#include "mcpc/mpc/solution_file.hpp"
#include "mcpc/mpc/tracking_error.hpp"
#include "mcpc/planner/ipopt_solver.hpp"
#include "mcpc/planner/online_solver.hpp"
#include "mcpc/planner/plan_window.hpp"
#include "mcpc/planner/sampler.hpp"

namespace {

using namespace mcpc;
using namespace mcpc::planner;
using Clock = std::chrono::steady_clock;

// Replans of one arm: their times, their iterations, how many ended without an accepted window.
struct Arm {
  std::vector<double> ms, iterations;
  int failed = 0;
  void add(double replan_ms, int its, bool accepted) {
    ms.push_back(replan_ms);
    iterations.push_back(its);
    failed += !accepted;
  }
  nlohmann::json json() {
    auto p = [](std::vector<double> v, double f) {
      return v.empty() ? 0.0 : mcpc::bench::percentile(v, f);
    };
    return {{"p50_ms", p(ms, 0.5)},
            {"p99_ms", p(ms, 0.99)},
            {"iterations_p50", p(iterations, 0.5)},
            {"iterations_p99", p(iterations, 0.99)},
            {"failed", failed}};
  }
  std::string text() {
    std::ostringstream out;
    const nlohmann::json j = json();
    out << ms.size() << " replans: p50 " << j["p50_ms"].get<double>() << " ms, p99 "
        << j["p99_ms"].get<double>() << " ms, iterations p50 " << j["iterations_p50"].get<double>()
        << ", p99 " << j["iterations_p99"].get<double>() << ", failed " << failed;
    return out.str();
  }
};

// Sums of the warm cycles' time split (ms).
struct Split {
  double build = 0, intervals = 0, ipopt = 0, own = 0, kkt = 0, check = 0, total = 0, solve = 0;
  void add(const mpc::CycleTimes& t) {
    build += t.build_ms;
    intervals += t.intervals_ms;
    ipopt += t.ipopt_ms;
    own += t.own_ms;
    kkt += t.kkt_ms;
    check += t.check_ms;
    solve += t.solve_ms;
    total += t.total_ms;
  }
};

// The CPU time of the process (every thread), ms.
double process_cpu_ms() {
  timespec ts{};
  ::clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &ts);
  return 1e3 * static_cast<double>(ts.tv_sec) + 1e-6 * static_cast<double>(ts.tv_nsec);
}

double ms_since(Clock::time_point start) {
  return std::chrono::duration<double, std::milli>(Clock::now() - start).count();
}

}  // namespace

int main(int argc, char** argv) {
  try {
    CLI::App cli(
        "The preview controller's window replans along scenarios, each from a seeded perturbed "
        "state, warm (the previous window shifted) against cold (IPOPT's default start) on the "
        "same windows.",
        "mcpc bench warmstart");
    bool json = false, no_cold = false;
    std::string scenarios = "walk_4_steps,kick_hand_on_table";
    int cycles = 100, transitions = 3, max_iterations = 300, cold_max_iterations = 1000;
    unsigned seed = 1;
    double deadline_s = 0.0, lookahead_s = 0.1;
    cli.add_flag("--json", json, "print the figures as one JSON object");
    cli.add_option("--scenario,--scenarios", scenarios, "a,b: shipped scenarios (config/scenarios)")
        ->capture_default_str();
    cli.add_option("--cycles", cycles, "replans in all, split evenly over the scenarios")
        ->check(mcpc::cli::positive)
        ->capture_default_str();
    cli.add_option("--seed", seed, "seed of the tracking-error model")->capture_default_str();
    cli.add_option("--transitions", transitions, "phase boundaries per window")
        ->check(mcpc::cli::positive)
        ->capture_default_str();
    cli.add_option("--lookahead", lookahead_s, "δ (s): the window starts at t + δ")
        ->check(CLI::NonNegativeNumber)
        ->capture_default_str();
    cli.add_option("--deadline", deadline_s, "wall time per warm solve (s); 0: none")
        ->check(CLI::NonNegativeNumber)
        ->capture_default_str();
    cli.add_option("--max-iterations", max_iterations, "IPOPT iterations per warm solve")
        ->check(mcpc::cli::positive)
        ->capture_default_str();
    cli.add_option("--cold-max-iterations", cold_max_iterations, "IPOPT iterations per cold solve")
        ->check(mcpc::cli::positive)
        ->capture_default_str();
    cli.add_flag("--no-cold", no_cold, "warm replans only (the cold figures stay empty)");
    std::string hessian_option;
    cli.add_option("--hessian", hessian_option,
                   "the windows' Hessian, warm and cold: limited-memory, gauss-newton, "
                   "partitioned-quasi-newton (default: each scenario's)")
        ->check(CLI::IsMember({"limited-memory", "gauss-newton", "partitioned-quasi-newton"}));
    std::string solver_option = "ipopt";
    cli.add_option("--solver", solver_option,
                   "the warm windows' solver: ipopt, or own (mcpc's interior-point loop; IPOPT "
                   "for the first window and a failed one)")
        ->check(CLI::IsMember({"ipopt", "own"}))
        ->capture_default_str();
    int own_max_iterations = planner::OnlineSettings{}.max_iterations;
    cli.add_option("--own-max-iterations", own_max_iterations,
                   "Newton steps per warm solve of the own solver")
        ->check(mcpc::cli::positive)
        ->capture_default_str();
    std::string cold_solver = "ipopt";
    cli.add_option("--cold-solver", cold_solver,
                   "the cold arm's solver: ipopt (issue 24's cold: IPOPT's default "
                   "initialisation), or own (the own solver from the same start, mu_cold)")
        ->check(CLI::IsMember({"ipopt", "own"}))
        ->capture_default_str();
    double own_mu_max = planner::OnlineSettings{}.mu_warm_max;
    cli.add_option("--own-mu-max", own_mu_max, "the own solver's largest raised barrier")
        ->check(CLI::PositiveNumber)
        ->capture_default_str();
    bool verify = false;
    cli.add_flag("--verify", verify,
                 "the dense verifier (1 kHz) on every warm window the check accepted (a failing "
                 "one is refused); its time (verify_ms) counts in the cycle's milliseconds");
    bool own_trace = false;
    cli.add_flag("--own-trace", own_trace, "the own solver: one line per Newton step on stderr");
    double error_scale = 1.0;
    cli.add_option("--error-scale", error_scale,
                   "the tracking-error model's sigmas and truncations scaled by it (1: the mock "
                   "robot's measured servo errors, docs/controller.md)")
        ->check(CLI::NonNegativeNumber)
        ->capture_default_str();
    std::string plans_dir;
    cli.add_option("--plans", plans_dir,
                   "DIR: the offline plans kept between runs: DIR/NAME/plan.json and "
                   "solution.json are read when both exist (as `mcpc run -o DIR/NAME` writes "
                   "them), else planned and written there");
    std::vector<std::string> ipopt_options;
    cli.add_option("--ipopt-option", ipopt_options,
                   "NAME=VALUE: an IPOPT option for every warm solve (repeatable; e.g. "
                   "mu_init=1e-8, warm_start_bound_push=1e-6)");
    if (const auto done = mcpc::bench::parse_command_line(cli, argc, argv, false)) return *done;
    const bool own = solver_option == "own";
    std::vector<std::pair<std::string, SolverOption>> warm_options;
    for (const std::string& o : ipopt_options) {
      const std::size_t eq = o.find('=');
      if (eq == std::string::npos || eq == 0) {
        std::cerr << "mcpc bench warmstart: --ipopt-option " << o << ": NAME=VALUE expected\n";
        return 2;
      }
      const std::string name = o.substr(0, eq), value = o.substr(eq + 1);
      char* end = nullptr;
      const long i = std::strtol(value.c_str(), &end, 10);
      if (!value.empty() && *end == '\0') {
        warm_options.emplace_back(name, static_cast<int>(i));
        continue;
      }
      const double d = std::strtod(value.c_str(), &end);
      if (!value.empty() && *end == '\0')
        warm_options.emplace_back(name, d);
      else
        warm_options.emplace_back(name, value);
    }
    const std::vector<std::string> names = mcpc::bench::split_list(scenarios);
    if (names.empty()) {
      std::cerr << "mcpc bench warmstart: --scenario names no scenario\n";
      return 2;
    }

    Arm warm, cold, warm_shape, cold_shape;
    // The warm cycles' CPU time (the process's, all threads): on a shared machine the wall
    // milliseconds include the time other jobs held the cores.
    std::vector<double> warm_cpu, own_cpu;
    Split time_split, own_split;  // all warm cycles; those the own solver alone solved
    int total_cycles = 0, check_failures = 0, recoveries = 0, own_solves = 0;
    std::string hessians;
    std::mt19937_64 rng(seed);
    mpc::TrackingErrorModel model;
    model.scale = error_scale;
    for (std::size_t s = 0; s < names.size(); ++s) {
      const std::string& name = names[s];
      const Scenario full =
          load_scenario(std::string(MCPC_CONFIG_DIR) + "/scenarios/" + name + ".yaml");
      ProblemOptions options;
      options.discretisation = full.discretisation;
      options.taylor_order = full.taylor_order;
      PlanningOutcome offline;
      const std::filesystem::path kept =
          plans_dir.empty() ? std::filesystem::path() : std::filesystem::path(plans_dir) / name;
      if (!kept.empty() && std::filesystem::exists(kept / "plan.json") &&
          std::filesystem::exists(kept / "solution.json")) {
        Scenario own_scenario;
        offline.plan = read_plan((kept / "plan.json").string(), own_scenario);
        if (own_scenario.name != full.name)
          throw std::runtime_error((kept / "plan.json").string() + " is a plan of " +
                                   own_scenario.name + ", not of " + full.name);
        offline.result.solution = mpc::read_solution_file((kept / "solution.json").string());
        offline.result.success = offline.plan.solver.success;
        offline.result.status = offline.plan.solver.status + " (read from " + kept.string() + ")";
        offline.result.iterations = offline.plan.solver.iterations;
        offline.result.seconds = offline.plan.solver.seconds;
      } else {
        offline = plan_scenario(full, options, SolveSettings{});
        if (!kept.empty() && offline.result.success) {
          std::filesystem::create_directories(kept);
          write_plan(offline.plan, (kept / "plan.json").string());
          mpc::write_solution_file(offline.result.solution, (kept / "solution.json").string());
        }
      }
      std::fprintf(stderr, "%s: offline plan %s, %d iterations, %.1f s, %.3f s long\n",
                   name.c_str(), offline.result.status.c_str(), offline.result.iterations,
                   offline.result.seconds, offline.plan.duration());
      if (!offline.result.success) {
        std::cerr << "mcpc bench warmstart: the offline plan of " << name
                  << " failed: " << offline.result.status << "\n";
        return 1;
      }
      std::optional<Hessian> window_hessian;
      for (const Hessian h :
           {Hessian::limited_memory, Hessian::gauss_newton, Hessian::partitioned_quasi_newton})
        if (hessian_option == hessian_name(h)) window_hessian = h;
      hessians += (hessians.empty() ? "" : ", ") + name + ": " +
                  hessian_name(window_hessian.value_or(full.hessian));
      mpc::ControllerConfig config;
      config.lookahead_s = lookahead_s;
      config.deadline_s = deadline_s;
      config.window.transitions = transitions;
      config.problem = options;
      config.solve.max_iterations = max_iterations;
      config.solve.hessian = window_hessian;
      config.solve.options = warm_options;
      config.solver = own ? mpc::WindowSolver::own : mpc::WindowSolver::ipopt;
      config.own.max_iterations = own_max_iterations;
      config.own.trace = own_trace;
      config.verify = verify;
      config.own.mu_warm_max = own_mu_max;
      mpc::PreviewController controller(full, offline.plan, config, &offline.result.solution);
      static_cast<void>(controller.prepare_windows());  // the shapes built before the cycles
      const int n = cycles / static_cast<int>(names.size()) +
                    (static_cast<int>(s) < cycles % static_cast<int>(names.size()) ? 1 : 0);
      const double usable = offline.plan.duration() - lookahead_s - kWindowMinimumRemainder - 0.01;
      const double period = usable / std::max(n, 1);
      for (int i = 0; i < n; ++i) {
        const double t = i * period;
        // The robot at t follows the plan executing then: the last accepted window starts at
        // its cycle's t + δ, which may be after t.
        const Plan& executing = controller.executing_plan_at(t);
        const Scenario& executing_scenario = controller.executing_scenario_at(t);
        PlanSampler sampler(executing, executing_scenario);
        State measured = mpc::perturbed_state(
            executing_scenario, sampler.sample(t - executing.start_time_s()), model, rng);
        measured.t_s = t;
        const double cpu_start = process_cpu_ms();
        const mpc::CycleReport r = controller.cycle(measured, t);
        const double cpu_ms = process_cpu_ms() - cpu_start;
        if (r.outcome == mpc::CycleOutcome::no_window) continue;
        ++total_cycles;
        const bool accepted = r.outcome == mpc::CycleOutcome::accepted;
        warm.add(r.times.total_ms, r.iterations, accepted);
        warm_cpu.push_back(cpu_ms);
        if (r.solver == "own") own_cpu.push_back(cpu_ms);
        if (r.shape_changed) warm_shape.add(r.times.total_ms, r.iterations, accepted);
        check_failures += r.outcome == mpc::CycleOutcome::refused;
        time_split.add(r.times);
        if (r.solver == "own") own_split.add(r.times);
        own_solves += r.solver != "ipopt";
        recoveries += r.solver == "own, then ipopt";
        std::fprintf(stderr,
                     "%s t=%.3f window %.3f s phases %d+%d%s%s: warm %s%s by %s (%s) %d it. (own "
                     "%d, mu %.1e; %d re-solves) %.0f ms (CPU %.0f ms)",
                     name.c_str(), t, r.window_start_s, r.first_phase, r.phase_count,
                     r.at_boundary ? " at boundary" : "", r.shape_changed ? " (new shape)" : "",
                     to_string(r.outcome), r.verified ? " and verified" : "", r.solver.c_str(),
                     r.status.c_str(), r.iterations, r.own_iterations, r.mu, r.check_resolves,
                     r.times.total_ms, cpu_ms);
        const Window* window = controller.last_window();
        if (!no_cold && window != nullptr && r.first_phase >= 0) {
          const Clock::time_point cold_start = Clock::now();
          const auto problem = MotionProblem::create(window->scenario, options);
          PlanningOutcome o;
          if (cold_solver == "own") {
            planner::OnlineSettings cold_settings;
            cold_settings.max_iterations = cold_max_iterations;
            cold_settings.acceptable_iterations = 10;
            const Hessian h = window_hessian.value_or(window->scenario.hessian);
            cold_settings.hessian = h == Hessian::limited_memory ? Hessian::gauss_newton : h;
            o = planner::solve_online_to_plan(*problem, problem->variables(window->guess),
                                              cold_settings);
          } else {
            SolveSettings cold_settings;
            cold_settings.max_iterations = cold_max_iterations;
            cold_settings.hessian = window_hessian;
            o = plan_window(*window, *problem, cold_settings);
          }
          bool ok = o.result.success && o.result.solution.valid();
          if (ok)
            ok = mpc::check_solution(*problem, o.result.solution.z, config.check_tolerance).passed;
          const double ms = ms_since(cold_start);
          cold.add(ms, o.result.iterations, ok);
          if (r.shape_changed) cold_shape.add(ms, o.result.iterations, ok);
          std::fprintf(stderr, "; cold %s (%s) %d it. %.0f ms", ok ? "accepted" : "failed",
                       o.result.status.c_str(), o.result.iterations, ms);
        }
        std::fprintf(stderr, "\n");
      }
    }
    std::string solver =
        own ? "mcpc's own interior-point solver (docs/online_solver.md) warm-started with the "
              "shifted primal-dual solution, the barrier held across cycles; "
              "IPOPT " MCPC_IPOPT_VERSION " for the first window and recovery (Hessian: " +
                  hessians + ")"
            : "IPOPT " MCPC_IPOPT_VERSION
              " warm-started with the shifted primal-dual solution (Hessian: " +
                  hessians + ")";
    for (const std::string& o : ipopt_options) solver += "; IPOPT option " + o;
    solver += cold_solver == "own" ? "; cold arm: the own solver" : "; cold arm: IPOPT";
    std::fprintf(stderr, "warm: %s\ncold: %s\n", warm.text().c_str(), cold.text().c_str());
    if (own)
      std::fprintf(stderr, "own solver: %d warm windows, %d of them recovered by IPOPT\n",
                   own_solves, recoveries);
    const auto pct = [](std::vector<double> v, double f) {
      return v.empty() ? 0.0 : mcpc::bench::percentile(v, f);
    };
    std::fprintf(stderr,
                 "warm CPU time per cycle (the process's): p50 %.0f ms, p99 %.0f ms; of the "
                 "cycles the own solver alone solved (%zu): p50 %.0f ms, p99 %.0f ms\n",
                 pct(warm_cpu, 0.5), pct(warm_cpu, 0.99), own_cpu.size(), pct(own_cpu, 0.5),
                 pct(own_cpu, 0.99));
    std::fprintf(stderr, "cycles where the window changed shape: warm %s; cold %s\n",
                 warm_shape.text().c_str(), cold_shape.text().c_str());
    if (time_split.total > 0)
      std::fprintf(
          stderr,
          "warm time split: build (window, problem, shift) %.0f %%, solve %.0f %% "
          "(intervals %.0f %%, IPOPT with the KKT solves %.0f %%, own solver %.0f %% of which "
          "KKT %.0f %%), check %.0f %%\n",
          100 * time_split.build / time_split.total, 100 * time_split.solve / time_split.total,
          100 * time_split.intervals / time_split.total, 100 * time_split.ipopt / time_split.total,
          100 * time_split.own / time_split.total, 100 * time_split.kkt / time_split.total,
          100 * time_split.check / time_split.total);
    if (own_split.total > 0)
      std::fprintf(stderr,
                   "time split of the cycles the own solver alone solved: build %.0f %%, solve "
                   "%.0f %% (intervals %.0f %%, own solver %.0f %% of which KKT %.0f %%, the "
                   "rest of the evaluation %.0f %%), check %.0f %%\n",
                   100 * own_split.build / own_split.total, 100 * own_split.solve / own_split.total,
                   100 * own_split.intervals / own_split.total,
                   100 * own_split.own / own_split.total, 100 * own_split.kkt / own_split.total,
                   100 * (own_split.solve - own_split.intervals - own_split.own) / own_split.total,
                   100 * own_split.check / own_split.total);
    std::fprintf(stderr, "%s\n", mcpc::bench::machine_text().c_str());
    if (json) {
      const nlohmann::json out = {{"warm", warm.json()},
                                  {"cold", cold.json()},
                                  {"cycles", total_cycles},
                                  {"check_failures", check_failures},
                                  {"solver", solver}};
      std::cout << out.dump(2) << "\n";
    } else {
      std::cout << "warm: " << warm.text() << "\ncold: " << cold.text() << "\ncycles "
                << total_cycles << ", check failures " << check_failures << "\nsolver: " << solver
                << "\n";
    }
    return 0;
  } catch (const std::exception& e) {
    std::cerr << "mcpc bench warmstart: " << e.what() << "\n";
    return 1;
  }
}
