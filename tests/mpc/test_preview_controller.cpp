// The preview controller (mpc/preview_controller.hpp, docs/controller.md) along the weight shift:
// cycles from the executing plan's own states and from perturbed ones (the tracking-error model of
// tracking_error.hpp), every accepted window checked again with the dense verifier, warm against
// cold on the same windows, a window made unsolvable mid-run (a placement out of reach) dropped
// and counted while the executing plan stays in force, and the recovery after it. The tail of a
// window from the offline plan (extend_with_offline) on the walk's quasi-static guess.
#include <gtest/gtest.h>

#include <Eigen/Geometry>

#include <unistd.h>

#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <memory>
#include <random>
#include <string>
#include <thread>
#include <vector>

#include "mcpc/model/algorithms.hpp"
#include "mcpc/mpc/preview_controller.hpp"
#include "mcpc/mpc/solution_file.hpp"
#include "mcpc/mpc/status_publisher.hpp"
#include "mcpc/mpc/tracking_error.hpp"
#include "mcpc/planner/initial_guess.hpp"
#include "mcpc/planner/plan_window.hpp"
#include "mcpc/planner/sampler.hpp"
#include "mcpc/planner/verify.hpp"
#include "solve_test_support.hpp"

namespace mcpc::mpc {
namespace {

using namespace mcpc::planner;

class WeightShiftController : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    full_ = new Scenario(planner::test::shipped_scenario("weight_shift"));
    offline_ = new PlanningOutcome(plan_scenario(*full_, ProblemOptions{}, SolveSettings{}));
    ASSERT_TRUE(offline_->result.success) << offline_->result.status;
    std::printf("offline plan: %s, %d iterations, %.2f s, phases %.3f s and %.3f s\n",
                offline_->result.status.c_str(), offline_->result.iterations,
                offline_->result.seconds, offline_->plan.phases[0].duration_s,
                offline_->plan.phases[1].duration_s);
  }
  static void TearDownTestSuite() {
    delete offline_;
    delete full_;
    offline_ = nullptr;
    full_ = nullptr;
  }
  // The controller's settings for these tests: a deadline a loaded 2-core machine meets (the
  // bench measures what the windows really take), the verifier on every accepted window.
  static ControllerConfig config() {
    ControllerConfig c;
    c.deadline_s = 4.0;
    c.verify = true;
    c.solve.max_iterations = 300;
    return c;
  }
  // The state the robot measures at t: that of the plan executing at t, perturbed when `rng` is
  // given.
  static State measured(const PreviewController& controller, double t, std::mt19937_64* rng) {
    const Plan& plan = controller.executing_plan_at(t);
    const Scenario& scenario = controller.executing_scenario_at(t);
    PlanSampler sampler(plan, scenario);
    const PlanSample& sample = sampler.sample(t - plan.start_time_s());
    State state = rng ? perturbed_state(scenario, sample, TrackingErrorModel{}, *rng)
                      : state_from_sample(sample);
    state.t_s = t;
    return state;
  }
  static void print(const CycleReport& r) {
    std::printf(
        "t=%.2f: %s (%s), window %.3f s phases %d+%d%s%s, %d iterations (%d re-solves after the "
        "check), build %.0f ms, solve "
        "%.0f ms (intervals %.0f, ipopt %.0f), check %.0f ms, verify %.0f ms, worst margin %.3g\n",
        r.t_s, to_string(r.outcome), r.status.c_str(), r.window_start_s, r.first_phase,
        r.phase_count, r.at_boundary ? " at boundary" : "", r.warm_started ? " warm" : " cold",
        r.iterations, r.check_resolves, r.times.build_ms, r.times.solve_ms, r.times.intervals_ms,
        r.times.ipopt_ms, r.times.check_ms, r.times.verify_ms, r.worst_margin);
  }

