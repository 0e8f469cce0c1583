// The preview controller (issue 24, docs/controller.md): every cycle, from the latest measured
// state, it predicts the state at t + δ (δ the expected solve time), builds the window of the next
// transitions there (planner::make_window), warm-starts it from the previous window's primal-dual
// solution shifted by the keys (planner::shift), solves it under a deadline (planner::plan_window),
// checks it (the truncation margins re-measured at the solution: every row must hold with its new
// margin; optionally the dense verifier as well) and hands the accepted window to the reference
// sampler as an ExecutablePlan whose motion time starts at the window's start.
//
// Motion time is scenario time: the offline plan starts at 0, a window plan at its
// start_time_s. Failure never interrupts the stream: a window that cannot be built, fails,
// misses its deadline or is refused by the check is dropped and counted; the executing plan goes
// on (each window ends at rest, so it can always be played to its end).
//
// Threads. cycle() runs on one non-real-time thread (it allocates, builds problems, solves);
// status() may be read from any thread. The ExecutablePlans handed to the sampler are owned here
// and kept until the sampler has moved past them (ReferenceSampler::Counters::executing_plan_id).
#pragma once

#include <cstdint>
#include <deque>
#include <functional>
#include <map>
#include <memory>
#include <mutex>
#include <string>
#include <utility>
#include <vector>

#include "mcpc/mpc/reference_sampler.hpp"
#include "mcpc/planner/ipopt_solver.hpp"
#include "mcpc/planner/motion_problem.hpp"
#include "mcpc/planner/online_solver.hpp"
#include "mcpc/planner/plan.hpp"
#include "mcpc/planner/problem_cache.hpp"
#include "mcpc/planner/scenario.hpp"
#include "mcpc/planner/shift.hpp"
#include "mcpc/planner/state.hpp"
#include "mcpc/planner/window.hpp"

