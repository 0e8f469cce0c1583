// Windows of the preview controller (window.hpp, window_cut.hpp, state.hpp; docs/windows.md):
// the derivatives of a window's NLP (a non-rest start, a shortened first phase) and of a scenario
// with free placement components against finite differences; the weight shift's windows planned
// and verified from the plan's own state and from a perturbed one; warm re-solves.
#include <gtest/gtest.h>

#include <unistd.h>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <random>
#include <sstream>
#include <tuple>
#include <vector>

#include <Eigen/Geometry>

#include "mcpc/planner/keys.hpp"
#include "mcpc/planner/plan_window.hpp"
#include "mcpc/planner/problem_cache.hpp"
#include "mcpc/planner/sampler.hpp"
#include "mcpc/planner/shift.hpp"
#include "mcpc/planner/state.hpp"
#include "mcpc/planner/verify.hpp"
#include "mcpc/planner/window.hpp"
#include "mcpc/planner/window_cut.hpp"
#include "nlp_test_support.hpp"
// White box: ProblemShape's parts, to check that re-basing leaves every one of them as it was.
#include "../../planner/nlp/src/problem_structure.hpp"
#include "solve_test_support.hpp"

namespace mcpc::planner {
namespace {

using test::legs_scenario;
using test::shipped_scenario;

// A point inside the bounds near z (1 % of each bounded range, at most 0.01).
Eigen::VectorXd perturbed(const MotionProblem& problem, const Eigen::VectorXd& z, unsigned seed) {
  return test::perturbed_within_bounds(problem, z, seed);
}

// The Jacobian's columns `columns` (all when empty) and the gradient against central differences.
// h ≈ ε^(1/3) balances truncation O(h²) and rounding O(ε/h); the error is then ~ε^(2/3) ≈ 4e-11
// of the second derivatives' scale, so 1e-5 of a row's largest entry (rows are scaled to O(1))
// catches a wrong entry with a wide berth. An entry outside the structure fails as well.
void expect_derivatives_match_differences(MotionProblem& problem, const Eigen::VectorXd& z,
                                          std::vector<int> columns = {}) {
  const int n = problem.variable_count(), m = problem.constraint_count();
  if (columns.empty())
    for (int j = 0; j < n; ++j) columns.push_back(j);
  std::vector<int> rows(static_cast<std::size_t>(problem.jacobian_nonzeros())), cols(rows.size());
  problem.jacobian_structure(rows.data(), cols.data());
  Eigen::VectorXd values(static_cast<Eigen::Index>(rows.size()));
  ASSERT_TRUE(problem.jacobian(z.data(), values.data()));
  const test::DenseMatrix jacobian = test::dense(rows, cols, values, m, n);
  const Eigen::MatrixXd& J = jacobian.values;
  const auto& structural = jacobian.structural;
  Eigen::VectorXd grad(n);
  ASSERT_TRUE(problem.gradient(z.data(), grad.data()));
  const Eigen::VectorXd row_scale = J.cwiseAbs().rowwise().maxCoeff().cwiseMax(1.0);
  const double h = 6e-6;
  Eigen::VectorXd gp(m), gm(m), zp = z, zm = z;
  double worst = 0.0, worst_gradient = 0.0;
  int wrong = 0, wrong_structure = 0;
  for (const int j : columns) {
    zp(j) = z(j) + h;
    zm(j) = z(j) - h;
    double fp = 0.0, fm = 0.0;
    // Values and cost at the same point in a row: the problem evaluates the intervals once.
    ASSERT_TRUE(problem.constraints(zp.data(), gp.data()));
    ASSERT_TRUE(problem.objective(zp.data(), fp));
    ASSERT_TRUE(problem.constraints(zm.data(), gm.data()));
    ASSERT_TRUE(problem.objective(zm.data(), fm));
    zp(j) = zm(j) = z(j);
    const Eigen::VectorXd fd = (gp - gm) / (2 * h);
    for (int r = 0; r < m; ++r) {
      const double error = std::abs(fd(r) - J(r, j)) / row_scale(r);
      worst = std::max(worst, error);
      if (!structural(r, j) && std::abs(fd(r)) > 1e-6 * row_scale(r)) ++wrong_structure;
      if (error > 1e-5 && wrong++ < 5)
        ADD_FAILURE() << "row " << r << " (" << problem.describe(r).family << ", "
                      << problem.describe(r).what << ", phase " << problem.describe(r).phase
                      << ") column " << j << ": analytic " << J(r, j) << ", differences " << fd(r);
    }
    const double fd_gradient = (fp - fm) / (2 * h);
    const double gradient_error =
        std::abs(fd_gradient - grad(j)) / std::max(1.0, std::abs(grad(j)));
    worst_gradient = std::max(worst_gradient, gradient_error);
    EXPECT_LT(gradient_error, 1e-5)
        << "gradient column " << j << ": analytic " << grad(j) << ", differences " << fd_gradient;
  }
  std::printf(
      "%d variables, %d rows, %zu columns checked; worst relative errors: Jacobian %.2e, "
      "gradient %.2e\n",
      n, m, columns.size(), worst, worst_gradient);
  EXPECT_EQ(wrong_structure, 0) << "non-zeros outside the structure";
}

TEST(Window, TheCutKeepsItsPhasesBoundaryContextAndStart) {
  // Both feet, then the left one only: rf0 (placement 0) is left at the boundary.
  const Scenario full = legs_scenario(MCPC_CONFIG_DIR, {{0, 1}, {1}});
  CutRequest request;
  request.first_phase = 1;
  request.phase_count = 1;
  request.x = test::half_sitting_coordinates(full.robot);
  request.dx = request.ddx = Eigen::VectorXd::Zero(full.coordinate_count());
  std::vector<Eigen::Matrix<double, 6, 1>> poses;
  for (const Placement& p : full.placements) poses.push_back(p.target);
  poses[1](0) += 0.01;  // the executing plan's pose of lf0
  const Scenario cut = cut_scenario(full, request, poses);
  ASSERT_EQ(cut.phases.size(), 1u);
  ASSERT_EQ(cut.placements.size(), 2u);  // rf0 kept for the ground it was left on
  EXPECT_TRUE(cut.cut.active);
  EXPECT_EQ(cut.cut.before.size(), 2u);
  EXPECT_FALSE(cut.active(0, 0));
  EXPECT_EQ(cut.placement_before(0, 0), 0);  // the right foot left rf0
  EXPECT_EQ(cut.placement_after(0, 0), -1);  // and stays in the air to the end
  EXPECT_FALSE(cut.made_at_start(1, 0));     // lf0 is carried over: not made at the cut
  EXPECT_FALSE(cut.broken_at_end(1, 0));     // the last phase ends at rest
  EXPECT_DOUBLE_EQ(cut.placements[1].target(0), poses[1](0));  // already made: where it is
  // A cut at a boundary where a contact is made knows it is made there (its share 0).
  const Scenario landing_full = legs_scenario(MCPC_CONFIG_DIR, {{1}, {0, 1}});
  const Scenario landing = cut_scenario(landing_full, request, poses);
  EXPECT_TRUE(landing.made_at_start(0, 0));
  EXPECT_FALSE(landing.made_at_start(1, 0));
  EXPECT_DOUBLE_EQ(landing.placements[0].target(0), landing_full.placements[0].target(0));
  // Inside a phase: every contact is made already, its share free.
  request.elapsed_s = 0.2;
  const Scenario inside = cut_scenario(landing_full, request, poses);
  EXPECT_FALSE(inside.made_at_start(0, 0));
  EXPECT_DOUBLE_EQ(inside.placements[0].target(0), poses[0](0));
  EXPECT_NEAR(inside.phases[0].duration_min_s, 0.3, 1e-12);  // 0.5 − 0.2
  EXPECT_NEAR(inside.phases[0].duration_max_s, 2.8, 1e-12);
  request.phase_count = 2;
  EXPECT_THROW(cut_scenario(full, request, poses), std::invalid_argument);
}

// `transitions`: a window covers the rest of its phase and the next N boundaries, extended to
// the next double support when that ends in a single support. On a walk-like sequence (both feet,
// left, both, right, both, left, both) of a motionless plan: from a double support (phase 2) two
// transitions end in the next double support (2..4) and three reach a single support, extended
// (2..6); from a single support (phase 1) two end in one, extended, so two and three give 1..4.
TEST(Window, TransitionsSetTheBoundariesTheWindowCovers) {
  const Scenario full =
      legs_scenario(MCPC_CONFIG_DIR, {{0, 1}, {1}, {0, 1}, {0}, {0, 1}, {1}, {0, 1}}, 0.5);
  Plan plan;
  plan.scenario_name = full.name;
  plan.scenario_file = full.file;
  plan.scenario_text = "# built in code\n";
  plan.robot = full.robot.model.name;
  plan.robot_file = full.robot.config_path;
  plan.coordinate_names = coordinate_names(full.robot.model);
  const Eigen::VectorXd x = test::half_sitting_coordinates(full.robot);
  for (const Phase& phase : full.phases) {
    PlanPhase p;
    p.duration_s = 0.5;
    p.control_points = x.replicate(1, kControlPointsPerPhase);
    const std::vector<double> shares(phase.placements.size(), 1.0 / phase.placements.size());
    p.share_start = p.share_end = shares;
    plan.phases.push_back(p);
  }
  for (const Placement& placement : full.placements) plan.placements.push_back(placement.target);
  plan.solver.status = "Solve_Succeeded";
  plan.solver.success = true;
  const auto covered = [&](double t, int transitions) {
    WindowOptions options;
    options.transitions = transitions;
    const Window w = make_window(full, plan, full, t, nullptr, options);
    EXPECT_EQ(static_cast<int>(w.scenario.phases.size()), w.phase_count);
    return std::make_pair(w.first_phase, w.first_phase + w.phase_count - 1);
  };
  EXPECT_EQ(covered(1.25, 1), std::make_pair(2, 4));  // a single support is extended
  EXPECT_EQ(covered(1.25, 2), std::make_pair(2, 4));
  EXPECT_EQ(covered(1.25, 3), std::make_pair(2, 6));
  EXPECT_EQ(covered(0.75, 1), std::make_pair(1, 2));
  EXPECT_EQ(covered(0.75, 2), std::make_pair(1, 4));
  EXPECT_EQ(covered(0.75, 3), std::make_pair(1, 4));
  EXPECT_EQ(covered(2.75, 3), std::make_pair(5, 6));  // never past the scenario's end
  WindowOptions none;
  none.transitions = 0;
  EXPECT_THROW(make_window(full, plan, full, 1.25, nullptr, none), std::invalid_argument);
}

// The controller's room to step: a walk window cut inside its fourth phase with a footstep region
// frees x and y of the footsteps it makes, within ± the region of their targets, and keeps the
// placements already made where they are; the problem bounds those variables, and a plan of the
// window carries the region through plan.json so that its reader rebuilds the same cut.
TEST(Window, AFootstepRegionFreesTheStepsNotYetMadeWithinItsBounds) {
  const Scenario full = test::shipped_scenario("walk_4_steps");
  CutRequest request;
  request.first_phase = 3;
  request.phase_count = 4;
  request.elapsed_s = 0.2;
  request.start_time_s = 2.0;
  request.x = test::half_sitting_coordinates(full.robot);
  request.dx = request.ddx = Eigen::VectorXd::Zero(full.coordinate_count());
  request.footstep_region_m = 0.1;
  std::vector<Eigen::Matrix<double, 6, 1>> poses;
  for (const Placement& p : full.placements) poses.push_back(p.target);
  const Scenario cut = cut_scenario(full, request, poses);
  int freed = 0, kept = 0;
  for (std::size_t i = 0; i < cut.placements.size(); ++i) {
    const Placement& p = cut.placements[i];
    const Placement& source =
        full.placements[static_cast<std::size_t>(cut.cut.source_placements[i])];
    if (made_before_window(full, request, cut.cut.source_placements[i])) {
      EXPECT_TRUE(std::all_of(p.kappa.begin(), p.kappa.end(), [](bool k) { return k; })) << p.name;
      ++kept;
      continue;
    }
    EXPECT_FALSE(p.kappa[px]) << p.name;
    EXPECT_FALSE(p.kappa[py]) << p.name;
    EXPECT_TRUE(p.kappa[pz] && p.kappa[roll] && p.kappa[pitch] && p.kappa[yaw]) << p.name;
    EXPECT_DOUBLE_EQ(p.free_lower(px), source.target(px) - 0.1);
    EXPECT_DOUBLE_EQ(p.free_upper(py), source.target(py) + 0.1);
    ++freed;
  }
  EXPECT_GE(freed, 1);
  EXPECT_GE(kept, 1);
  const auto problem = MotionProblem::create(cut, ProblemOptions{});
  const int n = problem->variable_count(), m = problem->constraint_count();
  Eigen::VectorXd zl(n), zu(n), gl(m), gu(m);
  problem->bounds(zl.data(), zu.data(), gl.data(), gu.data());
  int bounded = 0;
  const std::vector<VariableKey> keys = variable_keys(*problem);
  for (int j = 0; j < n; ++j) {
    const VariableKey& key = keys[static_cast<std::size_t>(j)];
    if (key.kind != VariableKey::placement) continue;
    const double target = full.placements[static_cast<std::size_t>(key.item)].target(key.index);
    EXPECT_NEAR(zl(j), target - 0.1, 1e-12);
    EXPECT_NEAR(zu(j), target + 0.1, 1e-12);
    ++bounded;
  }
  EXPECT_EQ(bounded, 2 * freed);
  // Through plan.json: the region is written and the reader's cut frees the same components.
  Plan plan = problem->plan(problem->variables(test::standing_guess(cut, cut.cut.x)).data());
  EXPECT_DOUBLE_EQ(plan.window.footstep_region_m, 0.1);
  const std::filesystem::path path = std::filesystem::temp_directory_path() /
                                     ("mcpc_footsteps_" + std::to_string(::getpid()) + ".json");
  write_plan(plan, path.string());
  Scenario read_back;
  const Plan reread = read_plan(path.string(), read_back);
  std::filesystem::remove(path);
  EXPECT_DOUBLE_EQ(reread.window.footstep_region_m, 0.1);
  ASSERT_EQ(read_back.placements.size(), cut.placements.size());
  for (std::size_t i = 0; i < cut.placements.size(); ++i) {
    EXPECT_EQ(read_back.placements[i].kappa, cut.placements[i].kappa) << cut.placements[i].name;
    EXPECT_EQ(read_back.placements[i].free_lower, cut.placements[i].free_lower);
  }
}

TEST(Window, DerivativesFromAMovingStartMatchFiniteDifferences) {
  const Scenario s = test::moving_window(MCPC_CONFIG_DIR);
  ProblemOptions options;
  options.threads = 2;
  auto problem = MotionProblem::create(s, options);
  TrajectoryGuess guess = test::standing_guess(s, s.cut.x);
  guess.durations_s[0] = 0.7;
  const Eigen::VectorXd z = perturbed(*problem, problem->variables(guess), 11);
  expect_derivatives_match_differences(*problem, z);
  // Phase 0 starts at the state, whatever its duration.
  const Plan plan = problem->plan(z.data());
  const SplineTrajectory trajectory = plan.trajectory();
  Eigen::VectorXd x, dx, ddx;
  trajectory.evaluate(0.0, x, dx, ddx);
  EXPECT_LT((x - s.cut.x).norm(), 1e-12);
  EXPECT_LT((dx - s.cut.dx).norm(), 1e-12);
  EXPECT_LT((ddx - s.cut.ddx).norm(), 1e-10);
}

TEST(Window, GridDerivativesFromAMovingStartMatchFiniteDifferences) {
  const Scenario s = test::moving_window(MCPC_CONFIG_DIR);
  ProblemOptions options;
  options.discretisation = Discretisation::grid;
  options.threads = 2;
  auto problem = MotionProblem::create(s, options);
  const Eigen::VectorXd z =
      perturbed(*problem, problem->variables(test::standing_guess(s, s.cut.x)), 5);
  expect_derivatives_match_differences(*problem, z);
}

Eigen::VectorXd start_positions(const Plan& plan) {
  Eigen::VectorXd x, dx, ddx;
  plan.trajectory().evaluate(0.0, x, dx, ddx);
  return x;
}

// Every evaluation of `a` at z equals `b`'s, to the bit: the same structure, bounds and values.
void expect_same_problem(MotionProblem& a, MotionProblem& b, const Eigen::VectorXd& z) {
  ASSERT_EQ(a.variable_count(), b.variable_count());
  ASSERT_EQ(a.constraint_count(), b.constraint_count());
  ASSERT_EQ(a.jacobian_nonzeros(), b.jacobian_nonzeros());
  ASSERT_EQ(a.hessian_nonzeros(), b.hessian_nonzeros());
  const int n = a.variable_count(), m = a.constraint_count();
  Eigen::VectorXd al(n), au(n), agl(m), agu(m), bl(n), bu(n), bgl(m), bgu(m);
  a.bounds(al.data(), au.data(), agl.data(), agu.data());
  b.bounds(bl.data(), bu.data(), bgl.data(), bgu.data());
  EXPECT_EQ(al, bl);
  EXPECT_EQ(au, bu);
  EXPECT_EQ(agl, bgl);
  EXPECT_EQ(agu, bgu);
  double fa = 0.0, fb = 0.0;
  ASSERT_TRUE(a.objective(z.data(), fa));
  ASSERT_TRUE(b.objective(z.data(), fb));
  EXPECT_EQ(fa, fb);
  const auto same = [&](int size, auto evaluate, const char* what) {
    Eigen::VectorXd va(size), vb(size);
    ASSERT_TRUE(evaluate(a, va.data()));
    ASSERT_TRUE(evaluate(b, vb.data()));
    EXPECT_EQ(va, vb) << what;
  };
  same(
      n, [&](MotionProblem& p, double* out) { return p.gradient(z.data(), out); }, "gradient");
  same(
      m, [&](MotionProblem& p, double* out) { return p.constraints(z.data(), out); }, "rows");
  same(
      a.jacobian_nonzeros(),
      [&](MotionProblem& p, double* out) { return p.jacobian(z.data(), out); }, "Jacobian");
  same(
      a.cost_residual_count(),
      [&](MotionProblem& p, double* out) { return p.cost_residuals(z.data(), out); }, "residuals");
  same(
      a.hessian_nonzeros(), [&](MotionProblem& p, double* out) { return p.hessian(z.data(), out); },
      "Hessian");
  EXPECT_EQ(start_positions(a.plan(z.data())), start_positions(b.plan(z.data())));
}

TEST(Window, ARebasedProblemEvaluatesLikeOneBuiltForItsWindow) {
  const Scenario first = test::moving_window(MCPC_CONFIG_DIR, 0.3, 3),
                 next = test::moving_window(MCPC_CONFIG_DIR, 0.45, 7);
  ProblemOptions options;
  options.threads = 2;
  auto rebased = MotionProblem::create(first, options);
  auto fresh = MotionProblem::create(next, options);
  const Eigen::VectorXd z_first =
      perturbed(*rebased, rebased->variables(test::standing_guess(first, first.cut.x)), 4);
  // Margins measured on the first window, then forgotten: like a new problem's.
  rebased->update_margins(z_first.data(), true);
  ASSERT_TRUE(rebased->rebase(next, false));
  EXPECT_EQ(rebased->scenario().cut.elapsed_s, next.cut.elapsed_s);
  const Eigen::VectorXd z =
      perturbed(*fresh, fresh->variables(test::standing_guess(next, next.cut.x)), 9);
  expect_same_problem(*rebased, *fresh, z);
  // The plan starts at the new window's state.
  EXPECT_LT((start_positions(rebased->plan(z.data())) - next.cut.x).norm(), 1e-12);

  // Another shape (two phases instead of three): refused, the problem left as it was.
  EXPECT_FALSE(rebased->rebase(test::moving_window(MCPC_CONFIG_DIR, 0.45, 7, 2)));
  expect_same_problem(*rebased, *fresh, z);

  // Margins kept: the same rows' margins as measured on the first window, interval by interval.
  auto kept = MotionProblem::create(first, options);
  const int m = kept->constraint_count(), n = kept->variable_count();
  Eigen::VectorXd zl(n), zu(n), first_lower(m), first_upper(m), bare_lower(m), bare_upper(m);
  kept->bounds(zl.data(), zu.data(), bare_lower.data(), bare_upper.data());
  kept->update_margins(z_first.data(), true);
  kept->bounds(zl.data(), zu.data(), first_lower.data(), first_upper.data());
  ASSERT_TRUE(kept->rebase(next, true));
  // (The orientation rows' margins follow their coefficients, which follow the point: evaluated
  // at the first window's point, they are those of the first window's measurement.)
  Eigen::VectorXd g(m);
  ASSERT_TRUE(kept->constraints(z_first.data(), g.data()));
  Eigen::VectorXd kept_lower(m), kept_upper(m), fresh_lower(m), fresh_upper(m);
  kept->bounds(zl.data(), zu.data(), kept_lower.data(), kept_upper.data());
  fresh->bounds(zl.data(), zu.data(), fresh_lower.data(), fresh_upper.data());
  // Each row's bounds move in by the margin it had on the first window.
  int tightened = 0;
  for (int r = 0; r < m; ++r) {
    if (std::abs(fresh_upper(r)) < 1e18) {
      EXPECT_NEAR(fresh_upper(r) - kept_upper(r), bare_upper(r) - first_upper(r), 1e-12)
          << kept->describe(r).family << " " << kept->describe(r).what;
    }
    if (std::abs(fresh_lower(r)) < 1e18) {
      EXPECT_NEAR(kept_lower(r) - fresh_lower(r), first_lower(r) - bare_lower(r), 1e-12)
          << kept->describe(r).family << " " << kept->describe(r).what;
    }
    if (kept_upper(r) < fresh_upper(r) - 1e-12) ++tightened;
  }
  EXPECT_GT(tightened, 0) << "the first window's margins are kept";
}

// Every part of two shapes equal (the phases: their rows' structure, bounds and names).
void expect_same_shape(const ProblemShape& a, const ProblemShape& b) {
  EXPECT_EQ(a.order, b.order);
  EXPECT_EQ(a.grid, b.grid);
  EXPECT_EQ(a.variables, b.variables);
  EXPECT_EQ(a.small_rows, b.small_rows);
  EXPECT_EQ(a.small_nonzeros, b.small_nonzeros);
  EXPECT_EQ(a.rows, b.rows);
  EXPECT_EQ(a.nonzeros, b.nonzeros);
  EXPECT_EQ(a.residuals, b.residuals);
  EXPECT_EQ(a.posture_residual_begin, b.posture_residual_begin);
  EXPECT_EQ(a.most_locals, b.most_locals);
  EXPECT_EQ(a.most_residuals, b.most_residuals);
  EXPECT_EQ(a.small_row_vars, b.small_row_vars);
  EXPECT_EQ(a.posture_vars, b.posture_vars);
  EXPECT_EQ(a.schedule, b.schedule);
  EXPECT_EQ(a.hessian_rows, b.hessian_rows);
  EXPECT_EQ(a.hessian_columns, b.hessian_columns);
  EXPECT_EQ(a.posture_hessian_index, b.posture_hessian_index);
  ASSERT_EQ(a.intervals.size(), b.intervals.size());
  for (std::size_t v = 0; v < a.intervals.size(); ++v) {
    const detail::IntervalSetup &x = a.intervals[v], &y = b.intervals[v];
    EXPECT_TRUE(x.phase == y.phase && x.index == y.index && x.end_knot == y.end_knot &&
                x.row_begin == y.row_begin && x.jac_begin == y.jac_begin &&
                x.residual_begin == y.residual_begin && x.locals == y.locals &&
                x.row_locals == y.row_locals && x.hessian_index == y.hessian_index)
        << "interval " << v;
  }
  ASSERT_EQ(a.phases.size(), b.phases.size());
  for (std::size_t k = 0; k < a.phases.size(); ++k) {
    const detail::PhaseSetup &x = a.phases[k], &y = b.phases[k];
    ASSERT_EQ(x.rows.size(), y.rows.size());
    ASSERT_EQ(x.terms.size(), y.terms.size());
    for (std::size_t r = 0; r < x.rows.size(); ++r)
      EXPECT_TRUE(x.rows[r].family == y.rows[r].family && x.rows[r].record == y.rows[r].record &&
                  x.rows[r].m == y.rows[r].m && x.rows[r].term_begin == y.rows[r].term_begin &&
                  x.rows[r].term_count == y.rows[r].term_count &&
                  x.rows[r].lower == y.rows[r].lower && x.rows[r].upper == y.rows[r].upper &&
                  x.rows[r].what == y.rows[r].what)
          << "phase " << k << " row " << r;
    for (std::size_t t = 0; t < x.terms.size(); ++t)
      EXPECT_TRUE(x.terms[t].source == y.terms[t].source &&
                  x.terms[t].output == y.terms[t].output &&
                  x.terms[t].coefficient == y.terms[t].coefficient)
          << "phase " << k << " term " << t;
  }
}

// The structure apart from the data: the problems of one window shape share one ProblemShape,
// built by the first (the cache's second problem of the shape, or create() given the shape), and
// re-basing replaces the data only: the shape is the same object, every part of it as it was. A
// shape that does not fit (fewer phases, another discretisation) is not shared.
TEST(Window, ProblemsOfOneShapeShareItsStructureAndRebasingLeavesItUntouched) {
  const Scenario first = test::moving_window(MCPC_CONFIG_DIR, 0.3, 3),
                 next = test::moving_window(MCPC_CONFIG_DIR, 0.45, 7),
                 shorter = test::moving_window(MCPC_CONFIG_DIR, 0.45, 7, 2);
  ProblemOptions options;
  options.threads = 2;
  ProblemCache cache(options);
  const std::shared_ptr<MotionProblem> a = cache.acquire(first);
  const std::shared_ptr<MotionProblem> b = cache.acquire(next);  // a is held: a second problem
  ASSERT_NE(a.get(), b.get());
  EXPECT_EQ(cache.counts().built, 2);
  ASSERT_TRUE(a->shape());
  EXPECT_EQ(a->shape().get(), b->shape().get());
  EXPECT_EQ(MotionProblem::create(next, options, a->shape())->shape().get(), a->shape().get());
  EXPECT_NE(MotionProblem::create(shorter, options, a->shape())->shape().get(), a->shape().get());
  ProblemOptions grid = options;
  grid.discretisation = Discretisation::grid;
  EXPECT_NE(MotionProblem::create(next, grid, a->shape())->shape().get(), a->shape().get());
  // A problem built alone for the same window has a shape equal to the shared one.
  expect_same_shape(*MotionProblem::create(next, options)->shape(), *a->shape());

  const ProblemShape* address = a->shape().get();
  const ProblemShape before = *a->shape();  // a deep copy
  const auto structures = [](MotionProblem& p) {
    std::vector<int> jr(static_cast<std::size_t>(p.jacobian_nonzeros())), jc(jr.size()),
        hr(static_cast<std::size_t>(p.hessian_nonzeros())), hc(hr.size());
    p.jacobian_structure(jr.data(), jc.data());
    p.hessian_structure(hr.data(), hc.data());
    return std::make_tuple(jr, jc, hr, hc);
  };
  const auto structures_before = structures(*a);
  const Eigen::VectorXd z_first =
      perturbed(*a, a->variables(test::standing_guess(first, first.cut.x)), 4);
  a->update_margins(z_first.data(), true);
  ASSERT_TRUE(a->rebase(next, true));
  EXPECT_FALSE(a->rebase(shorter));
  ASSERT_TRUE(a->rebase(first, false));
  ASSERT_TRUE(a->rebase(next, false));
  EXPECT_EQ(a->shape().get(), address);
  EXPECT_EQ(b->shape().get(), address);
  expect_same_shape(*a->shape(), before);
  EXPECT_TRUE(structures(*a) == structures_before);
  // The data did change: a, re-based onto the next window, evaluates as b, built for it.
  const Eigen::VectorXd z = perturbed(*b, b->variables(test::standing_guess(next, next.cut.x)), 9);
  expect_same_problem(*a, *b, z);
}

// solve() never throws for a failed solve (its header's promise): a start where the contact
// distribution is singular (every force share zero: the margins cannot be measured there) ends
// with a status saying so, before IPOPT starts.
TEST(Window, ASolveWhoseMarginsCannotBeMeasuredFailsWithAStatusNotAnException) {
  const Scenario s = test::moving_window(MCPC_CONFIG_DIR, 0.3, 3);
  ProblemOptions options;
  options.threads = 1;
  const auto problem = MotionProblem::create(s, options);
  Eigen::VectorXd z = problem->variables(test::standing_guess(s, s.cut.x));
  const std::vector<VariableKey> keys = variable_keys(*problem);
  int zeroed = 0;
  for (std::size_t j = 0; j < keys.size(); ++j)
    if (keys[j].kind == VariableKey::share_start || keys[j].kind == VariableKey::share_end) {
      z(static_cast<Eigen::Index>(j)) = 0.0;
      ++zeroed;
    }
  ASSERT_GT(zeroed, 0);
  EXPECT_THROW(problem->update_margins(z.data(), true), std::runtime_error);
  SolveResult r;
  EXPECT_NO_THROW(r = solve(*problem, z, SolveSettings{}));
  EXPECT_FALSE(r.success);
  EXPECT_EQ(r.status.rfind("Margins_Not_Evaluable", 0), 0u) << r.status;
  EXPECT_EQ(r.iterations, 0);
}

// The kick's hand placement has free components (κ = 0 for x, y, yaw): their columns.
TEST(Window, FreePlacementComponentDerivativesMatchFiniteDifferences) {
  const Scenario s = shipped_scenario("kick_hand_on_table");
  ProblemOptions options;
  options.threads = 2;
  auto problem = MotionProblem::create(s, options);
  TrajectoryGuess guess = test::standing_guess(s, test::half_sitting_coordinates(s.robot));
  const Eigen::VectorXd z0 = problem->variables(guess);
  for (auto& pose : guess.placements) pose += Eigen::Matrix<double, 6, 1>::Constant(0.01);
  const Eigen::VectorXd z1 = problem->variables(guess);
  std::vector<int> columns;
  for (int j = 0; j < z0.size(); ++j)
    if (z0(j) != z1(j)) columns.push_back(j);
  ASSERT_EQ(columns.size(), 3u);  // x, y, yaw of right_hand_on_table
  // A posture with the hand near the table (its rows are far from constant there) would need a
  // plan; the standing posture perturbed gives non-zero derivatives of the contact rows all the
  // same, as the hand's error depends on its placement's free components.
  const Eigen::VectorXd z = perturbed(*problem, z0, 17);
  expect_derivatives_match_differences(*problem, z, columns);
}

// The weight shift planned once for the solve tests below.
class WeightShiftWindowSolves : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    full_ = new Scenario(shipped_scenario("weight_shift"));
    SolveSettings settings;
    offline_ = new PlanningOutcome(plan_scenario(*full_, ProblemOptions{}, settings));
    ASSERT_TRUE(offline_->result.success) << offline_->result.status;
  }
  static void TearDownTestSuite() {
    delete offline_;
    delete full_;
  }
  static SolveSettings settings() {
    SolveSettings s;
    s.max_iterations = 1000;
    return s;
  }
  // Plans and verifies the window; checks that its plan starts at its state.
  static PlanningOutcome plan_and_verify(const Window& window, const WarmStart* warm = nullptr) {
    PlanningOutcome outcome = plan_window(window, ProblemOptions{}, settings(), warm);
    const SolveResult& r = outcome.result;
    std::printf(
        "window at %.3f s (phases %d..%d): %s, %d iterations, %.2f s; %d variables, %d "
        "rows\n",
        window.start_time_s, window.first_phase, window.first_phase + window.phase_count - 1,
        r.status.c_str(), r.iterations, r.seconds, outcome.variables, outcome.constraints);
    EXPECT_TRUE(r.success) << r.status;
    const VerificationReport report = verify_plan(outcome.plan, window.scenario, 1000.0);
    EXPECT_TRUE(report.passed) << format_report(report, window.scenario);
    EXPECT_FALSE(report.family(ConstraintFamily::start_state).violated());
    EXPECT_GT(report.family(ConstraintFamily::start_state).checks, 0);
    return outcome;
  }
  static double boundary() { return offline_->plan.phases[0].duration_s; }