  static Scenario* full_;
  static PlanningOutcome* offline_;
};
Scenario* WeightShiftController::full_ = nullptr;
PlanningOutcome* WeightShiftController::offline_ = nullptr;

// The tests that solve no window: the weight shift's quasi-static guess as the offline plan (an
// unsolved plan of the scenario is a plan all the same), so that they need no offline solve.
class WeightShiftGuess : public WeightShiftController {
 protected:
  static void SetUpTestSuite() {
    full_ = new Scenario(planner::test::shipped_scenario("weight_shift"));
    const InitialGuess guess = quasi_static_guess(*full_);
    const auto problem = MotionProblem::create(*full_, ProblemOptions{});
    offline_ = new PlanningOutcome;
    offline_->plan = problem->plan(
        problem
            ->variables(TrajectoryGuess{guess.durations_s, guess.control_points, guess.placements})
            .data());
  }
};

// The tracking-error model keeps the stance soles where they are and still, to first order:
// what is left is second order in the joint errors (0.013 rad at most over a 0.7 m leg).
TEST_F(WeightShiftGuess, TheTrackingErrorModelKeepsTheStanceSolesStill) {
  PlanSampler sampler(offline_->plan, *full_);
  std::mt19937_64 rng(7);
  const model::Model& model = full_->robot.model;
  for (const double t : {0.3, 1.0, 1.6}) {
    const PlanSample& sample = sampler.sample(t);
    const PlanSample planned = sample;
    const State state = perturbed_state(*full_, planned, TrackingErrorModel{}, rng);
    EXPECT_GT((state.q - planned.q()).cwiseAbs().maxCoeff(), 1e-4) << "no joint error at " << t;
    EXPECT_LE((state.q - planned.q()).cwiseAbs().maxCoeff(), 0.013 + 1e-9);
    model::Data planned_data(model), data(model);
    model::forward_kinematics<double>(model, planned_data, planned.base, planned.q());
    model::forward_kinematics<double>(model, data, state.base, state.q);
    Eigen::MatrixXd J(6, model.velocity_dimension());
    Eigen::VectorXd u(model.velocity_dimension());
    u << state.base.v, state.base.w, state.v;
    for (const int p : full_->phases[static_cast<std::size_t>(planned.phase)].placements) {
      const int frame = full_
                            ->contacts[static_cast<std::size_t>(
                                full_->placements[static_cast<std::size_t>(p)].body)]
                            .frame;
      Eigen::Matrix3d R0, R1;
      Eigen::Vector3d p0, p1;
      model::frame_pose(model, planned_data, frame, R0, p0);
      model::frame_pose(model, data, frame, R1, p1);
      EXPECT_LT((p1 - p0).norm(), 5e-4) << "placement " << p << " at t = " << t;
      EXPECT_LT(Eigen::AngleAxisd(R1 * R0.transpose()).angle(), 2e-3);
      J.setZero();
      model::frame_jacobian<double>(model, data, frame, J);
      // The velocities are solved at the perturbed configuration: the soles do not slide.
      EXPECT_LT((J * u).norm(), 1e-9) << "placement " << p << " at t = " << t;
    }
  }
  // Seeded: the same seed, the same state.
  std::mt19937_64 a(3), b(3);
  const PlanSample& s = sampler.sample(0.5);
  EXPECT_EQ(perturbed_state(*full_, s, {}, a).q, perturbed_state(*full_, s, {}, b).q);
}

