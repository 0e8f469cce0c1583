#include "mcpc/mpc/preview_controller.hpp"

#include "mcpc/mpc/tracking_error.hpp"

#include <Eigen/Geometry>
#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <utility>

#include "mcpc/planner/plan_window.hpp"
#include "mcpc/planner/sampler.hpp"
#include "mcpc/planner/verify.hpp"
#include "mcpc/planner/window_cut.hpp"
#include "mcpc/rt/clock.hpp"

namespace mcpc::mpc {

using Clock = std::chrono::steady_clock;

namespace {

double ms_since(Clock::time_point start) {
  return std::chrono::duration<double, std::milli>(Clock::now() - start).count();
}

}  // namespace

const char* to_string(CycleOutcome outcome) {
  switch (outcome) {
    case CycleOutcome::accepted:
      return "accepted";
    case CycleOutcome::failed:
      return "failed";
    case CycleOutcome::deadline:
      return "deadline";
    case CycleOutcome::refused:
      return "refused";
    case CycleOutcome::no_window:
      return "no_window";
  }
  return "unknown";
}

const char* to_string(WindowSolver solver) {
  return solver == WindowSolver::own ? "own" : "ipopt";
}

const char* to_string(ControllerMode mode) {
  switch (mode) {
    case ControllerMode::idle:
      return "idle";
    case ControllerMode::replanning:
      return "replanning";
    case ControllerMode::degraded:
      return "degraded";
    case ControllerMode::finished:
      return "finished";
  }
  return "unknown";
}

// A plan the controller executes or tried to: the window (owning the cut scenario the problem,
// the plan and the samplers refer to; none for the offline plan), its problem and primal-dual
// solution (what the next window is shifted from), the plan, a sampler for the predictions, and
// the ExecutablePlan handed to the reference sampler.
struct PreviewController::Execution {
  std::unique_ptr<planner::Window> window;
  const planner::Scenario* scenario = nullptr;
  std::shared_ptr<planner::MotionProblem> problem;  // the controller's ProblemCache's, or its own
  planner::WarmStart solution;
  planner::Plan plan;
  double start_s = 0.0;
  std::uint64_t id = 0;
  std::unique_ptr<planner::PlanSampler> sampler;
  std::unique_ptr<ExecutablePlan> executable;
};

ExtendedPlan extend_with_offline(const planner::Plan& plan, const planner::Scenario& scenario,
                                 const planner::Plan& offline, const planner::Scenario& full) {
  const int P = static_cast<int>(full.phases.size());
  if (!plan.window.active || plan.window.first_phase + static_cast<int>(plan.phases.size()) >= P)
    return ExtendedPlan{plan, scenario};
  if (offline.phases.size() != full.phases.size())
    throw std::invalid_argument("extend_with_offline: the offline plan has " +
                                std::to_string(offline.phases.size()) + " phases, the scenario " +
                                std::to_string(P));
  // Placement poses (the full scenario's indices): the offline plan's, the window's where it has
  // them (its made placements are where it put them).
  std::vector<Eigen::Matrix<double, 6, 1>> poses = offline.placements;
  for (std::size_t i = 0; i < plan.placements.size(); ++i)
    poses[static_cast<std::size_t>(scenario.cut.source_placements[i])] = plan.placements[i];
  planner::CutRequest request;
  request.first_phase = plan.window.first_phase;
  request.phase_count = P - plan.window.first_phase;
  request.elapsed_s = plan.window.elapsed_s;
  request.start_time_s = plan.window.start_time_s;
  request.x = plan.window.x;
  request.dx = plan.window.dx;
  request.ddx = plan.window.ddx;
  ExtendedPlan out{plan, planner::cut_scenario(full, request, poses)};
  for (int k = plan.window.first_phase + static_cast<int>(plan.phases.size()); k < P; ++k)
    out.plan.phases.push_back(offline.phases[static_cast<std::size_t>(k)]);
  out.plan.window.phase_count = request.phase_count;
  out.plan.placements.clear();
  for (const int source : out.scenario.cut.source_placements)
    out.plan.placements.push_back(poses[static_cast<std::size_t>(source)]);
  planner::check_plan(out.plan, out.scenario, "extend_with_offline");
  return out;
}

SolutionCheck check_solution(planner::MotionProblem& problem, const Eigen::VectorXd& z,
                             double tolerance) {
  const int n = problem.variable_count(), m = problem.constraint_count();
  Eigen::VectorXd zl(n), zu(n), gl(m), gu(m), g(m);
  static_cast<void>(problem.update_margins(z.data(), false));
  problem.bounds(zl.data(), zu.data(), gl.data(), gu.data());
  SolutionCheck check;
  if (!problem.constraints(z.data(), g.data())) {
    check.evaluable = false;
    return check;
  }
  check.worst_margin = std::numeric_limits<double>::infinity();
  for (int i = 0; i < m; ++i) {
    check.violation = std::max({check.violation, gl(i) - g(i), g(i) - gu(i)});
    if (gl(i) < gu(i)) {
      const double margin = std::min(g(i) - gl(i), gu(i) - g(i));
      if (margin < check.worst_margin) {
        check.worst_margin = margin;
        check.tightest = i;
      }
    }
  }
  for (int i = 0; i < n; ++i)
    check.violation = std::max({check.violation, zl(i) - z(i), z(i) - zu(i)});
  check.passed = check.violation <= tolerance;
  return check;
}

PreviewController::PreviewController(const planner::Scenario& full, planner::Plan offline,
                                     ControllerConfig config,
                                     const planner::WarmStart* offline_solution,
                                     ReferenceSampler* sampler)
    : full_(full), offline_(std::move(offline)), config_(std::move(config)), sampler_(sampler) {
  if (full_.cut.active)
    throw std::invalid_argument("preview controller: the scenario must be a whole one, not a cut");
  if (offline_.window.active)
    throw std::invalid_argument("preview controller: the offline plan is a window's plan");
  robot_joints_ =
      config_.robot_joints.empty() ? full_.robot.model.joint_names() : config_.robot_joints;
  offline_exec_ = std::make_unique<Execution>();
  offline_exec_->scenario = &full_;
  offline_exec_->plan = offline_;
  offline_exec_->id = 1;
  try {
    offline_exec_->sampler = std::make_unique<planner::PlanSampler>(offline_exec_->plan, full_);
    offline_exec_->executable =
        std::make_unique<ExecutablePlan>(offline_, full_, 1, 0.0, robot_joints_);
  } catch (const std::runtime_error& e) {
    throw std::invalid_argument(std::string("preview controller: the offline plan: ") + e.what());
  }
  if (offline_solution && offline_solution->valid()) {
    offline_exec_->problem = planner::MotionProblem::create(full_, config_.problem);
    if (offline_solution->z.size() != offline_exec_->problem->variable_count())
      throw std::invalid_argument("preview controller: the offline solution has " +
                                  std::to_string(offline_solution->z.size()) +
                                  " variables, the scenario's problem " +
                                  std::to_string(offline_exec_->problem->variable_count()));
    offline_exec_->solution = *offline_solution;
  }
  status_.plan_id = 1;
}

PreviewController::~PreviewController() = default;

planner::SolverSession& PreviewController::session_of(const planner::MotionProblem& problem) {
  std::unique_ptr<planner::SolverSession>& session = sessions_[&problem];
  if (!session) session = std::make_unique<planner::SolverSession>();
  return *session;
}

std::pair<int, int> PreviewController::kkt_analyses() const {
  std::pair<int, int> counts{0, 0};
  for (const auto& [problem, session] : sessions_) {
    counts.first += session->kkt_analyses();
    counts.second += session->kkt_reused();
  }
  return counts;
}

planner::ProblemCache& PreviewController::problems() {
  if (!problems_)
    problems_ = std::make_unique<planner::ProblemCache>(config_.problem, config_.carry_margins);
  return *problems_;
}

int PreviewController::prepare_windows() {
  // Along the offline plan: a window inside every phase (its middle) and at every boundary (the
  // phase's start); two problems of each shape, the executing window's and the candidate's. Each
  // new problem takes one IPOPT iteration from the window's guess in its session, as a cycle
  // would solve it: IPOPT's application and the KKT solver's analysis of the problem's structure
  // are then made before the run too.
  const long before = problems().counts().built;
  const auto analyse = [&](planner::MotionProblem& problem, const planner::Window& window) {
    planner::SolveSettings s = config_.solve;
    s.max_iterations = 1;
    s.max_margin_rounds = 1;
    s.deadline_s = 0.0;
    s.progress = nullptr;
    s.margin_round = nullptr;
    static_cast<void>(planner::plan_window(window, problem, s, nullptr, &session_of(problem)));
  };
  std::vector<double> times;
  double t = 0.0;
  for (const planner::PlanPhase& phase : offline_.phases) {
    times.push_back(t + 0.5 * phase.duration_s);
    if (t > 0.0) times.push_back(t);
    t += phase.duration_s;
  }
  for (const double at : times) {
    try {
      const planner::Window window =
          planner::make_window(full_, offline_, full_, at, nullptr, config_.window);
      std::shared_ptr<planner::MotionProblem> held[2];
      for (std::shared_ptr<planner::MotionProblem>& problem : held) {
        const long built = problems().counts().built;
        problem = problems().acquire(window.scenario);
        if (problems().counts().built > built) analyse(*problem, window);
      }
    } catch (const std::invalid_argument&) {
      // No window there (the plan's end): nothing to prepare.
    }
  }
  return static_cast<int>(problems().counts().built - before);
}

ExecutablePlan& PreviewController::offline_executable() {
  return *offline_exec_->executable;
}

PreviewController::Execution& PreviewController::executing() {
  return executions_.empty() ? *offline_exec_ : *executions_.back();
}
const PreviewController::Execution& PreviewController::executing() const {
  return executions_.empty() ? *offline_exec_ : *executions_.back();
}
const PreviewController::Execution& PreviewController::executing_at(double t_s) const {
  for (auto it = executions_.rbegin(); it != executions_.rend(); ++it)
    if ((*it)->start_s <= t_s + 1e-9) return **it;
  return *offline_exec_;
}
const planner::Plan& PreviewController::executing_plan_at(double t_s) const {
  return executing_at(t_s).plan;
}
const planner::Scenario& PreviewController::executing_scenario_at(double t_s) const {
  return *executing_at(t_s).scenario;
}
const planner::Plan& PreviewController::executing_plan() const {
  return executing().plan;
}
const planner::Scenario& PreviewController::executing_scenario() const {
  return *executing().scenario;
}

const planner::Window* PreviewController::last_window() const {
  if (last_attempt_) return last_attempt_->window.get();
  if (!executions_.empty()) return executions_.back()->window.get();
  return nullptr;
}

ControllerStatus PreviewController::status() const {
  const std::lock_guard<std::mutex> lock(status_mutex_);
  return status_;
}

// Joints: the executing plan at t + δ plus the joint error measured at t (positions and
// velocities). Base: the executing plan's at t + δ plus the measured base error at t, the
// position and velocity errors added, the orientation error (world frame) composed, the twist
// error held. The window then puts the stance contacts where this state's kinematics has them
// and projects away a small slide (docs/windows.md). Joints are kept inside their limits.
planner::State PreviewController::predict(const planner::State& measured, double t_s,
                                          double lookahead_s) {
  // The error is measured against the plan the robot executes at t: the last accepted window may
  // start later (at the t + δ of the cycle that planned it) and the sampler runs the one before
  // until then. The prediction follows the last accepted one, which executes at t + δ.
  const Execution& then = executing_at(t_s);
  // Both plan states made consistent with their contacts (consistent_prediction): a robot whose
  // soles are still measures the plan's velocities without the plan's own sole motion inside ε;
  // against the plan's raw state that motion would come back, negated, in the error.
  const planner::PlanSample& now_sample = then.sampler->sample(t_s - then.start_s);
  planner::State now = planner::state_from_sample(now_sample);
  // Only a slide beyond what a window keeps as it is (WindowOptions::slide_kept_*): below, the
  // plan's own state starts the window unchanged (its first sample is the plan's).
  const auto make_consistent = [&](const planner::Scenario& scenario, int phase,
                                   planner::State& state) {
    if (!config_.consistent_prediction) return;
    const ContactSlide slide = stance_slide(scenario, phase, state);
    if (slide.mps > config_.window.slide_kept_mps || slide.rad_s > config_.window.slide_kept_rad_s)
      project_onto_contacts(scenario, phase, state);
  };
  make_consistent(*then.scenario, now_sample.phase, now);
  const Eigen::VectorXd q_now = now.q, v_now = now.v;
  const model::BaseState base_now = now.base;
  Execution& ex = executing();
  planner::PlanSampler& sampler = *ex.sampler;
  const planner::PlanSample& ahead = sampler.sample(t_s + lookahead_s - ex.start_s);
  planner::State p = planner::state_from_sample(ahead);
  p.t_s = t_s + lookahead_s;
  p.has_accelerations = false;
  make_consistent(*ex.scenario, ahead.phase, p);
  p.q += config_.joint_error_gain * (measured.q - q_now);
  p.v += config_.joint_error_gain * (measured.v - v_now);
  p.base.p += measured.base.p - base_now.p;
  p.base.R = measured.base.R * base_now.R.transpose() * p.base.R;
  p.base.v += measured.base.v - base_now.v;
  p.base.w += measured.base.w - base_now.w;
  const model::Model& model = full_.robot.model;
  for (int j = 0; j < full_.joint_count(); ++j) {
    const model::JointLimits& lim = model.limits[static_cast<std::size_t>(j)];
    const double inside = 1e-6;
    p.q(j) = std::clamp(p.q(j), lim.position_min + inside, lim.position_max - inside);
    p.v(j) = std::clamp(p.v(j), -lim.velocity_max, lim.velocity_max);
  }
  return p;
}

void PreviewController::drop(CycleOutcome outcome, std::string reason) {
  report_.outcome = outcome;
  if (report_.status.empty() || outcome == CycleOutcome::refused ||
      outcome == CycleOutcome::no_window)
    report_.status = reason;
  const std::lock_guard<std::mutex> lock(status_mutex_);
  status_.last_fault = std::move(reason);
  switch (outcome) {
    case CycleOutcome::failed:
      ++status_.failed;
      break;
    case CycleOutcome::refused:
      ++status_.refused;
      break;
    case CycleOutcome::deadline:
      ++status_.deadline_misses;
      break;
    default:
      break;
  }
  status_.mode =
      outcome == CycleOutcome::no_window ? ControllerMode::finished : ControllerMode::degraded;
}

void PreviewController::retire_old_executions() {
  // Only the executing window's problem and solution are needed (the next shift starts there).
  for (std::size_t i = 0; i + 1 < executions_.size(); ++i) {
    executions_[i]->problem.reset();
    executions_[i]->solution = planner::WarmStart{};
  }
  // The sampler may still hold a plan handed over before the one it executes now: a plan is
  // released once the sampler executes a later one (ids increase). Without a sampler, once a
  // later plan has started by the cycle's t (the next cycle measures against the plan executing
  // at its t, executing_at: a window accepted now starts only at t + δ).
  if (sampler_) {
    const std::uint64_t executing_id = sampler_->counters().executing_plan_id;
    while (executions_.size() > 1 && executions_.front()->id < executing_id)
      executions_.pop_front();
  } else {
    while (executions_.size() > 1 && executions_[1]->start_s <= report_.t_s + 1e-9)
      executions_.pop_front();
  }
}

void PreviewController::publish_status() {
  const std::lock_guard<std::mutex> lock(status_mutex_);
  ++status_.cycles;
  status_.last_replan_t_s = report_.t_s;
  status_.last_iterations = report_.iterations;
  status_.last_duration_ms = report_.times.total_ms;
  status_.last_worst_margin = report_.worst_margin;
  status_.plan_id = report_.plan_id;
  status_.last_outcome = report_.outcome;
  status_.last_replan_end_ns = rt::system_ns();
}

const CycleReport& PreviewController::cycle(const planner::State& measured, double t_s) {
  const Clock::time_point start = Clock::now();
  report_ = CycleReport{};
  report_.t_s = t_s;
  last_attempt_.reset();
  const auto finish = [&]() -> const CycleReport& {
    report_.plan_id = executing().id;
    report_.times.total_ms = ms_since(start);
    publish_status();
    return report_;
  };
  Execution& ex = executing();
  const double t_start = t_s + config_.lookahead_s;
  if (t_start > ex.start_s + ex.plan.duration() - planner::kWindowMinimumRemainder) {
    drop(CycleOutcome::no_window, "the executing plan ends within " +
                                      std::to_string(planner::kWindowMinimumRemainder) +
                                      " s of t + lookahead: nothing left to plan");
    return finish();
  }

  auto candidate = std::make_unique<Execution>();
  planner::WarmStart warm;
  try {
    const planner::State predicted = predict(measured, t_s, config_.lookahead_s);
    const ExtendedPlan extended = extend_with_offline(ex.plan, *ex.scenario, offline_, full_);
    candidate->window = std::make_unique<planner::Window>(planner::make_window(
        full_, extended.plan, extended.scenario, t_start, &predicted, config_.window));
    if (config_.window_hook) config_.window_hook(*candidate->window);
    planner::Window& window = *candidate->window;
    candidate->scenario = &window.scenario;
    report_.window_start_s = window.start_time_s;
    report_.first_phase = window.first_phase;
    report_.phase_count = window.phase_count;
    report_.at_boundary = window.at_boundary;
    report_.shape_changed = window.first_phase != last_shape_first_ ||
                            window.phase_count != last_shape_count_ ||
                            window.at_boundary != last_shape_boundary_;
    last_shape_first_ = window.first_phase;
    last_shape_count_ = window.phase_count;
    last_shape_boundary_ = window.at_boundary;
    const long rebased = problems().counts().rebased;
    candidate->problem = problems().acquire(window.scenario);
    report_.problem_reused = problems().counts().rebased > rebased;
    if (config_.warm && ex.problem && ex.solution.valid()) {
      warm = planner::shift(ex.solution, *ex.problem, *candidate->problem,
                            candidate->problem->variables(window.guess), &report_.shift);
      report_.warm_started = true;
    }
  } catch (const std::exception& e) {
    report_.times.build_ms = ms_since(start);
    drop(CycleOutcome::failed, std::string("window not built: ") + e.what());
    last_attempt_ = std::move(candidate);
    return finish();
  }
  report_.times.build_ms = ms_since(start);

  planner::SolveSettings settings = config_.solve;
  settings.deadline_s = std::max(0.0, config_.deadline_s);
  if (report_.warm_started) settings.acceptable_iterations = config_.warm_acceptable_iterations;
  // A re-used problem's carried margins stand in for the start's measurement.
  if (config_.carry_margins && report_.problem_reused) settings.measure_start_margins = false;
  planner::Window& window = *candidate->window;
  planner::MotionProblem& problem = *candidate->problem;
  planner::PlanningOutcome outcome;
  const Clock::time_point solve_start = Clock::now();
  double check_ms = 0.0;
  // One solve, by the own solver or IPOPT, its figures added to the report.
  const auto run = [&](bool own, const planner::WarmStart* start_point) {
    if (own) {
      planner::OnlineSettings o = config_.own;
      o.deadline_s = settings.deadline_s;
      o.acceptable_iterations = config_.warm_acceptable_iterations;
      o.measure_start_margins = settings.measure_start_margins;
      o.objective_scaling = settings.objective_scaling;
      const planner::Hessian h = settings.hessian.value_or(window.scenario.hessian);
      o.hessian = h == planner::Hessian::limited_memory ? planner::Hessian::gauss_newton : h;
      planner::OnlineReport own_report;
      outcome = planner::solve_online_to_plan(problem, problem.variables(window.guess), o,
                                              start_point, &own_memory_, &own_report);
      report_.own_iterations += outcome.result.iterations;
      report_.times.own_ms += 1e3 * outcome.result.solver_seconds;
      report_.times.kkt_ms += 1e3 * own_report.kkt_seconds;
      report_.mu = own_memory_.mu;
    } else {
      outcome = planner::plan_window(window, problem, settings, start_point, &session_of(problem));
      report_.times.ipopt_ms += 1e3 * outcome.result.solver_seconds;
    }
    report_.times.intervals_ms += 1e3 * outcome.result.times.intervals;
    report_.iterations += outcome.result.iterations;
    report_.status = outcome.result.status;
    if (outcome.result.deadline) {
      const std::lock_guard<std::mutex> lock(status_mutex_);
      ++status_.deadline_stops;
    }
  };
  // What is left of the cycle's deadline (each solve's deadline counts from its own start).
  const double deadline_s = settings.deadline_s;
  const auto time_left_s = [&] {
    return deadline_s > 0.0 ? deadline_s - 1e-3 * ms_since(solve_start)
                            : std::numeric_limits<double>::infinity();
  };
  // The own solver for the warm windows after the first (IPOPT solves the first, shifted from
  // the offline solution, and every cold one).
  bool use_own =
      config_.solver == WindowSolver::own && report_.warm_started && !executions_.empty();
  report_.solver = use_own ? "own" : "ipopt";
  // Solve, check; a refused solution is solved again from itself with the margins the check
  // measured there (the problem keeps them), config_.check_resolves times within the deadline.
  for (int round = 0;; ++round) {
    const planner::WarmStart from =
        round == 0 ? warm : outcome.result.solution;  // a copy: outcome is overwritten
    const planner::WarmStart* start_point = round > 0 || report_.warm_started ? &from : nullptr;
    try {
      run(use_own, start_point);
      // The own solver failed: IPOPT from the same start, within what is left of the deadline.
      if (use_own && !outcome.result.success && time_left_s() > 0.0) {
        if (deadline_s > 0.0) settings.deadline_s = time_left_s();
        use_own = false;
        report_.solver = "own, then ipopt";
        run(false, start_point);
      }
    } catch (const std::exception& e) {
      report_.times.solve_ms = ms_since(solve_start) - check_ms;
      drop(CycleOutcome::failed, std::string("solve: ") + e.what());
      last_attempt_ = std::move(candidate);
      return finish();
    }
    const planner::SolveResult& result = outcome.result;
    if (!result.success || !result.solution.valid()) {
      report_.times.solve_ms = ms_since(solve_start) - check_ms;
      drop(result.deadline ? CycleOutcome::deadline : CycleOutcome::failed,
           "solver: " + result.status);
      last_attempt_ = std::move(candidate);
      return finish();
    }
    // The check: the truncation margins re-measured at the solution, every row within its new
    // bounds (the solver's word is not enough: its rows held the margins of the solve's start).
    const Clock::time_point check_start = Clock::now();
    const SolutionCheck check = check_solution(problem, result.solution.z, config_.check_tolerance);
    check_ms += ms_since(check_start);
    report_.worst_margin = check.worst_margin;
    report_.times.check_ms = check_ms;
    if (check.passed) break;
    const double left_s = time_left_s();
    if (check.evaluable && round < config_.check_resolves && left_s > 0.0) {
      ++report_.check_resolves;
      if (deadline_s > 0.0) settings.deadline_s = left_s;
      settings.measure_start_margins = false;
      settings.acceptable_iterations = config_.warm_acceptable_iterations;
      continue;
    }
    report_.times.solve_ms = ms_since(solve_start) - check_ms;
    if (!check.evaluable) {
      drop(CycleOutcome::refused, "check: the dynamics cannot be evaluated at the solution");
    } else {
      std::string where;
      if (check.tightest >= 0) {
        const planner::ConstraintInfo info = problem.describe(check.tightest);
        where = " (tightest row: " + info.family + ", phase " + std::to_string(info.phase) +
                ", interval " + std::to_string(info.interval) + ", " + info.what + ")";
      }
      drop(CycleOutcome::refused, "check: a row breaks its re-measured bound by " +
                                      std::to_string(check.violation) + where);
    }
    last_attempt_ = std::move(candidate);
    return finish();
  }
  report_.times.solve_ms = ms_since(solve_start) - check_ms;
  const planner::SolveResult& result = outcome.result;
  if (config_.verify) {
    const Clock::time_point verify_start = Clock::now();
    std::string refusal;
    try {
      const planner::VerificationReport verification =
          planner::verify_plan(outcome.plan, window.scenario, 1000.0);
      if (!verification.passed)
        refusal = "verify: " + planner::format_report(verification, window.scenario);
    } catch (const std::exception& e) {
      refusal = std::string("verify: ") + e.what();
    }
    report_.times.verify_ms = ms_since(verify_start);
    if (!refusal.empty()) {
      drop(CycleOutcome::refused, std::move(refusal));
      last_attempt_ = std::move(candidate);
      return finish();
    }
    report_.verified = true;
  }
  if (config_.motion_clock && config_.motion_clock() > window.start_time_s) {
    drop(CycleOutcome::deadline, "late: the window's start passed before it was checked");
    last_attempt_ = std::move(candidate);
    return finish();
  }

  candidate->plan = std::move(outcome.plan);
  candidate->solution = result.solution;
  candidate->start_s = window.start_time_s;
  candidate->id = next_id_++;
  try {
    candidate->sampler = std::make_unique<planner::PlanSampler>(candidate->plan, window.scenario);
    candidate->executable = std::make_unique<ExecutablePlan>(
        candidate->plan, window.scenario, candidate->id, candidate->start_s, robot_joints_);
  } catch (const std::exception& e) {
    drop(CycleOutcome::refused, std::string("hand-over: ") + e.what());
    last_attempt_ = std::move(candidate);
    return finish();
  }
  if (sampler_ && !sampler_->hand_over(*candidate->executable)) {
    drop(CycleOutcome::refused, "hand-over: the sampler refused the plan (its joints)");
    last_attempt_ = std::move(candidate);
    return finish();
  }
  executions_.push_back(std::move(candidate));
  retire_old_executions();
  report_.outcome = CycleOutcome::accepted;
  {
    const std::lock_guard<std::mutex> lock(status_mutex_);
    ++status_.accepted;
    status_.mode = ControllerMode::replanning;
  }
  return finish();
}

}  // namespace mcpc::mpc
