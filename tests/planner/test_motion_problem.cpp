// The NLP: its Jacobian and gradient against finite differences (with the structure containing
// every non-zero), and small problems that IPOPT solves.
#include <gtest/gtest.h>

#include <Eigen/Eigenvalues>
#include <atomic>
#include <cmath>
#include <cstdio>
#include <map>
#include <random>
#include <set>
#include <thread>

#include "mcpc/planner/ipopt_solver.hpp"
#include "mcpc/planner/motion_problem.hpp"
#include "mcpc/planner/verify.hpp"
#include "nlp_test_support.hpp"
#include "solve_test_support.hpp"

namespace mcpc::planner {
namespace {

using test::legs_scenario;
using test::plan_and_verify;
using test::shipped_scenario;

Eigen::VectorXd perturbed_start(const MotionProblem& problem, const Scenario& s, unsigned seed) {
  return test::perturbed_within_bounds(
      problem, problem.variables(test::standing_guess(s, test::half_sitting_coordinates(s.robot))),
      seed);
}

void expect_jacobian_matches_differences(const Discretisation discretisation, int order = 5) {
  const Scenario s = legs_scenario(MCPC_CONFIG_DIR, {{0, 1}, {1}});
  ProblemOptions options;
  options.discretisation = discretisation;
  options.taylor_order = order;
  options.threads = 2;
  auto problem = MotionProblem::create(s, options);
  const int n = problem->variable_count(), m = problem->constraint_count();
  const Eigen::VectorXd z = perturbed_start(*problem, s, 7);
  std::vector<int> rows(static_cast<std::size_t>(problem->jacobian_nonzeros())), cols(rows.size());
  problem->jacobian_structure(rows.data(), cols.data());
  Eigen::VectorXd values(rows.size());
  ASSERT_TRUE(problem->jacobian(z.data(), values.data()));
  const test::DenseMatrix jacobian = test::dense(rows, cols, values, m, n);
  const Eigen::MatrixXd& J = jacobian.values;
  const auto& structural = jacobian.structural;
  // Central differences: truncation O(h²) and rounding O(ε/h) balance at h ≈ ε^(1/3) ≈ 6e-6;
  // the error is then about ε^(2/3) ≈ 4e-11 relative to the second derivatives' scale, so 1e-5
  // of a row's largest entry (rows are scaled to O(1)) leaves a wide berth and still catches a
  // wrong entry.
  const double h = 6e-6;
  Eigen::VectorXd gp(m), gm(m), zp = z, zm = z;
  double worst = 0.0;
  int wrong_structure = 0;
  Eigen::VectorXd row_scale = J.cwiseAbs().rowwise().maxCoeff().cwiseMax(1.0);
  for (int j = 0; j < n; ++j) {
    zp(j) = z(j) + h;
    zm(j) = z(j) - h;
    ASSERT_TRUE(problem->constraints(zp.data(), gp.data()));
    ASSERT_TRUE(problem->constraints(zm.data(), gm.data()));
    zp(j) = zm(j) = z(j);
    const Eigen::VectorXd fd = (gp - gm) / (2 * h);
    for (int r = 0; r < m; ++r) {
      const double error = std::abs(fd(r) - J(r, j)) / row_scale(r);
      if (error > worst) worst = error;
      if (!structural(r, j) && std::abs(fd(r)) > 1e-6 * row_scale(r)) ++wrong_structure;
      if (error > 1e-5)
        ADD_FAILURE() << "row " << r << " (" << problem->describe(r).family << ", "
                      << problem->describe(r).what << ", phase " << problem->describe(r).phase
                      << ") column " << j << ": analytic " << J(r, j) << ", differences " << fd(r);
      if (::testing::Test::HasFailure() && error > 1e-5) return;
    }
  }
  std::printf("%d variables, %d rows, %d non-zeros; worst relative Jacobian error %.2e\n", n, m,
              problem->jacobian_nonzeros(), worst);
  EXPECT_EQ(wrong_structure, 0) << "non-zeros outside the structure";
}

TEST(MotionProblem, TaylorJacobianMatchesFiniteDifferences) {
  expect_jacobian_matches_differences(Discretisation::taylor);
}

TEST(MotionProblem, EveryCompiledOrderHasAnExactJacobian) {
  for (const int order : kTaylorOrders) {
    if (order == 5) continue;  // above
    SCOPED_TRACE("order " + std::to_string(order));
    expect_jacobian_matches_differences(Discretisation::taylor, order);
  }
}

TEST(MotionProblem, GridJacobianMatchesFiniteDifferences) {
  expect_jacobian_matches_differences(Discretisation::grid);
}

TEST(MotionProblem, GradientMatchesFiniteDifferences) {
  const Scenario s = legs_scenario(MCPC_CONFIG_DIR, {{0, 1}, {1}});
  auto problem = MotionProblem::create(s, {});
  const int n = problem->variable_count();
  const Eigen::VectorXd z = perturbed_start(*problem, s, 11);
  Eigen::VectorXd grad(n);
  ASSERT_TRUE(problem->gradient(z.data(), grad.data()));
  const double h = 6e-6;
  Eigen::VectorXd zp = z, zm = z;
  const double scale = std::max(1.0, grad.cwiseAbs().maxCoeff());
  for (int j = 0; j < n; ++j) {
    double fp = 0, fm = 0;
    zp(j) = z(j) + h;
    zm(j) = z(j) - h;
    ASSERT_TRUE(problem->objective(zp.data(), fp));
    ASSERT_TRUE(problem->objective(zm.data(), fm));
    zp(j) = zm(j) = z(j);
    EXPECT_NEAR((fp - fm) / (2 * h), grad(j), 1e-5 * scale) << "variable " << j;
  }
}

// Each interval's share of the cost and its gradient is summed in interval order after the
// parallel evaluation: the same bits on one thread and on three (whichever thread takes which
// interval), so a plan does not depend on the machine's cores.
TEST(MotionProblem, TheEvaluationIsTheSameOnAnyNumberOfThreads) {
  const Scenario s = legs_scenario(MCPC_CONFIG_DIR, {{0, 1}, {1}});
  ProblemOptions one, three;
  one.threads = 1;
  three.threads = 3;
  auto a = MotionProblem::create(s, one);
  auto b = MotionProblem::create(s, three);
  const int n = a->variable_count(), m = a->constraint_count();
  for (int seed = 0; seed < 4; ++seed) {
    const Eigen::VectorXd z = perturbed_start(*a, s, 20 + seed);
    double fa = 0.0, fb = 0.0;
    Eigen::VectorXd ga(n), gb(n), ca(m), cb(m), ja(a->jacobian_nonzeros()), jb(ja.size());
    ASSERT_TRUE(a->objective(z.data(), fa) && b->objective(z.data(), fb));
    ASSERT_TRUE(a->gradient(z.data(), ga.data()) && b->gradient(z.data(), gb.data()));
    ASSERT_TRUE(a->constraints(z.data(), ca.data()) && b->constraints(z.data(), cb.data()));
    ASSERT_TRUE(a->jacobian(z.data(), ja.data()) && b->jacobian(z.data(), jb.data()));
    EXPECT_EQ(fa, fb);
    EXPECT_TRUE(ga == gb) << (ga - gb).cwiseAbs().maxCoeff();
    EXPECT_TRUE(ca == cb);
    EXPECT_TRUE(ja == jb);
  }
}

// The problem keeps its own copy of the scenario: built from one that is then destroyed (and its
// memory reused by another), it evaluates and plans bit for bit as a problem whose scenario lives.
TEST(MotionProblem, TheProblemOwnsItsScenario) {
  ProblemOptions options;
  options.threads = 2;
  const Scenario kept = legs_scenario(MCPC_CONFIG_DIR, {{0, 1}, {1}});
  auto reference = MotionProblem::create(kept, options);
  std::unique_ptr<MotionProblem> problem;
  {
    const Scenario gone = legs_scenario(MCPC_CONFIG_DIR, {{0, 1}, {1}});
    problem = MotionProblem::create(gone, options);
  }
  const Scenario other = legs_scenario(MCPC_CONFIG_DIR, {{1}, {0, 1}, {0}}, 0.9);
  ASSERT_EQ(problem->scenario().phases.size(), 2u);
  const Eigen::VectorXd z = perturbed_start(*reference, kept, 31);
  double f = 0.0, f_ref = 0.0;
  Eigen::VectorXd g(problem->constraint_count()), g_ref(g.size()),
      jac(problem->jacobian_nonzeros()), jac_ref(jac.size());
  ASSERT_TRUE(problem->objective(z.data(), f) && reference->objective(z.data(), f_ref));
  ASSERT_TRUE(problem->constraints(z.data(), g.data()) &&
              reference->constraints(z.data(), g_ref.data()));
  ASSERT_TRUE(problem->jacobian(z.data(), jac.data()) &&
              reference->jacobian(z.data(), jac_ref.data()));
  EXPECT_EQ(f, f_ref);
  EXPECT_TRUE(g == g_ref);
  EXPECT_TRUE(jac == jac_ref);
  const Plan plan = problem->plan(z.data()), plan_ref = reference->plan(z.data());
  ASSERT_EQ(plan.phases.size(), plan_ref.phases.size());
  for (std::size_t k = 0; k < plan.phases.size(); ++k)
    EXPECT_TRUE(plan.phases[k].control_points == plan_ref.phases[k].control_points);
  EXPECT_EQ(problem->describe(problem->constraint_count() - 1).what,
            reference->describe(reference->constraint_count() - 1).what);
}

// plan() is a const read: called while another thread evaluates the problem at other points, it
// returns the plan at its own z every time (the evaluation's loaded control points are not its).
TEST(MotionProblem, PlanIsAConstReadWhileAnotherThreadEvaluates) {
  const Scenario s = legs_scenario(MCPC_CONFIG_DIR, {{0, 1}, {1}});
  ProblemOptions options;
  options.threads = 1;
  auto problem = MotionProblem::create(s, options);
  const Eigen::VectorXd z = perturbed_start(*problem, s, 41);
  const Plan expected = problem->plan(z.data());
  std::vector<Eigen::VectorXd> others;
  for (unsigned seed = 42; seed < 46; ++seed) others.push_back(perturbed_start(*problem, s, seed));
  std::atomic<bool> stop{false};
  std::atomic<int> evaluations{0};
  std::thread solver([&] {
    Eigen::VectorXd g(problem->constraint_count());
    for (std::size_t i = 0; !stop; ++i) {
      if (!problem->constraints(others[i % others.size()].data(), g.data())) break;
      ++evaluations;
    }
  });
  int mismatches = 0, plans = 0;
  while (evaluations < 40 && plans < 100000) {
    const Plan plan = problem->plan(z.data());
    ++plans;
    for (std::size_t k = 0; k < plan.phases.size(); ++k)
      mismatches += plan.phases[k].control_points != expected.phases[k].control_points ||
                    plan.phases[k].duration_s != expected.phases[k].duration_s;
  }
  stop = true;
  solver.join();
  std::printf("%d plans during %d evaluations at other points\n", plans, evaluations.load());
  EXPECT_GE(evaluations.load(), 40);
  EXPECT_EQ(mismatches, 0);
}

// The cost is its residuals squared plus the time term, and its Gauss–Newton Hessian is 2 JᵀJ with
// J the residuals' Jacobian by central differences (the whole matrix, inside the structure).
void expect_gauss_newton_hessian_matches_differences(Discretisation discretisation) {
  const Scenario s = legs_scenario(MCPC_CONFIG_DIR, {{0, 1}, {1}});
  ProblemOptions options;
  options.discretisation = discretisation;
  options.threads = 2;
  auto problem = MotionProblem::create(s, options);
  const int n = problem->variable_count(), nr = problem->cost_residual_count();
  const Eigen::VectorXd z = perturbed_start(*problem, s, 13);
  Eigen::VectorXd r(nr);
  double f = 0.0, time_cost = 0.0;
  ASSERT_TRUE(problem->cost_residuals(z.data(), r.data()));
  ASSERT_TRUE(problem->objective(z.data(), f));
  for (const PlanPhase& phase : problem->plan(z.data()).phases)
    time_cost += s.cost.time * phase.duration_s;
  EXPECT_NEAR(f, r.squaredNorm() + time_cost, 1e-10 * f);

  std::vector<int> rows(static_cast<std::size_t>(problem->hessian_nonzeros())), cols(rows.size());
  problem->hessian_structure(rows.data(), cols.data());
  Eigen::VectorXd values(rows.size());
  ASSERT_TRUE(problem->hessian(z.data(), values.data()));
  for (std::size_t e = 0; e < rows.size(); ++e)
    ASSERT_GE(rows[e], cols[e]) << "entry " << e << " above the diagonal";
  const test::DenseMatrix hessian = test::dense(rows, cols, values, n, n);
  ASSERT_EQ(static_cast<std::size_t>(hessian.structural.count()), rows.size())
      << "an entry given twice";
  const Eigen::MatrixXd& H = hessian.values;
  const auto& structural = hessian.structural;
  const double h = 6e-6;
  Eigen::MatrixXd J(nr, n);
  Eigen::VectorXd rp(nr), rm(nr), zp = z, zm = z;
  for (int j = 0; j < n; ++j) {
    zp(j) = z(j) + h;
    zm(j) = z(j) - h;
    ASSERT_TRUE(problem->cost_residuals(zp.data(), rp.data()));
    ASSERT_TRUE(problem->cost_residuals(zm.data(), rm.data()));
    zp(j) = zm(j) = z(j);
    J.col(j) = (rp - rm) / (2 * h);
  }
  const Eigen::MatrixXd expected = (2.0 * J.transpose() * J).triangularView<Eigen::Lower>();
  const double scale = std::max(1.0, expected.cwiseAbs().maxCoeff());
  int outside = 0;
  double worst = 0.0;
  for (int a = 0; a < n; ++a)
    for (int b = 0; b <= a; ++b) {
      worst = std::max(worst, std::abs(H(a, b) - expected(a, b)) / scale);
      if (!structural(a, b) && std::abs(expected(a, b)) > 1e-9 * scale) ++outside;
    }
  std::printf("%d variables, %d residuals, %d Hessian entries; worst relative error %.2e\n", n, nr,
              problem->hessian_nonzeros(), worst);
  EXPECT_LT(worst, 1e-6);
  EXPECT_EQ(outside, 0) << "non-zeros outside the structure";
  EXPECT_GT(H.diagonal().maxCoeff(), 0.0);
}

TEST(MotionProblem, TaylorGaussNewtonHessianMatchesDifferencesOfItsResiduals) {
  expect_gauss_newton_hessian_matches_differences(Discretisation::taylor);
}

TEST(MotionProblem, GridGaussNewtonHessianMatchesDifferencesOfItsResiduals) {
  expect_gauss_newton_hessian_matches_differences(Discretisation::grid);
}

// Shares: a contact that persists through a phase end keeps at least minimum_share there; one made
// or broken there is held at zero. The weight shift (both feet, then the left foot alone) has five
// persisting ends: both feet at the start, the left foot at the first phase's end, and the left
// foot at both ends of the second phase.
TEST(MotionProblem, PersistingContactsKeepTheMinimumShare) {
  const Scenario s = legs_scenario(MCPC_CONFIG_DIR, {{0, 1}, {1}});
  for (const double floor : {0.0371, 0.0}) {
    SCOPED_TRACE("minimum share " + std::to_string(floor));
    ProblemOptions options;
    options.minimum_share = floor;
    auto problem = MotionProblem::create(s, options);
    const int n = problem->variable_count(), m = problem->constraint_count();
    Eigen::VectorXd lower(n), upper(n), gl(m), gu(m);
    problem->bounds(lower.data(), upper.data(), gl.data(), gu.data());
    int at_floor = 0, held_at_zero = 0;
    for (int i = 0; i < n; ++i) {
      at_floor += floor > 0.0 && lower(i) == floor && upper(i) == 1.0;
      held_at_zero += lower(i) == 0.0 && upper(i) == 0.0;
    }
    EXPECT_EQ(at_floor, floor > 0.0 ? 5 : 0);
    EXPECT_EQ(held_at_zero, 1);  // the right foot at the first phase's end
  }
}

// Swing rows of a body with a surface on one side only: the kick's hand comes from the air (the
// initial posture) onto the table top in phase 0 and leaves it for the air in phase 4. It keeps its
// clearance above the table all through phase 0 when it starts over it higher than that (the
// shipped posture, the forearm raised), and from the second interval on when it starts lower
// (the arm hanging, beside and below the top: the floor's clearance in the first); only the top
// itself in the landing interval; and above the top all through phase 4 (only the top itself in
// the interval it lifts off in).
TEST(MotionProblem, SwingRowsOfABodyFromOrIntoTheAirKeepClearanceAboveItsSurface) {
  Scenario s = shipped_scenario("kick_hand_on_table");
  const double top = 0.70, c = s.swing_clearance_m, scale = 1.0 / c;  // before any margin
  for (const bool raised : {true, false}) {
    SCOPED_TRACE(raised ? "forearm raised" : "arm hanging");
    if (!raised)
      s.initial_joints(s.robot.model.joint_index("RARM_JOINT3")) =
          s.robot.half_sitting(s.robot.model.joint_index("RARM_JOINT3"));
    auto problem = MotionProblem::create(s, {});
    const int n = problem->variable_count(), m = problem->constraint_count();
    Eigen::VectorXd zl(n), zu(n), gl(m), gu(m);
    problem->bounds(zl.data(), zu.data(), gl.data(), gu.data());
    std::map<std::pair<int, int>, std::set<double>> lower;  // (phase, interval)
    for (int r = 0; r < m; ++r) {
      const ConstraintInfo info = problem->describe(r);
      if (info.family == "swing clearance" && info.what.rfind("right_hand", 0) == 0)
        lower[{info.phase, info.interval}].insert(gl(r) / scale);
    }
    auto expect = [&](int phase, int interval, double height) {
      SCOPED_TRACE("phase " + std::to_string(phase) + ", interval " + std::to_string(interval));
      const std::set<double>& values = lower[{phase, interval}];
      ASSERT_EQ(values.size(), 1u);
      EXPECT_NEAR(*values.begin(), height, 1e-12);
    };
    expect(0, 0, raised ? top + c : c);
    for (int i = 1; i < 5; ++i) expect(0, i, top + c);
    expect(0, 5, top);
    expect(4, 0, top);
    for (int i = 1; i < 6; ++i) expect(4, i, top + c);
  }
}

// The swing rows' ceiling: max_swing_height above the higher of the surfaces a body leaves and
// lands on (in phase 0 also of its start height). The kick's right foot kicks over the floor in
// phase 2; the hand comes from the air (palm raised over the table, 0.775 m) onto the top (0.70 m)
// in phase 0 and leaves it for the air in phase 4. Before any margin, every interval.
TEST(MotionProblem, SwingRowsHaveACeilingAboveTheHigherSurface) {
  const Scenario s = shipped_scenario("kick_hand_on_table");
  const double c = s.swing_clearance_m, scale = 1.0 / c, top = 0.70, h = s.max_swing_height_m;
  auto problem = MotionProblem::create(s, {});
  const int n = problem->variable_count(), m = problem->constraint_count();
  Eigen::VectorXd zl(n), zu(n), gl(m), gu(m);
  problem->bounds(zl.data(), zu.data(), gl.data(), gu.data());
  std::map<std::pair<std::string, int>, std::set<double>> upper;  // (body, phase)
  for (int r = 0; r < m; ++r) {
    const ConstraintInfo info = problem->describe(r);
    if (info.family != "swing clearance") continue;
    upper[{info.what.substr(0, info.what.find(' ')), info.phase}].insert(gu(r) / scale);
  }
  auto expect = [&](const std::string& body, int phase, double lo, double hi) {
    SCOPED_TRACE(body + ", phase " + std::to_string(phase));
    const std::set<double>& values = upper[{body, phase}];
    ASSERT_FALSE(values.empty());
    EXPECT_GE(*values.begin(), lo - 1e-12);
    EXPECT_LE(*values.rbegin(), hi + 1e-12);
  };
  expect("right_foot", 2, h, h);
  expect("right_hand", 4, top + h, top + h);
  // Phase 0: above the palm's start (its four points within a few cm of it).
  expect("right_hand", 0, top + h + 0.02, top + h + 0.12);
  // The shipped swing ceiling is below the bar (0.2 m above the floor) for the feet.
  EXPECT_LT(h, 0.2);
}

// A hard final posture bounds the last phase's last control point of each joint it names.
TEST(MotionProblem, AHardFinalPostureBoundsTheLastControlPoints) {
  Scenario s = legs_scenario(MCPC_CONFIG_DIR, {{0, 1}, {1}});
  const int j = s.robot.model.joint_index("RLEG_JOINT3");
  s.final_joints = s.initial_joints;
  s.final_joints(j) = 0.5;
  s.final_imposed.assign(static_cast<std::size_t>(s.joint_count()), false);
  s.final_imposed[static_cast<std::size_t>(j)] = true;
  auto problem = MotionProblem::create(s, {});
  const int n = problem->variable_count(), m = problem->constraint_count();
  Eigen::VectorXd zl(n), zu(n), gl(m), gu(m);
  problem->bounds(zl.data(), zu.data(), gl.data(), gu.data());
  int narrow = 0;
  for (int i = 0; i < n; ++i)
    if (zu(i) - zl(i) < 1.0) {  // not a duration, a share or a wide joint range
      if (std::abs(0.5 * (zl(i) + zu(i)) - 0.5) < 1e-12 &&
          std::abs(zu(i) - zl(i) - 2.0 * kFinalPostureTolerance_rad) < 1e-12)
        ++narrow;
    }
  EXPECT_EQ(narrow, 1);
  // And the final-posture cost pulls toward it: at the standing start, the cost exceeds the one
  // with the initial posture as the target by final_posture · (0.5 − q0)².
  Scenario t = s;
  t.final_imposed.assign(t.final_imposed.size(), false);
  Scenario u = t;
  u.final_joints = u.initial_joints;
  auto pulled = MotionProblem::create(t, {}), plain = MotionProblem::create(u, {});
  const Eigen::VectorXd z =
      plain->variables(test::standing_guess(u, test::half_sitting_coordinates(u.robot)));
  double f_pulled = 0.0, f_plain = 0.0;
  ASSERT_TRUE(pulled->objective(z.data(), f_pulled));
  ASSERT_TRUE(plain->objective(z.data(), f_plain));
  const double d = 0.5 - s.initial_joints(j);
  EXPECT_NEAR(f_pulled - f_plain, s.cost.final_posture * d * d, 1e-9 * (1.0 + f_plain));
}

// The cost's parts sum to the objective; the posture terms vanish at the initial posture and grow
// as the joints leave it.
TEST(MotionProblem, TheCostBreakdownSumsToTheObjective) {
  const Scenario s = legs_scenario(MCPC_CONFIG_DIR, {{0, 1}, {1}});
  auto problem = MotionProblem::create(s, {});
  const Eigen::VectorXd z0 =
      problem->variables(test::standing_guess(s, test::half_sitting_coordinates(s.robot)));
  const CostBreakdown at_start = problem->cost_breakdown(z0.data());
  EXPECT_EQ(at_start.posture, 0.0);
  EXPECT_EQ(at_start.final_posture, 0.0);
  const Eigen::VectorXd z = perturbed_start(*problem, s, 7);
  double f = 0.0;
  ASSERT_TRUE(problem->objective(z.data(), f));
  const CostBreakdown parts = problem->cost_breakdown(z.data());
  EXPECT_NEAR(parts.paper() + parts.regularisation(), f, 1e-12 * std::abs(f));
  EXPECT_GT(parts.torque, 0.0);
  EXPECT_GT(parts.time, 0.0);
  EXPECT_GT(parts.posture, 0.0);
  EXPECT_GT(parts.final_posture, 0.0);
}

// The partitioned quasi-Newton Hessian (damped BFGS per interval): nothing before a step; after a
// step s from z0 to z1 with multipliers λ on the interval rows, every element has been updated
// and the assembled W (obj_factor 0: no Gauss–Newton part) is symmetric positive semidefinite
// with curvature along the step; obj_factor σ adds σ H_GN; its memory persists until
// reset_hessian_memory(). Without damping, sᵀWs = Σ_v s_vᵀ y_v = sᵀ(J(z1) − J(z0))ᵀλ; with it,
// sᵀWs ≥ 0.2 Σ_v s_vᵀ B0_v s_v > 0.
TEST(MotionProblem, PartitionedQuasiNewtonBlocksArePositiveAlongTheStep) {
  const Scenario s = legs_scenario(MCPC_CONFIG_DIR, {{0, 1}, {1}});
  auto problem = MotionProblem::create(s, {});
  const int n = problem->variable_count(), m = problem->constraint_count();
  const int nh = problem->hessian_nonzeros();
  const Eigen::VectorXd z0 = perturbed_start(*problem, s, 21),
                        z1 = perturbed_start(*problem, s, 22);
  std::vector<int> hr(static_cast<std::size_t>(nh)), hc(static_cast<std::size_t>(nh));
  problem->hessian_structure(hr.data(), hc.data());
  std::mt19937 rng(5);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  Eigen::VectorXd lambda(m);
  for (int r = 0; r < m; ++r) lambda(r) = problem->describe(r).interval >= 0 ? u(rng) : 0.0;
  Eigen::VectorXd values(nh);
  ASSERT_TRUE(problem->lagrangian_hessian(z0.data(), 0.0, lambda.data(), values.data()));
  EXPECT_EQ(values.cwiseAbs().maxCoeff(), 0.0);  // no memory yet
  ASSERT_TRUE(problem->lagrangian_hessian(z1.data(), 0.0, lambda.data(), values.data()));
  const auto [updates, skipped] = problem->hessian_updates();
  EXPECT_GT(updates, 0);
  const Eigen::MatrixXd W =
      test::dense(hr, hc, values, n, n).values.selfadjointView<Eigen::Lower>();
  const Eigen::VectorXd step = z1 - z0;
  EXPECT_GT(step.dot(W * step), 0.0);
  const double smallest = Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd>(W).eigenvalues()(0);
  EXPECT_GE(smallest, -1e-10 * std::max(1.0, W.norm()))
      << smallest << "; " << skipped << " skipped";
  // With the Gauss–Newton part: σ H_GN added.
  Eigen::VectorXd gn(nh), with(nh);
  ASSERT_TRUE(problem->hessian(z1.data(), gn.data()));
  ASSERT_TRUE(problem->lagrangian_hessian(z1.data(), 0.5, lambda.data(), with.data()));
  EXPECT_LT((with - 0.5 * gn - values).cwiseAbs().maxCoeff(), 1e-12 * (1.0 + values.norm()));
  problem->reset_hessian_memory();
  ASSERT_TRUE(problem->lagrangian_hessian(z1.data(), 0.0, lambda.data(), values.data()));
  EXPECT_EQ(values.cwiseAbs().maxCoeff(), 0.0);
}

// After the first measurement at a solution, the margins only grow.
TEST(MotionProblem, MarginsMeasuredAtSolutionsOnlyGrow) {
  const Scenario s = legs_scenario(MCPC_CONFIG_DIR, {{0, 1}, {1}});
  auto problem = MotionProblem::create(s, {});
  const Eigen::VectorXd z1 = perturbed_start(*problem, s, 3), z2 = perturbed_start(*problem, s, 5);
  problem->update_margins(z1.data(), false);
  problem->update_margins(z2.data(), false);
  const std::vector<MarginShortfall> rows = problem->margin_shortfalls(1 << 30);
  ASSERT_FALSE(rows.empty());
  for (const MarginShortfall& r : rows)
    EXPECT_GE(r.margin_after, r.margin_before) << r.info.family << ", " << r.info.what;
}

// Distance (s) from t to the nearest grid knot of the plan: the interval ends of every phase.
double distance_to_knot(const Plan& plan, double t) {
  double start = 0.0, best = 1e9;
  for (const PlanPhase& phase : plan.phases) {
    for (int i = 0; i <= kIntervalsPerPhase; ++i)
      best = std::min(best, std::abs(t - (start + phase.duration_s * i / kIntervalsPerPhase)));
    start += phase.duration_s;
  }
  return best;
}

TEST(PlanScenario, StandBothFeetSolvesAndVerifies) {
  VerificationReport report;
  const SolveResult r = plan_and_verify("stand_both_feet", Discretisation::taylor, report).result;
  EXPECT_TRUE(r.success) << r.status;
  EXPECT_TRUE(report.passed);
}

// The paper's point, on the weight shift: the grid solution meets every constraint at the knots
// and reports success, yet the dense verifier finds the feet leaving their targets between knots;
// the Taylor solution of the same scenario passes everywhere.
TEST(PlanScenario, WeightShiftSolvesAndVerifiesWhereTheGridSolutionFailsBetweenKnots) {
  VerificationReport taylor_report;
  const SolveResult taylor =
      plan_and_verify("weight_shift", Discretisation::taylor, taylor_report).result;
  EXPECT_TRUE(taylor.success) << taylor.status;
  EXPECT_TRUE(taylor_report.passed);

  VerificationReport grid_report;
  const PlanningOutcome grid = plan_and_verify("weight_shift", Discretisation::grid, grid_report);
  ASSERT_TRUE(grid.result.success) << grid.result.status;
  EXPECT_FALSE(grid_report.passed);
  const FamilyReport& contact = grid_report.family(ConstraintFamily::contact_position);
  EXPECT_TRUE(contact.violated());
  // The worst violation lies between knots (1 kHz samples: a knot is within 0.5 ms of one).
  EXPECT_GT(distance_to_knot(grid.plan, contact.where.t_s), 2e-3) << contact.where.t_s;
  std::printf("worst contact position margin: taylor %.3g m, grid %.3g m (t = %.3f s)\n",
              taylor_report.family(ConstraintFamily::contact_position).worst_margin,
              contact.worst_margin, contact.where.t_s);
}

// mcpc's KKT solver (condensed_kkt.hpp) in IPOPT: the same systems solved, so the same iterates
// as with MUMPS up to rounding; also from a start in IPOPT's restoration phase, whose systems
// have components of four indices (a row's slack, multiplier and p, n relaxations).
void expect_iterates_of_mumps(int iterations, bool restoration) {
  const Scenario s = shipped_scenario("weight_shift");
  SolveSettings settings;
  settings.max_iterations = iterations;
  settings.max_margin_rounds = 1;
  if (restoration) settings.options.emplace_back("start_with_resto", std::string("yes"));
  settings.linear_solver = LinearSolver::condensed;
  const PlanningOutcome condensed = plan_scenario(s, ProblemOptions{}, settings);
  settings.linear_solver = LinearSolver::mumps;
  const PlanningOutcome mumps = plan_scenario(s, ProblemOptions{}, settings);
  EXPECT_EQ(condensed.result.iterations, mumps.result.iterations);
  ASSERT_TRUE(condensed.result.solution.valid());
  ASSERT_TRUE(mumps.result.solution.valid());
  const Eigen::VectorXd& a = condensed.result.solution.z;
  const Eigen::VectorXd& b = mumps.result.solution.z;
  EXPECT_LT((a - b).norm(), 1e-5 * b.norm()) << (a - b).norm();
  EXPECT_NEAR(condensed.result.cost, mumps.result.cost, 1e-6 * std::abs(mumps.result.cost));
}

TEST(PlanScenario, TheCondensedKktSolverTakesTheIteratesOfMumps) {
  expect_iterates_of_mumps(25, false);
}

TEST(PlanScenario, TheCondensedKktSolverTakesTheIteratesOfMumpsThroughRestoration) {
  expect_iterates_of_mumps(12, true);
}

// IPOPT's restoration phase, called at a point where every row holds, cannot reduce the
// infeasibility and fails: that point is kept, as a stalled one is (status Feasible_No_Progress),
// and it passes the verifier. The stance's quasi-static guess is such a point.
TEST(PlanScenario, ARestorationFailureAtAFeasiblePointKeepsThatPoint) {
  const Scenario s = shipped_scenario("stand_both_feet");
  SolveSettings settings;
  settings.options.emplace_back("start_with_resto", std::string("yes"));
  const PlanningOutcome o = plan_scenario(s, ProblemOptions{}, settings);
  EXPECT_EQ(o.result.status, "Feasible_No_Progress");
  EXPECT_TRUE(o.result.success);
  EXPECT_TRUE(o.result.worst.empty());
  EXPECT_TRUE(verify_plan(o.plan, s, 1000.0).passed);
}

// A KKT structure the condensed solver cannot split: with fixed_variable_treatment
// make_constraint, IPOPT keeps the weight shift's fixed share (held at zero) among its variables,
// beyond the free variables the primal block holds, and couples it to its rows. The solve says so
// and falls back to MUMPS instead of failing.
TEST(PlanScenario, AStructureTheCondensedSolverCannotSplitFallsBackToMumps) {
  const Scenario s = shipped_scenario("weight_shift");
  SolveSettings settings;
  settings.max_iterations = 5;
  settings.max_margin_rounds = 1;
  settings.linear_solver = LinearSolver::condensed;
  settings.options.emplace_back("fixed_variable_treatment", std::string("make_constraint"));
  const PlanningOutcome o = plan_scenario(s, ProblemOptions{}, settings);
  EXPECT_TRUE(o.result.fell_back_to_mumps);
  EXPECT_EQ(o.result.status, "Maximum_Iterations_Exceeded");  // it iterated, with MUMPS
  EXPECT_GE(o.result.iterations, 5);
  settings.options.clear();
  const PlanningOutcome plain = plan_scenario(s, ProblemOptions{}, settings);
  EXPECT_FALSE(plain.result.fell_back_to_mumps);
}

// The plan must not hang on rounding: with the summation order of the cost and of the rows'
// terms reversed (a test hook, ProblemOptions::reverse_summation), the weight shift ends within
// 1 % of the same cost (eq. 6.1 and the regularisation together).
TEST(PlanScenario, TheWeightShiftSolvesToTheSameCostInEitherSummationOrder) {
  const Scenario s = shipped_scenario("weight_shift");
  SolveSettings settings;
  ProblemOptions forward, reversed;
  reversed.reverse_summation = true;
  {  // the hook changes the sums' rounding only: the same values up to a few ulps
    auto pf = MotionProblem::create(s, forward), pr = MotionProblem::create(s, reversed);
    const Eigen::VectorXd z = perturbed_start(*pf, s, 9);
    double ff = 0.0, fr = 0.0;
    Eigen::VectorXd gf(pf->constraint_count()), gr(pr->constraint_count());
    ASSERT_TRUE(pf->objective(z.data(), ff) && pr->objective(z.data(), fr));
    ASSERT_TRUE(pf->constraints(z.data(), gf.data()) && pr->constraints(z.data(), gr.data()));
    std::printf("reversed summation at a start: cost differs by %.3g, rows by up to %.3g\n",
                fr - ff, (gr - gf).cwiseAbs().maxCoeff());
    EXPECT_NEAR(fr, ff, 1e-12 * std::abs(ff));
    EXPECT_LT((gr - gf).cwiseAbs().maxCoeff(), 1e-10);
  }
  const PlanningOutcome a = plan_scenario(s, forward, settings);
  const PlanningOutcome b = plan_scenario(s, reversed, settings);
  std::printf("weight shift: %s %d iterations cost %.5f; reversed: %s %d iterations cost %.5f\n",
              a.result.status.c_str(), a.result.iterations, a.result.cost, b.result.status.c_str(),
              b.result.iterations, b.result.cost);
  ASSERT_TRUE(a.result.success) << a.result.status;
  ASSERT_TRUE(b.result.success) << b.result.status;
  EXPECT_NEAR(b.result.cost, a.result.cost, 0.01 * a.result.cost);
}

TEST(PlanScenario, TheLinearSolverIsNotAnIpoptOption) {
  const Scenario s = shipped_scenario("stand_both_feet");
  std::unique_ptr<MotionProblem> problem = MotionProblem::create(s, ProblemOptions{});
  SolveSettings settings;
  settings.options.emplace_back("linear_solver", std::string("ma57"));
  const Eigen::VectorXd z0 = Eigen::VectorXd::Zero(problem->variable_count());
  EXPECT_THROW(solve(*problem, z0, settings), std::invalid_argument);
}

}  // namespace
}  // namespace mcpc::planner