// The model's groups: a joint takes its group's errors, a joint of no group none; scale 0 leaves
// the plan's state; a bad sigma is refused naming its group. In the single support (t = 1.6 s, the
// left sole alone) no other contact constrains the joints, so the errors are the drawn ones.
TEST_F(WeightShiftGuess, TheTrackingErrorModelTakesEachGroupsErrors) {
  PlanSampler sampler(offline_->plan, *full_);
  const PlanSample& sample = sampler.sample(1.6);
  ASSERT_EQ(full_->phases[static_cast<std::size_t>(sample.phase)].placements.size(), 1u);
  TrackingErrorModel right_leg;
  right_leg.groups = {{"RLEG", 0.01, 0.02, 0.05, 0.1}};
  std::mt19937_64 rng(5);
  const PlanSample planned = sample;
  const State state = perturbed_state(*full_, planned, right_leg, rng);
  const std::vector<std::string> names = full_->robot.model.joint_names();
  double right = 0.0, others = 0.0;
  for (int j = 0; j < full_->joint_count(); ++j) {
    const double dq = std::abs(state.q(j) - planned.q()(j));
    const bool in_group = names[static_cast<std::size_t>(j)].rfind("RLEG", 0) == 0;
    (in_group ? right : others) += dq;
    if (in_group) {
      EXPECT_LE(dq, 0.02 + 1e-12);
    }
  }
  EXPECT_GT(right, 1e-3);
  EXPECT_EQ(others, 0.0);
  // The measured defaults: every group has an error, arms the largest (the kick's hand).
  const std::vector<JointGroupError> groups = mock_servo_errors();
  EXPECT_EQ(groups.size(), 6u);
  for (const JointGroupError& g : groups) {
    EXPECT_GT(g.joint_sigma_rad, 0.0) << g.prefix;
    EXPECT_GE(g.joint_max_rad, 2.0 * g.joint_sigma_rad) << g.prefix;
    EXPECT_GE(g.velocity_max_rad_s, 2.0 * g.velocity_sigma_rad_s) << g.prefix;
  }
  TrackingErrorModel none;
  none.scale = 0.0;
  EXPECT_EQ(perturbed_state(*full_, planned, none, rng).q, planned.q());
  TrackingErrorModel bad;
  bad.groups = {{"LLEG", -0.01, 0.02, 0.05, 0.1}};
  try {
    static_cast<void>(perturbed_state(*full_, planned, bad, rng));
    ADD_FAILURE() << "a negative sigma was accepted";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("'LLEG'"), std::string::npos) << e.what();
  }
}

// solution.json written and read back; a file that is not one is refused naming it and why.
TEST(SolutionFile, RoundTripsAndRefusesWhatIsNotOne) {
  WarmStart w;
  w.z = Eigen::VectorXd::LinSpaced(5, -1.0, 1.0);
  w.z_lower = Eigen::VectorXd::Constant(5, 0.25);
  w.z_upper = Eigen::VectorXd::Constant(5, 1.0 / 3.0);
  w.lambda = Eigen::VectorXd::LinSpaced(3, 1e-9, 7e9);
  const std::string path = ::testing::TempDir() + "mcpc_solution_" + std::to_string(::getpid());
  write_solution_file(w, path + ".json");
  const WarmStart r = read_solution_file(path + ".json");
  EXPECT_EQ(r.z, w.z);
  EXPECT_EQ(r.z_lower, w.z_lower);
  EXPECT_EQ(r.z_upper, w.z_upper);
  EXPECT_EQ(r.lambda, w.lambda);
  const auto refused = [&](const std::string& text, const std::string& why) {
    {
      std::FILE* f = std::fopen((path + "_bad.json").c_str(), "w");
      ASSERT_NE(f, nullptr);
      std::fputs(text.c_str(), f);
      std::fclose(f);
    }
    try {
      static_cast<void>(read_solution_file(path + "_bad.json"));
      ADD_FAILURE() << "accepted: " << text;
    } catch (const std::runtime_error& e) {
      EXPECT_NE(std::string(e.what()).find(path + "_bad.json"), std::string::npos) << e.what();
      EXPECT_NE(std::string(e.what()).find(why), std::string::npos) << e.what();
    }
  };
  refused("not json", "not a JSON object");
  refused(R"({"z": [1], "z_lower": [0], "z_upper": [2]})", "'lambda'");
  refused(R"({"z": [1, 2], "z_lower": [0], "z_upper": [2, 3], "lambda": []})", "2 variables");
  refused(R"({"z": ["a"], "z_lower": [0], "z_upper": [2], "lambda": []})", "not a list of numbers");
  try {
    static_cast<void>(read_solution_file(path + "_missing.json"));
    ADD_FAILURE() << "a missing file was read";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("cannot read"), std::string::npos) << e.what();
  }
  std::remove((path + ".json").c_str());
  std::remove((path + "_bad.json").c_str());
}

