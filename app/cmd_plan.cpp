// `mcpc plan SCENARIO.yaml -o DIR [--discretisation taylor|grid]`: plans a scenario with IPOPT,
// shows the solver's progress, writes DIR/plan.json, DIR/plan.csv (200 Hz), plots and the
// verification report. With `--from PLAN.json --at T [--state STATE.csv] [--transitions N]` it
// plans the window of the preview controller at scenario time T instead (docs/windows.md); a bad
// window (a time outside the plan, a state that slides a contact) exits 2. A failed solve exits 1,
// says which constraint family and phase could not be met, and writes no plan that claims success.
#include <unistd.h>

#include <CLI/CLI.hpp>
#include <cstdio>
#include <cstdlib>
#include <exception>
#include <filesystem>
#include <iostream>
#include <memory>
#include <stdexcept>
#include <string>
#include <vector>

#include "cli_parse.hpp"
#include "command.hpp"
#include "mcpc/planner/ipopt_solver.hpp"
#include "mcpc/planner/plan_outputs.hpp"
#include "mcpc/planner/plan_window.hpp"
#include "mcpc/planner/scenario.hpp"
#include "mcpc/planner/state.hpp"
#if defined(MCPC_HAVE_VIEWER)
#include "mcpc/viewer/page.hpp"
#endif