  static Scenario* full_;
  static PlanningOutcome* offline_;
};
Scenario* WeightShiftWindowSolves::full_ = nullptr;
PlanningOutcome* WeightShiftWindowSolves::offline_ = nullptr;

TEST_F(WeightShiftWindowSolves, PlanAndVerifyFromThePlansOwnState) {
  const Plan& plan = offline_->plan;
  // Inside the double support (the window reaches the scenario's end), inside the single support.
  for (const double t : {0.5 * boundary(), boundary() + 0.4}) {
    const Window window = make_window(*full_, plan, *full_, t, nullptr);
    EXPECT_DOUBLE_EQ(window.start_time_s, t);
    EXPECT_EQ(window.first_phase, t < boundary() ? 0 : 1);
    EXPECT_EQ(window.phase_count, t < boundary() ? 2 : 1);
    const PlanningOutcome outcome = plan_and_verify(window);
    EXPECT_TRUE(outcome.plan.window.active);
    // The terminal condition: the window ends at rest (its last phase's p6 = p7 = p8, rows held
    // within 1e-6 each).
    const Eigen::MatrixXd& last = outcome.plan.phases.back().control_points;
    EXPECT_LT((last.col(7) - last.col(6)).lpNorm<Eigen::Infinity>(), 1e-5);
    EXPECT_LT((last.col(8) - last.col(7)).lpNorm<Eigen::Infinity>(), 1e-5);
    EXPECT_EQ(outcome.plan.window.first_phase, window.first_phase);
    EXPECT_DOUBLE_EQ(outcome.plan.window.start_time_s, t);
  }
}