// Cycles at 10 Hz from the plan's own states, then from perturbed states: every accepted window
// passes the dense verifier (the controller runs it; here it is run again on what it executes),
// starts at t + δ, and is the controller's executing plan afterwards. Warm solves take fewer
// iterations than cold ones on the same windows (printed).
TEST_F(WeightShiftController, AcceptedWindowsVerifyAndWarmSolvesTakeFewerIterationsThanCold) {
  PreviewController controller(*full_, offline_->plan, config(), &offline_->result.solution);
  // The window shapes built before the cycles: no cycle builds a problem.
  const int prepared = controller.prepare_windows();
  EXPECT_GT(prepared, 0);
  EXPECT_EQ(controller.problems().counts().built, prepared);
  std::mt19937_64 rng(11);
  int accepted = 0, accepted_perturbed = 0, warm_iterations = 0, cold_iterations = 0;
  int compared = 0;
  const std::vector<double> times = {0.2, 0.3, 0.4, 0.5, 0.6};
  for (std::size_t i = 0; i < times.size(); ++i) {
    const double t = times[i];
    const State state = measured(controller, t, i < 2 ? nullptr : &rng);
    const CycleReport& r = controller.cycle(state, t);
    print(r);
    EXPECT_TRUE(r.problem_reused) << "t = " << t;
    // The windows from the plan's own states are accepted; a perturbed one may be dropped (the
    // deadline, the check), which is what the controller is for.
    if (i < 2) {
      EXPECT_EQ(r.outcome, CycleOutcome::accepted) << r.status;
    }
    if (r.outcome != CycleOutcome::accepted) continue;
    ++accepted;
    accepted_perturbed += i >= 2;
    EXPECT_NEAR(r.window_start_s, t + controller.config().lookahead_s, 1e-12);
    EXPECT_EQ(r.plan_id, controller.status().plan_id);
    const Plan& plan = controller.executing_plan();
    ASSERT_TRUE(plan.window.active);
    EXPECT_NEAR(plan.window.start_time_s, r.window_start_s, 1e-12);
    // Until the window's start the robot follows the plan before it (the error is measured
    // against that one); from its start, the window.
    EXPECT_NE(&controller.executing_plan_at(t), &plan);
    EXPECT_EQ(&controller.executing_plan_at(r.window_start_s), &plan);
    const VerificationReport report = verify_plan(plan, controller.executing_scenario(), 1000.0);
    EXPECT_TRUE(report.passed) << format_report(report, controller.executing_scenario());
    if (r.warm_started && compared < 2) {
      // The same window cold: the executing plan's values, IPOPT's default initialisation (on
      // the first two only: a cold window takes 5-40 s).
      SolveSettings cold_settings = config().solve;
      cold_settings.max_iterations = 1000;
      const PlanningOutcome cold =
          plan_window(*controller.last_window(), ProblemOptions{}, cold_settings);
      std::printf("  same window cold: %s, %d iterations, %.2f s\n", cold.result.status.c_str(),
                  cold.result.iterations, cold.result.seconds);
      warm_iterations += r.iterations;
      cold_iterations += cold.result.iterations;
      ++compared;
    }
  }
  EXPECT_GE(accepted_perturbed, 1);
  ASSERT_GE(compared, 1);
  std::printf("warm %d iterations against cold %d over %d windows\n", warm_iterations,
              cold_iterations, compared);
  EXPECT_LT(warm_iterations, cold_iterations);
  EXPECT_EQ(controller.problems().counts().built, prepared) << "a cycle built a problem";
  // The KKT analyses made before the run answered the cycles' IPOPT solves.
  const auto [analyses, reused] = controller.kkt_analyses();
  std::printf("KKT analyses %d, %d of them answered by one made before\n", analyses, reused);
  EXPECT_GE(reused, 1);
  const ControllerStatus status = controller.status();
  EXPECT_EQ(status.cycles, times.size());
  EXPECT_EQ(status.accepted, static_cast<std::uint64_t>(accepted));
}