namespace mcpc::mpc {

// The solver of the warm windows: IPOPT (planner::solve), or mcpc's own interior-point loop
// (planner::solve_online, docs/online_solver.md). IPOPT stays the cold and recovery solver either
// way: the first window (shifted from the offline solution), every window not warm-started, and a
// window the own solver fails are solved by IPOPT (the last within what is left of the deadline).
enum class WindowSolver : std::uint8_t { ipopt, own };
const char* to_string(WindowSolver solver);

struct ControllerConfig {
  double cycle_s = 0.1;      // the replanning period (10 Hz); informative for the caller's loop
  double lookahead_s = 0.1;  // δ: the new plan takes over at t + δ (the expected solve time)
  // The share of the measured joint error (position and velocity) added to the prediction. 1: the
  // issue's prediction. On position-servoed joints the error is mostly the PD servos' lag, and a
  // window started from it steps the reference by it at the switch: on the mock robot, 0.02 rad
  // in one 5 ms period on top of the motion tripped the servo layer's step-rate limit
  // (docs/controller.md). The reference sampler's switch blend (SamplerConfig::switch_blend_s)
  // fades that step out; `mcpc run` uses 1 with a 0.1 s blend.
  double joint_error_gain = 1.0;
  // The executing plan's state at t + δ made consistent with its contacts before the measured
  // error is added (project_onto_contacts): a plan's stance soles move inside their tolerance ε
  // (on the weight shift's windows a stance sole turned at 0.23 rad/s at the lift-off), which is
  // not the robot's slide; the window's slide limit then judges the measured error's alone.
  bool consistent_prediction = true;
  // Wall time per solve (planner::SolveSettings::deadline_s); the window is dropped when it runs
  // out with no feasible iterate. ≤ 0: none.
  double deadline_s = 0.25;
  // The windows' options. The slide limit is raised from make_window's 0.05: a state predicted
  // along a plan inherits the plan's own contact motion within ε (on the weight shift's plan up to
  // 0.03 m/s and 0.09 rad/s of a stance sole), which the window's projection removes.
  planner::WindowOptions window = [] {
    planner::WindowOptions w;
    w.slide_limit = 0.2;
    return w;
  }();
  planner::ProblemOptions problem;
  // The window problems are kept by shape and re-used (planner::ProblemCache). With
  // carry_margins, a re-used problem keeps the truncation margins of its last window, interval by
  // interval, and the solve starts from them instead of measuring them at its start (the check
  // still re-measures them at the solution); without, every window measures its own at its start.
  bool carry_margins = false;
  // The solver's settings for every window (its deadline is deadline_s above). A warm solve takes
  // its first acceptable iterate (warm_acceptable_iterations): the window is checked after.
  planner::SolveSettings solve;
  int warm_acceptable_iterations = 1;
  WindowSolver solver = WindowSolver::ipopt;
  // The own solver's settings (with `solver = own`): its deadline is deadline_s, its
  // acceptable_iterations warm_acceptable_iterations, its start margins as `solve`'s, its Hessian
  // the one `solve` or the scenario names (Gauss–Newton where that is L-BFGS).
  planner::OnlineSettings own;
  // false: every window from the executing plan's values with IPOPT's default initialisation and
  // no multipliers (the bench's cold arm).
  bool warm = true;
  // The check: a row may break its bound, re-measured at the solution, by at most this (scaled
  // row units, as SolveSettings::acceptable_violation).
  double check_tolerance = 1e-6;
  // A solution the check refuses is solved again (warm from itself, with the margins the check
  // measured at it: one more margin round) up to this many times, within the deadline.
  int check_resolves = 1;
  // Debug: the dense verifier (planner::verify_plan, 1 kHz) on every window the check accepted;
  // a failing window is refused.
  bool verify = false;
  // The robot's joints in the sampler's order (ExecutablePlan); empty: the model's joint order.
  std::vector<std::string> robot_joints;
  // A test hook: called with every window after it is built, before its problem (may change it,
  // e.g. move a placement out of reach).
  std::function<void(planner::Window&)> window_hook;
  // The motion time now (a run's clock), when set: a window whose start has passed by the time it
  // is checked is dropped as a deadline miss instead of handed over late.
  std::function<double()> motion_clock;
};

enum class CycleOutcome : std::uint8_t {
  accepted,   // solved, checked, handed over
  failed,     // the solver ended without a feasible point (or the window could not be built)
  deadline,   // the deadline stopped the solver at an infeasible iterate
  refused,    // solved (its word), but the check refused it
  no_window,  // nothing left to plan: t + δ is within the executing plan's last 60 ms
};
const char* to_string(CycleOutcome outcome);

enum class ControllerMode : std::uint8_t {
  idle = 0,        // no cycle yet: the offline plan executes
  replanning = 1,  // the last cycle's window was accepted
  degraded = 2,    // the last cycle's window was dropped: the executing plan goes on
  finished = 3,    // the executing plan is in its end: no window is left to plan
};
const char* to_string(ControllerMode mode);

// Where one cycle's time went (milliseconds, wall clock).
struct CycleTimes {
  double build_ms = 0.0;      // prediction, window, problem (and its Jacobian structure), shift
  double solve_ms = 0.0;      // plan_window: IPOPT and the NLP's evaluation
  double intervals_ms = 0.0;  // of the solve: the interval evaluations
  double ipopt_ms = 0.0;      // of the solve: inside IPOPT (KKT factorisations, line search)
  double own_ms = 0.0;        // of the solve: inside the own solver (KKT, line search, the rest)
  double kkt_ms = 0.0;        // of own_ms: its KKT assembly, factorisations and solves
  double check_ms = 0.0;      // margins re-measured, rows compared
  double verify_ms = 0.0;     // the dense verifier (config.verify)
  double total_ms = 0.0;      // the whole cycle
};

struct CycleReport {
  CycleOutcome outcome = CycleOutcome::no_window;
  double t_s = 0.0;             // the measured state's time
  double window_start_s = 0.0;  // where the window starts (t + δ, or the next phase boundary)
  int first_phase = -1, phase_count = 0;
  bool at_boundary = false;
  bool shape_changed = false;   // first phase, at-boundary or phase count differ from the last
  bool problem_reused = false;  // the window's problem was a kept one of its shape, rebased
  bool warm_started = false;    // a previous solution was shifted onto it
  planner::ShiftReport shift;
  int iterations = 0;         // every solve of the cycle (Newton steps, either solver)
  int own_iterations = 0;     // of those, the own solver's
  std::string solver;         // "ipopt", "own", or "own, then ipopt" (the recovery)
  double mu = 0.0;            // the own solver's barrier parameter at the end of the cycle
  int check_resolves = 0;     // solves again after a refused check
  std::string status;         // the solver's, or the reason the window was dropped
  double worst_margin = 0.0;  // check: min over rows of the distance to the re-measured bounds
  bool verified = false;      // config.verify ran and passed
  std::uint64_t plan_id = 0;  // the executing plan's id after the cycle
  CycleTimes times;
};

struct ControllerStatus {
  ControllerMode mode = ControllerMode::idle;
  std::uint64_t plan_id = 0;     // the plan the controller last handed over (1: the offline)
  double last_replan_t_s = 0.0;  // the last cycle's measured time
  int last_iterations = 0;
  double last_duration_ms = 0.0;
  double last_worst_margin = 0.0;
  // Per outcome (disjoint): accepted, failed, refused by the check, dropped at the deadline (no
  // feasible iterate, or ready after its start: deadline_misses); and the solves the deadline
  // stopped at all (accepted ones included).
  std::uint64_t cycles = 0, accepted = 0, failed = 0, refused = 0, deadline_misses = 0;
  std::uint64_t deadline_stops = 0;
  CycleOutcome last_outcome = CycleOutcome::no_window;  // of the last cycle
  std::int64_t last_replan_end_ns = 0;                  // system clock, when it ended
  std::string last_fault;                               // the last dropped window's reason
};

class PreviewController {
 public:
  // `full`: the scenario (not a cut) and `offline` its plan, the first executing plan (id 1,
  // motion time 0). `offline_solution` (optional): its primal-dual solution, which the first
  // window is warm-started from (shifted by the keys onto it, as every later window from the one
  // before). `sampler` (optional) receives every accepted window; the offline plan is handed to
  // it by the caller (offline_executable()). Throws std::invalid_argument for a cut scenario or a
  // plan that does not fit it.
  PreviewController(const planner::Scenario& full, planner::Plan offline, ControllerConfig config,
                    const planner::WarmStart* offline_solution = nullptr,
                    ReferenceSampler* sampler = nullptr);
  ~PreviewController();
  PreviewController(const PreviewController&) = delete;
  PreviewController& operator=(const PreviewController&) = delete;