TEST_F(WeightShiftWindowSolves, LessThanSixtyMillisecondsLeftStartsAtTheNextBoundary) {
  const Window window = make_window(*full_, offline_->plan, *full_, boundary() - 0.03, nullptr);
  EXPECT_TRUE(window.at_boundary);
  EXPECT_EQ(window.first_phase, 1);
  EXPECT_NEAR(window.start_time_s, boundary(), 1e-12);
  // The right foot leaves at that boundary: it is the ground its swing rows start from.
  EXPECT_EQ(window.scenario.placement_before(0, 0), 0);
  const double end = offline_->plan.duration();
  EXPECT_THROW(make_window(*full_, offline_->plan, *full_, end - 0.01, nullptr),
               std::invalid_argument);
  EXPECT_THROW(make_window(*full_, offline_->plan, *full_, end + 0.5, nullptr),
               std::invalid_argument);
}

// A measured state: the swing leg faster than planned (consistent with the stance foot), written
// and read back as a CSV row of `mcpc sample`; the window's plan.json read back gives its cut, and
// its samples start at that state.
TEST_F(WeightShiftWindowSolves, PlanAndVerifyFromAPerturbedStateThroughTheFiles) {
  const Plan& plan = offline_->plan;
  const double t = boundary() + 0.3;
  PlanSampler sampler(plan, *full_);
  State state = state_from_sample(sampler.sample(t));
  state.t_s = t;
  const std::vector<std::string> joints = full_->robot.model.joint_names();
  // 0.2 rad/s more on every joint of the swing leg, each away from its nearer position limit
  // (towards it, the hip's roll, near its limit in this support, could not stop in time).
  const model::Model& model = full_->robot.model;
  for (std::size_t j = 0; j < joints.size(); ++j)
    if (joints[j].rfind("RLEG", 0) == 0) {
      const auto e = static_cast<Eigen::Index>(j);
      const model::JointLimits& lim = model.limits[j];
      state.v(e) += state.q(e) - lim.position_min < lim.position_max - state.q(e) ? 0.2 : -0.2;
    }
  // The state as one row of the sample CSV (the columns a user gives).
  const std::filesystem::path dir =
      std::filesystem::temp_directory_path() / ("mcpc_windows_" + std::to_string(::getpid()));
  std::filesystem::create_directories(dir);
  {
    std::ofstream out(dir / "state.csv");
    out << "t_s,base_x,base_y,base_z,base_qw,base_qx,base_qy,base_qz,base_vx,base_vy,base_vz,"
           "base_wx,base_wy,base_wz";
    for (const std::string& joint : joints) out << ",q_" << joint << ",v_" << joint;
    out << "\n";
    out.precision(17);
    const Eigen::Quaterniond q(state.base.R);
    out << state.t_s << ',' << state.base.p(0) << ',' << state.base.p(1) << ',' << state.base.p(2)
        << ',' << q.w() << ',' << q.x() << ',' << q.y() << ',' << q.z();
    for (int i = 0; i < 3; ++i) out << ',' << state.base.v(i);
    for (int i = 0; i < 3; ++i) out << ',' << state.base.w(i);
    for (std::size_t j = 0; j < joints.size(); ++j)
      out << ',' << state.q(static_cast<Eigen::Index>(j)) << ','
          << state.v(static_cast<Eigen::Index>(j));
    out << "\n";
  }
  const State given = read_state_csv((dir / "state.csv").string(), *full_);
  EXPECT_FALSE(given.has_accelerations);
  EXPECT_LT((given.v - state.v).norm(), 1e-12);
  const Window window = make_window(*full_, plan, *full_, t, &given);
  ASSERT_EQ(window.corrections.size(), 1u);
  EXPECT_EQ(window.corrections[0].contact, "left_foot");
  // The swing leg does not move the stance foot: the plan's own small slide is kept.
  EXPECT_LT(window.corrections[0].slide_mps, 5e-3);
  EXPECT_FALSE(window.corrections[0].projected);
  EXPECT_EQ(window.velocity_correction, 0.0);
  const PlanningOutcome outcome = plan_and_verify(window);
  write_plan(outcome.plan, (dir / "plan.json").string());
  Scenario reread;
  const Plan window_plan = read_plan((dir / "plan.json").string(), reread);
  ASSERT_TRUE(reread.cut.active);
  EXPECT_EQ(reread.phases.size(), 1u);
  EXPECT_TRUE(verify_plan(window_plan, reread, 1000.0).passed);
  std::ostringstream csv;
  write_samples_csv(csv, window_plan, reread, 200.0);
  std::istringstream lines(csv.str());
  std::string header, first;
  std::getline(lines, header);
  std::getline(lines, first);
  {
    std::ofstream out(dir / "first.csv");
    out << header << "\n" << first << "\n";
  }
  const State sampled = read_state_csv((dir / "first.csv").string(), *full_);
  EXPECT_LT((sampled.q - given.q).cwiseAbs().maxCoeff(), 1e-6);
  EXPECT_LT((sampled.v - given.v).cwiseAbs().maxCoeff(), 1e-6);
  EXPECT_LT((sampled.base.p - given.base.p).cwiseAbs().maxCoeff(), 1e-6);
  EXPECT_LT((sampled.base.v - given.base.v).cwiseAbs().maxCoeff(), 1e-6);
  EXPECT_LT((sampled.base.w - given.base.w).cwiseAbs().maxCoeff(), 1e-6);
  std::filesystem::remove_all(dir);
}