// The own interior-point solver for the warm windows (ControllerConfig::solver own,
// docs/online_solver.md): the first window is IPOPT's (shifted from the offline solution), the
// later ones the own solver's, each accepted one checked and verified as before; the own solver's
// barrier parameter carries over. An own solver made to fail (no iterate counts as feasible) is
// recovered by IPOPT in the same cycle, within the deadline.
TEST_F(WeightShiftController, WithTheOwnSolverWindowsVerifyAndAFailedOwnSolveIsRecoveredByIpopt) {
  ControllerConfig c = config();
  c.solver = WindowSolver::own;
  PreviewController controller(*full_, offline_->plan, c, &offline_->result.solution);
  std::mt19937_64 rng(5);
  int by_own = 0;
  const std::vector<double> times = {0.2, 0.3, 0.4, 0.5};
  for (std::size_t i = 0; i < times.size(); ++i) {
    const double t = times[i];
    const CycleReport& r = controller.cycle(measured(controller, t, i < 2 ? nullptr : &rng), t);
    print(r);
    std::printf("  solver %s, own Newton steps %d, mu %.1e\n", r.solver.c_str(), r.own_iterations,
                r.mu);
    if (i == 0) {
      EXPECT_EQ(r.solver, "ipopt");
      ASSERT_EQ(r.outcome, CycleOutcome::accepted) << r.status;
      continue;
    }
    EXPECT_NE(r.solver, "ipopt");  // a window was accepted before: the own solver first
    if (r.outcome != CycleOutcome::accepted) continue;
    EXPECT_TRUE(r.verified);
    EXPECT_TRUE(
        verify_plan(controller.executing_plan(), controller.executing_scenario(), 1000.0).passed);
    if (r.solver == "own") {
      ++by_own;
      EXPECT_EQ(r.iterations, r.own_iterations);
      EXPECT_GT(r.mu, 0.0);
    }
  }
  EXPECT_GE(by_own, 1);

  controller.config().own.acceptable_violation = -1.0;  // nothing the own solver finds counts
  controller.config().own.max_iterations = 2;
  const CycleReport& r = controller.cycle(measured(controller, 0.6, nullptr), 0.6);
  print(r);
  EXPECT_EQ(r.solver, "own, then ipopt");
  EXPECT_EQ(r.own_iterations, 2);
  EXPECT_GT(r.iterations, r.own_iterations);
  EXPECT_EQ(r.outcome, CycleOutcome::accepted) << r.status;
}