namespace mcpc::app {
namespace {

struct PlanArguments {
  std::string scenario;
  std::string output;
  std::string discretisation;
  int threads = 0;
  int max_iterations = 3000;
  int stall_iterations = planner::SolveSettings{}.stall_iterations;
  std::string hessian;
  std::string linear_solver = "condensed";
  bool quiet = false;
  std::vector<std::string> ipopt;
  std::string from;  // a window: the executing plan, the scenario time, the state, transitions
  double at = -1.0;
  std::string state;
  int transitions = 3;
};

// NAME=VALUE -> an IPOPT option typed as the scenario reader types them (int, number, string).
std::pair<std::string, planner::SolverOption> solver_option(const std::string& text) {
  const std::size_t eq = text.find('=');
  if (eq == std::string::npos || eq == 0)
    throw CLI::ValidationError("--ipopt", "expected NAME=VALUE, got '" + text + "'");
  const std::string name = text.substr(0, eq), value = text.substr(eq + 1);
  char* end = nullptr;
  const long integer = std::strtol(value.c_str(), &end, 10);
  if (!value.empty() && *end == '\0') return {name, static_cast<int>(integer)};
  const double number = std::strtod(value.c_str(), &end);
  if (!value.empty() && *end == '\0') return {name, number};
  return {name, value};
}

void define_options(CLI::App& app, PlanArguments& a) {
  app.add_option("scenario", a.scenario, "scenario file (config/scenarios/*.yaml)")
      ->required()
      ->check(CLI::ExistingFile);
  app.add_option("-o,--output", a.output, "output directory")->required();
  app.add_option("--discretisation", a.discretisation,
                 "taylor (constraints hold all along the motion) or grid (at interval ends "
                 "only); overrides the scenario's")
      ->check(CLI::IsMember({"taylor", "grid"}));
  app.add_option("--threads", a.threads, "interval evaluation threads (0: one per core)")
      ->check(mcpc::cli::non_negative);
  app.add_option("--max-iterations", a.max_iterations, "IPOPT iterations per margin round")
      ->check(mcpc::cli::positive);
  app.add_option("--stall-iterations", a.stall_iterations,
                 "end a margin round when the cost, every row met, has not fallen by 1 % over "
                 "this many iterations (0: never, IPOPT's own criteria only)")
      ->check(mcpc::cli::non_negative)
      ->capture_default_str();
  app.add_option("--hessian", a.hessian,
                 "limited-memory (L-BFGS, the paper's), gauss-newton (the cost's, without the "
                 "constraints' curvature) or partitioned-quasi-newton (gauss-newton plus an SR1 "
                 "block per interval for the constraints' curvature) or finite-difference (the "
                 "Lagrangian's, from differences of its analytic gradient: a slow reference, "
                 "docs/convergence.md) or finite-difference-constraints (gauss-newton for the "
                 "cost, differences for the constraints' curvature); overrides the scenario's")
      ->check(CLI::IsMember({"limited-memory", "gauss-newton", "partitioned-quasi-newton",
                             "finite-difference", "finite-difference-constraints"}));
  app.add_option("--linear-solver", a.linear_solver,
                 "condensed (mcpc's: the rows' slacks eliminated, the variables' Schur "
                 "complement dense; the default) or mumps (IPOPT's sparse solver)")
      ->check(CLI::IsMember({"condensed", "mumps"}));
  app.add_flag("--quiet", a.quiet, "no progress output");
  CLI::Option* from = app.add_option(
      "--from", a.from,
      "plan a window (docs/windows.md) of this executing plan.json instead of the whole scenario");
  from->check(CLI::ExistingFile);
  app.add_option("--at", a.at, "the window's scenario time (s); with --from")
      ->needs(from)
      ->check(mcpc::cli::non_negative);
  app.add_option("--state", a.state,
                 "the window's starting state: a CSV with mcpc sample's header and one row "
                 "(default: the executing plan's state at --at); with --from")
      ->needs(from)
      ->check(CLI::ExistingFile);
  app.add_option("--transitions", a.transitions,
                 "phase boundaries the window covers after its first phase; with --from")
      ->needs(from)
      ->check(CLI::Range(1, 8))
      ->capture_default_str();
  app.add_option("--ipopt", a.ipopt,
                 "an IPOPT option NAME=VALUE (repeatable; overrides the "
                 "scenario's)");
}

int plan(const PlanArguments& a) {
  planner::Scenario scenario = planner::load_scenario(a.scenario);
  planner::ProblemOptions options;
  options.discretisation = scenario.discretisation;
  if (a.discretisation == "grid") options.discretisation = planner::Discretisation::grid;
  if (a.discretisation == "taylor") options.discretisation = planner::Discretisation::taylor;
  options.taylor_order = scenario.taylor_order;
  options.threads = a.threads;
  planner::SolveSettings settings;
  settings.max_iterations = a.max_iterations;
  settings.stall_iterations = a.stall_iterations;
  if (a.hessian == "gauss-newton") settings.hessian = planner::Hessian::gauss_newton;
  if (a.hessian == "limited-memory") settings.hessian = planner::Hessian::limited_memory;
  if (a.hessian == "partitioned-quasi-newton")
    settings.hessian = planner::Hessian::partitioned_quasi_newton;
  if (a.hessian == "finite-difference") settings.hessian = planner::Hessian::finite_difference;
  if (a.hessian == "finite-difference-constraints")
    settings.hessian = planner::Hessian::finite_difference_constraints;
  settings.linear_solver =
      a.linear_solver == "mumps" ? planner::LinearSolver::mumps : planner::LinearSolver::condensed;
  for (const std::string& option : a.ipopt) settings.options.push_back(solver_option(option));
  const bool tty = isatty(STDOUT_FILENO);
  if (!a.quiet)
    settings.progress = [tty](const planner::SolveProgress& p) {
      if (tty) {
        std::printf("\r  round %d  iteration %4d  cost %12.6g  violation %9.3g  %7.1f s   ",
                    p.round + 1, p.iteration, p.cost, p.violation, p.elapsed_s);
        std::fflush(stdout);
      } else if (p.iteration % 10 == 0) {
        std::printf("round %d iteration %d cost %.6g violation %.3g elapsed %.1f s\n", p.round + 1,
                    p.iteration, p.cost, p.violation, p.elapsed_s);
        std::fflush(stdout);
      }
    };
  if (!a.quiet)
    settings.margin_round = [tty](int round, double shortfall, bool settled,
                                  const std::vector<planner::MarginShortfall>& rows) {
      if (tty) std::printf("\n");
      std::printf("round %d: margins re-measured at its solution, %s (largest shortfall %.3g)\n",
                  round + 1, settled ? "settled" : "not settled", shortfall);
      for (const planner::MarginShortfall& m : rows)
        std::printf("  %s, phase %d, interval %d: %s: shortfall %.3g, margin %.3g -> %.3g\n",
                    m.info.family.c_str(), m.info.phase, m.info.interval, m.info.what.c_str(),
                    m.shortfall, m.margin_before, m.margin_after);
      std::fflush(stdout);
    };
  std::printf("mcpc plan: %s (%s, order %d), %zu phases\n", scenario.name.c_str(),
              options.discretisation == planner::Discretisation::taylor ? "taylor" : "grid",
              options.taylor_order, scenario.phases.size());
  const bool windowed = !a.from.empty();
  planner::Window window;
  if (windowed) try {
      if (a.at < 0.0) throw std::invalid_argument("--at: a window (--from) needs its time --at T");
      planner::Scenario executing_scenario;
      const planner::Plan executing = planner::read_plan(a.from, executing_scenario);
      if (executing.scenario_name != scenario.name)
        throw std::invalid_argument("--from: " + a.from + " is a plan of scenario '" +
                                    executing.scenario_name + "', not '" + scenario.name + "'");
      planner::State state;
      if (!a.state.empty()) state = planner::read_state_csv(a.state, scenario);
      planner::WindowOptions window_options;
      window_options.transitions = a.transitions;
      window = planner::make_window(scenario, executing, executing_scenario, a.at,
                                    a.state.empty() ? nullptr : &state, window_options);
      std::printf("window at t = %.4f s: scenario phases %d..%d, starts at %.4f s%s, from %s\n",
                  a.at, window.first_phase, window.first_phase + window.phase_count - 1,
                  window.start_time_s,
                  window.at_boundary ? " (less than 60 ms left: the next boundary)" : "",
                  window.state_given ? "the given state" : "the executing plan's state");
      for (const planner::StateCorrection& c : window.corrections)
        std::printf("  contact %s: slide %.3g m/s, %.3g rad/s%s\n", c.contact.c_str(), c.slide_mps,
                    c.slide_rad_s,
                    c.projected ? ": velocities projected onto the contacts" : " (kept)");
      if (window.state_given)
        std::printf("  velocity correction |d(v, w, qdot)| = %.3g\n", window.velocity_correction);
    } catch (const std::exception& e) {
      // A bad window (a time outside the plan, a sliding state, a bad state file): like a bad
      // option.
      std::fprintf(stderr, "mcpc plan: %s\n", e.what());
      return 2;
    }
  const planner::Scenario& planned = windowed ? window.scenario : scenario;
  const planner::PlanningOutcome outcome =
      windowed ? planner::plan_window(window, options, settings)
               : planner::plan_scenario(scenario, options, settings);
  if (tty && !a.quiet) std::printf("\n");
  const planner::SolveResult& r = outcome.result;
  std::printf(
      "%s: %d iterations, %d margin round(s), %.1f s (intervals %.1f s, rest of the NLP "
      "%.1f s, IPOPT %.1f s); %d variables, %d constraints, %d Jacobian non-zeros; cost "
      "%.6g\n",
      r.status.c_str(), r.iterations, r.rounds, r.seconds, r.times.intervals, r.times.rest,
      r.solver_seconds, outcome.variables, outcome.constraints, outcome.nonzeros, r.cost);
  if (r.times.collision_members > 0)
    std::printf(
        "collision family: %.1f s of the intervals' thread time; %ld of %ld primitive pairs "
        "pruned by swept spheres over the evaluations (%.0f %%)\n",
        r.times.collisions, r.times.collision_pruned, r.times.collision_members,
        100.0 * static_cast<double>(r.times.collision_pruned) /
            static_cast<double>(r.times.collision_members));
  const planner::CostBreakdown& c = outcome.cost;
  std::printf(
      "cost (6.1) %.6g (torque %.6g, jerk %.6g, time %.6g); regularisation %.6g (contact %.3g, "
      "posture %.3g, final posture %.3g)\n",
      c.paper(), c.torque, c.jerk, c.time, c.regularisation(), c.contact, c.posture,
      c.final_posture);
  if (!r.success) {
    std::fprintf(stderr, "mcpc plan: the solve failed (%s); constraints not met:\n",
                 r.status.c_str());
    for (const planner::Violation& v : r.worst)
      std::fprintf(
          stderr, "  %s, phase %d%s: %s, by %.3g (scaled)\n", v.info.family.c_str(), v.info.phase,
          v.info.interval >= 0 ? (", interval " + std::to_string(v.info.interval)).c_str() : "",
          v.info.what.c_str(), v.amount);
  }
  const std::string plot_script =
      (std::filesystem::path(MCPC_CONFIG_DIR).parent_path() / "scripts" / "plot_plan.py").string();
  const planner::PlanOutputs written =
      planner::write_plan_outputs(outcome.plan, planned, a.output, plot_script);
  std::printf("%s\n", written.summary.c_str());
#if defined(MCPC_HAVE_VIEWER)
  viewer::write_output_report(a.output, std::cerr);
#endif
  if (!r.success) return 1;
  return written.verified ? 0 : 1;
}

Action setup_plan(CLI::App& cli) {
  auto a = std::make_shared<PlanArguments>();
  cli.description(
      "Plans the scenario's contact sequence: base and joint B-splines, force shares and phase\n"
      "durations minimising eq. (6.1) with torque, friction, contact and swing constraints on\n"
      "every interval (taylor) or at the knots only (grid). Writes DIR/plan.json, DIR/plan.csv\n"
      "(200 Hz), DIR/plan_*.png and DIR/verification.json (the dense check at 1 kHz). Exits 1\n"
      "when the solve fails (naming the constraint family and phase not met) or the verifier\n"
      "finds a violation; a failed plan is written with success false.\n"
      "With --from PLAN.json --at T it plans instead the preview controller's window at scenario\n"
      "time T of that executed plan (the rest of the phase and the next --transitions boundaries,\n"
      "ending at rest), from the plan's state at T or from --state STATE.csv (mcpc sample's\n"
      "header and one row); its plan.json says which phases it covers and when it starts\n"
      "(docs/windows.md). A bad window (T outside the plan, a state that slides a contact) exits "
      "2.");
  define_options(cli, *a);
  return [a] { return plan(*a); };
}

}  // namespace

MCPC_REGISTER_CLI_COMMAND(plan, "plan", "plan a multi-contact motion (IPOPT over Taylor intervals)",
                          setup_plan);

}  // namespace mcpc::app