TEST_F(WeightShiftWindowSolves, AStateThatSlidesAStanceSoleIsRefusedNamingIt) {
  PlanSampler sampler(offline_->plan, *full_);
  State state = state_from_sample(sampler.sample(boundary() + 0.3));
  state.base.v.x() += 0.5;  // the whole robot sliding on its stance foot
  try {
    (void)make_window(*full_, offline_->plan, *full_, boundary() + 0.3, &state);
    FAIL() << "a sliding state was accepted";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("left_foot"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("slides"), std::string::npos) << e.what();
  }
  // A small slide is projected away and reported.
  state.base.v.x() -= 0.49;
  const Window window = make_window(*full_, offline_->plan, *full_, boundary() + 0.3, &state);
  ASSERT_EQ(window.corrections.size(), 1u);
  EXPECT_NEAR(window.corrections[0].slide_mps, 0.01, 3e-3);
  EXPECT_TRUE(window.corrections[0].projected);
  EXPECT_GT(window.velocity_correction, 1e-3);
  // After the projection the stance sole does not slide: the window plans and verifies.
  plan_and_verify(window);
}

// The window's guess follows the executing plan: its first phase starts at the plan's state at t
// and ends at the plan's position, velocity and acceleration at that phase's end, so the next
// phase (its shared control points computed from that end) is the executing plan's own.
TEST_F(WeightShiftWindowSolves, TheGuessEndsItsFirstPhaseWhereTheExecutingPlanDoes) {
  const Window window = make_window(*full_, offline_->plan, *full_, 0.4 * boundary(), nullptr);
  const auto problem = MotionProblem::create(window.scenario, ProblemOptions{});
  const Plan guess = problem->plan(problem->variables(window.guess).data());
  PlanSampler from_guess(guess, window.scenario), from_plan(offline_->plan, *full_);
  const double T0 = guess.phases[0].duration_s;
  EXPECT_NEAR(T0, 0.6 * boundary(), 1e-9);
  for (const double tau : {T0 - 1e-9, T0 + 0.3 * guess.phases[1].duration_s}) {
    const PlanSample a = from_guess.sample(tau);
    const PlanSample b = from_plan.sample(0.4 * boundary() + tau);
    EXPECT_LT((a.x - b.x).cwiseAbs().maxCoeff(), 1e-7) << "at " << tau;
    EXPECT_LT((a.dx - b.dx).cwiseAbs().maxCoeff(), 1e-6) << "at " << tau;
    EXPECT_LT((a.ddx - b.ddx).cwiseAbs().maxCoeff(), 1e-5) << "at " << tau;
  }
}