// A window made unsolvable mid-run (the stance foot's placement 0.4 m away from where the foot
// is): dropped, counted and reported; the executing plan stays in force; the next cycle, solvable
// again, is accepted.
TEST_F(WeightShiftController, AnUnsolvableWindowLeavesTheExecutingPlanAndTheNextOneRecovers) {
  ControllerConfig c = config();
  c.deadline_s = 2.0;
  PreviewController controller(*full_, offline_->plan, c, &offline_->result.solution);
  const CycleReport& first = controller.cycle(measured(controller, 0.3, nullptr), 0.3);
  print(first);
  ASSERT_EQ(first.outcome, CycleOutcome::accepted) << first.status;
  const std::uint64_t executing_id = controller.status().plan_id;
  const double executing_start = controller.executing_plan().window.start_time_s;

  bool injected = false;
  controller.config().window_hook = [&](Window& window) {
    for (Placement& p : window.scenario.placements) p.target(0) += 0.4;
    injected = true;
  };
  const CycleReport& bad = controller.cycle(measured(controller, 0.4, nullptr), 0.4);
  print(bad);
  EXPECT_TRUE(injected);
  EXPECT_NE(bad.outcome, CycleOutcome::accepted);
  EXPECT_EQ(bad.plan_id, executing_id);
  ControllerStatus status = controller.status();
  EXPECT_EQ(status.mode, ControllerMode::degraded);
  EXPECT_EQ(status.plan_id, executing_id);
  EXPECT_EQ(status.failed + status.refused + status.deadline_misses, 1u);
  EXPECT_FALSE(status.last_fault.empty());
  EXPECT_DOUBLE_EQ(controller.executing_plan().window.start_time_s, executing_start);

  controller.config().window_hook = nullptr;
  const CycleReport& next = controller.cycle(measured(controller, 0.5, nullptr), 0.5);
  print(next);
  EXPECT_EQ(next.outcome, CycleOutcome::accepted) << next.status;
  status = controller.status();
  EXPECT_EQ(status.mode, ControllerMode::replanning);
  EXPECT_GT(status.plan_id, executing_id);
  EXPECT_EQ(status.accepted, 2u);
  EXPECT_EQ(status.cycles, 3u);
}

// A solution the check refuses is solved once more from itself with the margins measured at it;
// refused again (here a tolerance no solution meets), the window is dropped and counted as refused.
TEST_F(WeightShiftController, ARefusedSolutionIsSolvedAgainOnceThenDropped) {
  ControllerConfig c = config();
  c.check_tolerance = -1.0;
  c.verify = false;
  PreviewController controller(*full_, offline_->plan, c, &offline_->result.solution);
  const CycleReport& r = controller.cycle(measured(controller, 0.3, nullptr), 0.3);
  print(r);
  EXPECT_EQ(r.outcome, CycleOutcome::refused);
  EXPECT_EQ(r.check_resolves, 1);
  EXPECT_NE(r.status.find("check"), std::string::npos) << r.status;
  const ControllerStatus status = controller.status();
  EXPECT_EQ(status.refused, 1u);
  EXPECT_EQ(status.accepted, 0u);
  EXPECT_EQ(status.plan_id, 1u);
  EXPECT_EQ(status.mode, ControllerMode::degraded);
}