  // One replanning cycle from the state measured at motion (scenario) time t_s. Never throws for
  // a window it cannot solve; the report says what happened (valid until the next cycle).
  const CycleReport& cycle(const planner::State& measured, double t_s);

  ControllerStatus status() const;
  // The sampler that receives the accepted windows, when it exists only after construction (a
  // run session creates it); between cycles only.
  void attach(ReferenceSampler* sampler) { sampler_ = sampler; }
  const ControllerConfig& config() const { return config_; }
  ControllerConfig& config() { return config_; }

  // The offline plan as the sampler takes it (id 1, start 0).
  ExecutablePlan& offline_executable();
  // The executing plan as the controller knows it: the last accepted (the offline one before).
  const planner::Plan& executing_plan() const;
  const planner::Scenario& executing_scenario() const;
  // The plan the robot executes at motion time t (the last accepted one whose start is at or
  // before t; the offline plan before any): an accepted window starts at its cycle's t + δ, and
  // until then the one before it runs. The plan a robot's state at t follows, which the
  // controller measures the error against. Valid for t at or after the last cycle's t.
  const planner::Plan& executing_plan_at(double t_s) const;
  const planner::Scenario& executing_scenario_at(double t_s) const;
  // The last window built (valid after a cycle that built one) and the problem it was solved on.
  const planner::Window* last_window() const;