// The same problem, warm from its own solution (a certified one: a stalled cold solve is first
// continued warm): the solve stops at once. The warm start is an
// acceptable point by IPOPT's own test, which IPOPT makes only after a first step (and a step from
// a solution is not small where the Gauss–Newton Hessian is nearly flat: it took 4 iterations on
// the grid and 10 with taylor to come back); SolveSettings::accept_warm_start makes that test at
// the warm start itself. On the grid discretisation the bounds have no truncation margins; with
// taylor the problem keeps the margins re-measured at the last round's solution, which that
// solution meets within the acceptable violation when they have settled.
PlanningOutcome solve_window_twice(const Window& window, Discretisation discretisation,
                                   SolveSettings settings, PlanningOutcome& cold) {
  ProblemOptions options;
  options.discretisation = discretisation;
  const auto problem = MotionProblem::create(window.scenario, options);
  cold = plan_window(window, *problem, settings);
  EXPECT_TRUE(cold.result.success) << cold.result.status;
  settings.measure_start_margins = false;
  if (cold.result.status == "Feasible_Cost_Stalled") {
    // Not a solution (optimality not certified): the warm re-solve goes on from there. Once.
    cold = plan_window(window, *problem, settings, &cold.result.solution);
    std::printf("stalled cold solve continued warm: %d iterations (%s)\n", cold.result.iterations,
                cold.result.status.c_str());
    EXPECT_TRUE(cold.result.success) << cold.result.status;
  }
  PlanningOutcome warm = plan_window(window, *problem, settings, &cold.result.solution);
  std::printf("%s: cold %d iterations (%s), warm from its solution %d (%s)\n",
              discretisation == Discretisation::grid ? "grid" : "taylor", cold.result.iterations,
              cold.result.status.c_str(), warm.result.iterations, warm.result.status.c_str());
  // What a solve costs beyond its iterations (IPOPT's application, the KKT solver's analysis,
  // iteration 0): the warm solve's time outside the NLP's evaluations.
  const SolveResult& w = warm.result;
  std::printf(
      "  warm solve %.1f ms: NLP evaluations %.1f ms, the rest (IPOPT and its set-up) %.1f ms\n",
      1e3 * w.seconds, 1e3 * (w.times.intervals + w.times.rest), 1e3 * w.solver_seconds);
  EXPECT_TRUE(warm.result.success) << warm.result.status;
  EXPECT_LE(warm.result.iterations, 3);
  EXPECT_NEAR(warm.result.cost, cold.result.cost, 1e-3 * std::abs(cold.result.cost));
  return warm;
}