// Near the end nothing is left to plan: the cycle says so and the executing plan runs out at rest.
// The prediction: the executing plan's states at t and t + δ made consistent with their contacts
// when their soles move beyond what a window keeps as it is (their own motion inside ε is not the
// robot's), then the measured error added. From a robot whose soles are still (the plan's state
// at t made consistent) the predicted stance soles are still; without the projection they move as
// the plan's do (the quasi-static guess's soles move a little: it is no solution; the kept slide
// is lowered below that here). With the default kept slide the guess's state is left as it is.
TEST_F(WeightShiftGuess, ThePredictionKeepsTheStanceSolesStill) {
  const model::Model& model = full_->robot.model;
  const auto sole_speed = [&](const State& s, int phase) {
    model::Data data(model);
    model::forward_kinematics<double>(model, data, s.base, s.q);
    Eigen::MatrixXd J(6, model.velocity_dimension());
    Eigen::VectorXd u(model.velocity_dimension());
    u << s.base.v, s.base.w, s.v;
    double fastest = 0.0;
    for (const int p : full_->phases[static_cast<std::size_t>(phase)].placements) {
      J.setZero();
      const int body = full_->placements[static_cast<std::size_t>(p)].body;
      model::frame_jacobian<double>(model, data,
                                    full_->contacts[static_cast<std::size_t>(body)].frame, J);
      fastest = std::max(fastest, (J * u).norm());
    }
    return fastest;
  };
  PlanSampler sampler(offline_->plan, *full_);
  for (const double t : {0.3, 1.3}) {
    const double lookahead = 0.1;
    const int phase = sampler.sample(t + lookahead).phase;
    State planned = state_from_sample(sampler.sample(t + lookahead));
    ControllerConfig c = config();
    c.window.slide_kept_mps = c.window.slide_kept_rad_s = 1e-9;
    c.consistent_prediction = false;
    PreviewController raw(*full_, offline_->plan, c);
    c.consistent_prediction = true;
    PreviewController consistent(*full_, offline_->plan, c);
    const int phase_now = sampler.sample(t).phase;
    State m = state_from_sample(sampler.sample(t));
    project_onto_contacts(*full_, phase_now, m);
    m.t_s = t;
    const State a = raw.predict(m, t, lookahead), b = consistent.predict(m, t, lookahead);
    const double plan_speed = sole_speed(planned, phase);
    EXPECT_GT(plan_speed, 1e-6) << "the guess's soles are still at " << t;
    EXPECT_LT(sole_speed(b, phase), 1e-10) << "at t = " << t;
    EXPECT_GT(sole_speed(a, phase), 0.5 * plan_speed) << "at t = " << t;
    EXPECT_LT(sole_speed(m, phase_now), 1e-10);
    ControllerConfig d = config();
    PreviewController kept(*full_, offline_->plan, d);
    ASSERT_LT(plan_speed, d.window.slide_kept_mps);
    const State k = kept.predict(m, t, lookahead);
    EXPECT_EQ(k.v, a.v) << "a slide below the kept one was projected at t = " << t;
    EXPECT_EQ(a.q, b.q);  // positions are not touched
  }
}

TEST_F(WeightShiftGuess, NothingIsPlannedInTheExecutingPlansLastSixtyMilliseconds) {
  PreviewController controller(*full_, offline_->plan, config(), &offline_->result.solution);
  const double t = offline_->plan.duration() - 0.1;
  const CycleReport& r = controller.cycle(measured(controller, t, nullptr), t);
  EXPECT_EQ(r.outcome, CycleOutcome::no_window);
  EXPECT_EQ(controller.status().mode, ControllerMode::finished);
  EXPECT_EQ(r.plan_id, 1u);
}

// The walk's window in phase 0 covers phases 0..4 (3 transitions, then to the next double
// support); a window in phase 2 needs phases 5 and 6: the offline plan's. The
// window's plan (here the window's own guess, unsolved) extended with them samples exactly as
// before within its phases, fits its cut, and gives the next window.
TEST(ExtendWithOffline, AWindowPlanGetsTheOfflinePhasesAfterItsLast) {
  const Scenario full = planner::test::shipped_scenario("walk_4_steps");
  const InitialGuess guess = quasi_static_guess(full);
  const auto problem = MotionProblem::create(full, ProblemOptions{});
  const Plan offline = problem->plan(
      problem->variables(TrajectoryGuess{guess.durations_s, guess.control_points, guess.placements})
          .data());
  const double t = 0.5 * offline.phases[0].duration_s;
  const Window window = make_window(full, offline, full, t, nullptr);
  ASSERT_LT(window.first_phase + window.phase_count, static_cast<int>(full.phases.size()));
  const auto window_problem = MotionProblem::create(window.scenario, ProblemOptions{});
  const Plan window_plan = window_problem->plan(window_problem->variables(window.guess).data());
  const ExtendedPlan extended = extend_with_offline(window_plan, window.scenario, offline, full);
  EXPECT_EQ(extended.plan.phases.size(), full.phases.size());
  EXPECT_EQ(extended.scenario.phases.size(), full.phases.size());
  PlanSampler a(window_plan, window.scenario), b(extended.plan, extended.scenario);
  for (double s = 0.0; s <= window_plan.duration(); s += 0.05) {
    const Eigen::VectorXd xa = a.sample(s).x;
    EXPECT_EQ(xa, b.sample(s).x) << "at " << s;
  }
  // The next window from the window plan, in phase 2 (phases 2..6): beyond the window's phases
  // without the tail.
  const double t_next =
      t + window_plan.phases[0].duration_s + window_plan.phases[1].duration_s + 0.1;
  EXPECT_THROW(make_window(full, window_plan, window.scenario, t_next, nullptr),
               std::invalid_argument);
  const Window next = make_window(full, extended.plan, extended.scenario, t_next, nullptr);
  EXPECT_EQ(next.first_phase, 2);
  EXPECT_GT(next.first_phase + next.phase_count, window.first_phase + window.phase_count);
}

}  // namespace
}  // namespace mcpc::mpc