  // Builds the problems of the window shapes along the offline plan before a run (a window inside
  // every phase and at every boundary, two of each shape), each with its solver session's IPOPT
  // application and KKT analysis (one IPOPT iteration from the window's guess): cycles then
  // re-use them (planner::ProblemCache) instead of building. Returns the problems built.
  // Optional: a shape met first in a cycle is built there.
  int prepare_windows();
  // The window problems kept by shape (built on first use with config().problem).
  planner::ProblemCache& problems();
  // The solver session of a kept problem (IPOPT's application and the KKT analyses kept between
  // its solves), created on first use.
  planner::SolverSession& session_of(const planner::MotionProblem& problem);
  // Over every session: the KKT structures IPOPT had analysed, and how many a kept analysis
  // answered.
  std::pair<int, int> kkt_analyses() const;

  // The state the controller predicts at t + δ from the state measured at t (the prediction of
  // cycle(); docs/controller.md).
  planner::State predict(const planner::State& measured, double t_s, double lookahead_s);

 private:
  struct Execution;
  Execution& executing();
  const Execution& executing() const;
  const Execution& executing_at(double t_s) const;
  void drop(CycleOutcome outcome, std::string reason);
  void retire_old_executions();
  void publish_status();

  const planner::Scenario& full_;
  planner::Plan offline_;
  ControllerConfig config_;
  ReferenceSampler* sampler_;
  std::vector<std::string> robot_joints_;
  std::unique_ptr<planner::ProblemCache> problems_;
  std::map<const planner::MotionProblem*, std::unique_ptr<planner::SolverSession>> sessions_;
  std::unique_ptr<Execution> offline_exec_;
  std::deque<std::unique_ptr<Execution>> executions_;  // accepted windows; back: executing
  std::unique_ptr<Execution> last_attempt_;            // the last cycle's window when dropped
  std::uint64_t next_id_ = 2;
  planner::OnlineMemory own_memory_;  // the own solver's μ, carried from cycle to cycle
  int last_shape_first_ = -1, last_shape_count_ = -1;
  bool last_shape_boundary_ = false;
  CycleReport report_;
  mutable std::mutex status_mutex_;
  ControllerStatus status_;
};

// The controller's check of a solution z of `problem`: the truncation margins re-measured at z
// (MotionProblem::update_margins, uncapped; the problem keeps them), then every row and variable
// against its bounds. `violation`: the largest amount a row or variable is outside (scaled
// units); `worst_margin`: the smallest distance of an inequality row to its bounds (negative:
// outside); `tightest`: that row. Not evaluable (the dynamics singular at z): `evaluable` false.
struct SolutionCheck {
  bool evaluable = true;
  bool passed = false;
  double violation = 0.0;
  double worst_margin = 0.0;
  int tightest = -1;
};
SolutionCheck check_solution(planner::MotionProblem& problem, const Eigen::VectorXd& z,
                             double tolerance);

// The executing window plan `plan` (of the cut `scenario`) with the offline plan's phases after
// its last appended, as one window plan of the cut up to the scenario's end: what make_window
// needs when the window of a later phase reaches beyond the executing window (the shifted tail
// comes from the offline plan). A whole plan, or a window reaching the end, is returned as it is.
struct ExtendedPlan {
  planner::Plan plan;
  planner::Scenario scenario;
};
ExtendedPlan extend_with_offline(const planner::Plan& plan, const planner::Scenario& scenario,
                                 const planner::Plan& offline, const planner::Scenario& full);

}  // namespace mcpc::mpc