TEST_F(WeightShiftWindowSolves,
       AGridWindowReSolvedWarmFromItsOwnSolutionStopsWithinThreeIterations) {
  const Window window = make_window(*full_, offline_->plan, *full_, 0.5 * boundary(), nullptr);
  PlanningOutcome cold;
  solve_window_twice(window, Discretisation::grid, settings(), cold);
}

TEST_F(WeightShiftWindowSolves,
       ATaylorWindowReSolvedWarmFromItsOwnSolutionStopsWithinThreeIterations) {
  const Window window = make_window(*full_, offline_->plan, *full_, 0.5 * boundary(), nullptr);
  PlanningOutcome cold;
  const PlanningOutcome warm = solve_window_twice(window, Discretisation::taylor, settings(), cold);
  EXPECT_TRUE(verify_plan(warm.plan, window.scenario, 1000.0).passed);
}

// A solver session (IPOPT's application and the KKT analyses kept between solves of a problem)
// changes no result: a window solved cold, then warm from a slightly shifted solution, takes the
// same iterations to the same point with a session as without; with it, the second solve's KKT
// structure is answered by the kept analysis.
TEST_F(WeightShiftWindowSolves, ASolverSessionKeepsTheKktAnalysisAndChangesNoResult) {
  const Window window = make_window(*full_, offline_->plan, *full_, 0.5 * boundary(), nullptr);
  ProblemOptions options;
  options.discretisation = Discretisation::grid;
  SolveSettings s = settings();
  s.hessian = Hessian::gauss_newton;
  s.accept_warm_start = false;  // the warm solve takes steps
  const auto run = [&](SolverSession* session) {
    const auto problem = MotionProblem::create(window.scenario, options);
    const PlanningOutcome cold = plan_window(window, *problem, s, nullptr, session);
    EXPECT_TRUE(cold.result.success) << cold.result.status;
    WarmStart from = cold.result.solution;
    for (Eigen::Index j = 0; j < from.z.size(); j += 7) from.z(j) += 1e-4;
    const PlanningOutcome warm = plan_window(window, *problem, s, &from, session);
    EXPECT_TRUE(warm.result.success) << warm.result.status;
    return std::make_pair(cold.result, warm.result);
  };
  SolverSession session;
  const auto [cold_kept, warm_kept] = run(&session);
  const auto [cold_fresh, warm_fresh] = run(nullptr);
  std::printf(
      "cold %d iterations (%d without the session), warm %d (%d); KKT analyses %d, %d "
      "answered by a kept one; warm %.1f ms (%.1f ms)\n",
      cold_kept.iterations, cold_fresh.iterations, warm_kept.iterations, warm_fresh.iterations,
      session.kkt_analyses(), session.kkt_reused(), 1e3 * warm_kept.seconds,
      1e3 * warm_fresh.seconds);
  EXPECT_EQ(session.solves(), 2);
  EXPECT_GE(session.kkt_reused(), 1);
  EXPECT_EQ(cold_kept.iterations, cold_fresh.iterations);
  EXPECT_EQ(warm_kept.iterations, warm_fresh.iterations);
  EXPECT_EQ(warm_kept.status, warm_fresh.status);
  EXPECT_NEAR(warm_kept.cost, warm_fresh.cost, 1e-9 * std::abs(warm_fresh.cost));
  EXPECT_LT((warm_kept.solution.z - warm_fresh.solution.z).lpNorm<Eigen::Infinity>(), 1e-9);
}