namespace mcpc::mpc {
namespace {

// The status on DDS (status_publisher.hpp): a controller's status after a cycle, received as it
// was published over the loopback profile; the modes and fault bits of the idl.
TEST_F(WeightShiftGuess, TheStatusIsPublishedOnDds) {
  ::setenv("CYCLONEDDS_URI",
           ("file://" + std::string(MCPC_CONFIG_DIR) + "/dds/loopback.xml").c_str(), 0);
  PreviewController controller(*full_, offline_->plan, config());
  const double t = offline_->plan.duration() - 0.1;
  static_cast<void>(controller.cycle(measured(controller, t, nullptr), t));
  const ControllerStatus status = controller.status();

  dds::Participant participant(DDS_DOMAIN_DEFAULT);
  const std::string suffix = "_controller_test" + std::to_string(::getpid());
  StatusPublisher publisher(participant, dds::Reliability::reliable, suffix);
  dds::Subscriber<dds::ControllerStatusMessage> subscriber(
      participant, dds::topics::controller_status(suffix), dds::Reliability::reliable,
      dds::ControllerStatusMessage{});
  ASSERT_TRUE(subscriber.wait_for_matched(1, 5.0));
  ASSERT_TRUE(publisher.publisher().wait_for_matched(1, 5.0));
  publisher.publish(status);
  dds::ControllerStatusMessage received;
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(5);
  bool got = false;
  while (!(got = subscriber.take_latest(received)) && std::chrono::steady_clock::now() < deadline)
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  ASSERT_TRUE(got);
  EXPECT_EQ(received.mode, dds::ControllerMode::holding);  // finished: the plan runs out at rest
  EXPECT_EQ(received.plan_id, 1u);
  EXPECT_EQ(received.faults, 0u);
  EXPECT_EQ(received.fault_text, status.last_fault);
  EXPECT_FALSE(received.fault_text.empty());
  EXPECT_EQ(received.last_replan_ns / 1000, status.last_replan_end_ns / 1000);

  ControllerStatus refused = status;
  refused.mode = ControllerMode::degraded;
  refused.last_outcome = CycleOutcome::refused;
  refused.last_iterations = 17;
  refused.last_duration_ms = 250.0;
  EXPECT_EQ(status_message(refused, 0).faults, kFaultRefused);
  EXPECT_EQ(status_message(refused, 0).mode, dds::ControllerMode::holding);
  EXPECT_EQ(status_message(refused, 0).last_replan_iterations, 17u);
  EXPECT_DOUBLE_EQ(status_message(refused, 0).last_replan_duration_s, 0.25);
  refused.mode = ControllerMode::replanning;
  refused.last_outcome = CycleOutcome::accepted;
  EXPECT_EQ(status_message(refused, 0).mode, dds::ControllerMode::streaming);
  EXPECT_EQ(status_message(refused, 0).faults, 0u);
  refused.last_outcome = CycleOutcome::deadline;
  EXPECT_EQ(status_message(refused, 0).faults, kFaultDeadline);
}

}  // namespace
}  // namespace mcpc::mpc