// The same warm start, not accepted at the start: IPOPT steps off the solution first (the
// behaviour accept_warm_start exists for), and still stops acceptable, at the same cost.
TEST_F(WeightShiftWindowSolves, AWarmStartNotAcceptedAtTheStartStepsOffAndComesBack) {
  const Window window = make_window(*full_, offline_->plan, *full_, 0.5 * boundary(), nullptr);
  ProblemOptions options;
  options.discretisation = Discretisation::grid;
  const auto problem = MotionProblem::create(window.scenario, options);
  const PlanningOutcome cold = plan_window(window, *problem, settings());
  ASSERT_TRUE(cold.result.success) << cold.result.status;
  SolveSettings s = settings();
  s.accept_warm_start = false;
  s.acceptable_iterations = 1;
  const PlanningOutcome warm = plan_window(window, *problem, s, &cold.result.solution);
  EXPECT_TRUE(warm.result.success) << warm.result.status;
  EXPECT_GE(warm.result.iterations, 1);
  EXPECT_NE(warm.result.status, "Warm_Start_Acceptable");
}

// The receding horizon's step: the next window, 0.1 s later, from the executing window's plan;
// its solution shifted onto it by the keys (shift.hpp). Every row and every variable but the first
// phase's map; the first phase's control points come from the executing plan, its end matched
// exactly (window.cpp: the next phase's start stays where the solution has it). Warm, the window
// takes fewer iterations than cold (the counts are printed; docs/windows.md has them) and its plan
// verifies.
TEST_F(WeightShiftWindowSolves,
       AWindowShiftedByATenthOfASecondSolvesWarmInFewerIterationsThanCold) {
  const double t = 0.4 * boundary();
  const Window first = make_window(*full_, offline_->plan, *full_, t, nullptr);
  const PlanningOutcome executing = plan_and_verify(first);
  ASSERT_TRUE(executing.result.solution.valid());
  const Window next = make_window(*full_, executing.plan, first.scenario, t + 0.1, nullptr);
  EXPECT_EQ(next.first_phase, 0);
  EXPECT_NEAR(next.start_time_s, t + 0.1, 1e-12);
  const auto from = MotionProblem::create(first.scenario, ProblemOptions{});
  const auto to = MotionProblem::create(next.scenario, ProblemOptions{});
  ASSERT_EQ(from->variable_count(), to->variable_count());
  ShiftReport report;
  const WarmStart warm =
      shift(executing.result.solution, *from, *to, to->variables(next.guess), &report);
  std::printf("shift: %d of %d variables and %d of %d rows mapped\n", report.variables_mapped,
              report.variables, report.rows_mapped, report.rows);
  // Everything but the first phase's control points, duration and start shares (they describe a
  // remainder that starts 0.1 s later) maps: 6 points per free coordinate, 1 duration, 2 shares.
  const int coordinates = full_->coordinate_count();
  int free_coordinates = 0;
  for (int c = 0; c < coordinates; ++c)
    free_coordinates += c < 6 || !full_->locked[static_cast<std::size_t>(c - 6)];
  EXPECT_EQ(report.variables - report.variables_mapped, 6 * free_coordinates + 1 + 2);
  EXPECT_EQ(report.rows_mapped, report.rows);
  // The two start shares are the previous solution's, interpolated along their phase.
  EXPECT_EQ(report.shares_interpolated, 2);
  const PlanningOutcome cold = plan_and_verify(next);
  const PlanningOutcome warmed = plan_and_verify(next, &warm);
  std::printf("shifted window: cold %d iterations (%.2f s, %s), warm %d iterations (%.2f s, %s)\n",
              cold.result.iterations, cold.result.seconds, cold.result.status.c_str(),
              warmed.result.iterations, warmed.result.seconds, warmed.result.status.c_str());
  EXPECT_LT(warmed.result.iterations, cold.result.iterations);
}

// solve()'s deadline: IPOPT stopped at its iterate, the result saying so (never an exception).
TEST_F(WeightShiftWindowSolves, ADeadlineStopsTheSolveAndSaysSo) {
  const Window window = make_window(*full_, offline_->plan, *full_, 0.5 * boundary(), nullptr);
  SolveSettings s = settings();
  s.deadline_s = 1e-3;
  const PlanningOutcome outcome = plan_window(window, ProblemOptions{}, s);
  EXPECT_TRUE(outcome.result.deadline);
  EXPECT_TRUE(outcome.result.status == "Deadline_Feasible" ||
              outcome.result.status == "Deadline_Infeasible")
      << outcome.result.status;
  EXPECT_EQ(outcome.result.success, outcome.result.status == "Deadline_Feasible");
  EXPECT_LE(outcome.result.iterations, 2);
  // The iterates were recorded; a feasible stop returns a feasible one.
  EXPECT_GE(outcome.result.best.recorded, 1);
  if (outcome.result.success) {
    EXPECT_TRUE(outcome.result.best.found);
  }
}

constexpr int kCap = 30;

// The iteration cap (like the deadline) returns the round's best feasible iterate, not the last:
// every iterate IPOPT accepted in its regular mode is recorded (progress' row_violation), and the
// point returned is the feasible one of lowest cost among them — here an earlier one, IPOPT's
// last iterate costing more — with its iteration, violation and cost in the result.
TEST_F(WeightShiftWindowSolves, AnIterationCapReturnsTheBestFeasibleIterateNotTheLast) {
  const Window window = make_window(*full_, offline_->plan, *full_, 0.5 * boundary(), nullptr);
  ProblemOptions options;
  options.discretisation = Discretisation::grid;
  const auto problem = MotionProblem::create(window.scenario, options);
  SolveSettings s = settings();
  s.max_iterations = kCap;
  struct Seen {
    int iteration;
    double cost, violation;
  };
  std::vector<Seen> seen;
  s.progress = [&](const SolveProgress& p) {
    seen.push_back({p.iteration, p.cost, p.row_violation});
  };
  const PlanningOutcome outcome = plan_window(window, *problem, s);
  const SolveResult& r = outcome.result;
  const BestIterate& best = r.best;
  std::printf(
      "cap %d: %s; %d iterates recorded of %zu; best feasible at %d (cost %.6g, violation "
      "%.2e), last cost %.6g; returned: %s\n",
      kCap, r.status.c_str(), best.recorded, seen.size(), best.iteration, best.cost, best.violation,
      seen.back().cost, best.returned ? "the best" : "the last");
  EXPECT_EQ(r.status, "Maximum_Iterations_Exceeded");
  ASSERT_TRUE(best.found);
  // Every iterate of the regular mode was recorded (no restoration phase here).
  EXPECT_EQ(best.recorded, static_cast<int>(seen.size()));
  const Seen* cheapest = nullptr;
  for (const Seen& e : seen)
    if (e.violation >= 0.0 && e.violation <= 1e-6 && (!cheapest || e.cost < cheapest->cost))
      cheapest = &e;
  ASSERT_NE(cheapest, nullptr);
  EXPECT_EQ(best.iteration, cheapest->iteration);
  EXPECT_EQ(best.cost, cheapest->cost);
  EXPECT_LE(best.violation, 1e-6);
  // The last iterate is not the best here: the point returned is the earlier one.
  EXPECT_GT(seen.back().cost, best.cost);
  EXPECT_TRUE(best.returned);
  // The point returned is that iterate: its cost, and every row and bound holding there.
  ASSERT_TRUE(r.solution.valid());
  double f = 0.0;
  ASSERT_TRUE(problem->objective(r.solution.z.data(), f));
  EXPECT_EQ(f, best.cost);
  EXPECT_EQ(r.cost, best.cost);
  EXPECT_TRUE(worst_rows(*problem, r.solution.z).empty());
  const int n = problem->variable_count(), m = problem->constraint_count();
  Eigen::VectorXd zl(n), zu(n), gl(m), gu(m);
  problem->bounds(zl.data(), zu.data(), gl.data(), gu.data());
  EXPECT_LE((r.solution.z - zu).maxCoeff(), 1e-6);
  EXPECT_LE((zl - r.solution.z).maxCoeff(), 1e-6);
}

}  // namespace
}  // namespace mcpc::planner
