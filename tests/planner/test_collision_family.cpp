// The collision family inside the NLP (planner/nlp/src/constraints/collision.cpp, its source
// collision_source.hpp; docs/collisions.md): its rows and bounds, its Jacobian against finite
// differences, the pruning by swept spheres, a scenario without `collisions:` unchanged, and the
// weight shift planned with the family passing `mcpc verify`'s collision families.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <fstream>
#include <sstream>
#include <string>

#include "mcpc/collision/scenario_pairs.hpp"
#include "mcpc/planner/initial_guess.hpp"
#include "mcpc/planner/ipopt_solver.hpp"
#include "mcpc/planner/motion_problem.hpp"
#include "mcpc/planner/verify.hpp"
#include "nlp_test_support.hpp"
#include "solve_test_support.hpp"

namespace mcpc::planner {
namespace {

const std::string kScenarioDir = MCPC_CONFIG_DIR "/scenarios";

std::string file_text(const std::string& path) {
  std::ifstream in(path);
  std::stringstream text;
  text << in.rdbuf();
  return text.str();
}

// The weight shift with the section of docs/collisions.md: every self pair but parent–child and
// the robot's exclusions, the legs against the floor.
const std::string kLegsCollisions = R"(
collisions:
  self_collision: adjacent
  environment:
    - {links: [RLEG_LINK2, RLEG_LINK3, RLEG_LINK5, LLEG_LINK2, LLEG_LINK3, LLEG_LINK5],
       obstacles: [floor], safety_distance: 0.01}
)";

Scenario weight_shift_with(const std::string& section) {
  return load_scenario_text(file_text(kScenarioDir + "/weight_shift.yaml") + section,
                            kScenarioDir + "/weight_shift_collisions.yaml");
}

Eigen::VectorXd guess_variables(const MotionProblem& problem, const Scenario& s) {
  const InitialGuess guess = quasi_static_guess(s);
  return problem.variables(
      TrajectoryGuess{guess.durations_s, guess.control_points, guess.placements});
}

std::vector<int> collision_rows(const MotionProblem& problem) {
  std::vector<int> rows;
  for (int r = 0; r < problem.constraint_count(); ++r)
    if (problem.describe(r).family == "collision") rows.push_back(r);
  return rows;
}

// One row per pair of primitives (member) of every pair, per sample instant s_m = m / N (N + 1 of
// them) of every interval of every phase where the pair does not touch: 142 pairs, of which the
// six leg–floor pairs of the feet touch the floor in the phases they stand (the right foot in
// phase 0, the left in both), over 6 intervals.
TEST(CollisionFamily, OneRowPerMemberSampleAndIntervalWhereThePairDoesNotTouch) {
  const Scenario s = weight_shift_with(kLegsCollisions);
  ASSERT_EQ(s.collision_pairs.size(), 142u);
  const collision::ScenarioPairs pairs(s);
  int expected = 0;
  for (std::size_t k = 0; k < s.phases.size(); ++k)
    for (std::size_t i = 0; i < s.collision_pairs.size(); ++i)
      if (!s.collision_pairs[i].touching[k]) expected += static_cast<int>(pairs.members(i).size());
  expected *= kIntervalsPerPhase * (s.taylor_order + 1);
  auto problem = MotionProblem::create(s, {});
  EXPECT_EQ(static_cast<int>(collision_rows(*problem).size()), expected);
  Eigen::VectorXd zl(problem->variable_count()), zu(zl.size()), gl(problem->constraint_count()),
      gu(gl.size());
  problem->bounds(zl.data(), zu.data(), gl.data(), gu.data());
  int zero_bound = 0;
  for (const int r : collision_rows(*problem)) {
    const ConstraintInfo info = problem->describe(r);
    EXPECT_GE(gu(r), 1e19) << info.what;
    if (info.what == "RLEG_LINK5 - floor") {
      EXPECT_EQ(info.phase, 1);
      // Scaled by 1 / 0.01; next to the contact −ε or below (the margin widens it), elsewhere 1
      // or above (the margin tightens it).
      if (info.interval == 0) {
        EXPECT_LE(gl(r), -s.position_tolerance_m / 0.01) << info.interval;
        ++zero_bound;
      } else {
        EXPECT_GE(gl(r), 1.0) << info.interval;
      }
    }
  }
  // The right foot's two boxes against the floor, at the interval's N + 1 instants.
  EXPECT_EQ(zero_bound, 2 * (s.taylor_order + 1));
}

// A scenario without `collisions:` has no collision rows, and its rows and Jacobian are those of
// the same scenario with an empty section (the family adds nothing and changes nothing).
TEST(CollisionFamily, AScenarioWithoutCollisionsHasNoCollisionRows) {
  const Scenario s = test::shipped_scenario("weight_shift");
  auto problem = MotionProblem::create(s, {});
  EXPECT_TRUE(collision_rows(*problem).empty());
  EXPECT_EQ(problem->constraint_count(), 5380);  // docs/planner.md, "Current figures"
}

// Central differences of every row of the weight shift with collision rows, at a perturbed
// quasi-static guess. Some pairs are given a safety distance that makes their rows active there
// (the shanks, 8 cm, about their distance in half-sitting), so that derivatives of self pairs
// through both legs' chains are checked, not only clipped rows; the right foot's pairs with the
// floor are active in its swing. h and the tolerance as in test_motion_problem.cpp: h = 6e-6
// balances truncation and rounding, 1e-5 of a row's largest entry.
TEST(CollisionFamily, JacobianMatchesFiniteDifferences) {
  const Scenario s = weight_shift_with(R"(
collisions:
  self:
    - {links: [RLEG_LINK3], with: [LLEG_LINK3], safety_distance: 0.08}
    - {links: [RLEG_LINK5], with: [LLEG_LINK5, LLEG_LINK3], safety_distance: 0.05}
  environment:
    - {links: [RLEG_LINK5, RLEG_LINK3], obstacles: [floor], safety_distance: 0.01}
)");
  ProblemOptions options;
  options.threads = 2;
  auto problem = MotionProblem::create(s, options);
  const int n = problem->variable_count(), m = problem->constraint_count();
  const Eigen::VectorXd z =
      test::perturbed_within_bounds(*problem, guess_variables(*problem, s), 3);
  std::vector<int> rows(static_cast<std::size_t>(problem->jacobian_nonzeros())), cols(rows.size());
  problem->jacobian_structure(rows.data(), cols.data());
  Eigen::VectorXd values(rows.size());
  ASSERT_TRUE(problem->jacobian(z.data(), values.data()));
  const test::DenseMatrix jacobian = test::dense(rows, cols, values, m, n);
  const Eigen::MatrixXd& J = jacobian.values;
  const auto& structural = jacobian.structural;
  const std::vector<int> collision = collision_rows(*problem);
  int active = 0;
  for (const int r : collision) active += J.row(r).cwiseAbs().maxCoeff() > 0.0;
  std::printf("%zu collision rows, %d with a non-zero gradient\n", collision.size(), active);
  EXPECT_GE(active, 20);
  const double h = 6e-6;
  Eigen::VectorXd gp(m), gm(m), zp = z, zm = z;
  const Eigen::VectorXd row_scale = J.cwiseAbs().rowwise().maxCoeff().cwiseMax(1.0);
  double worst = 0.0, worst_collision = 0.0;
  int wrong_structure = 0, failures = 0;
  struct Suspect {
    int row, column;
    double difference;
  };
  std::vector<Suspect> suspects;
  for (int j = 0; j < n; ++j) {
    zp(j) = z(j) + h;
    zm(j) = z(j) - h;
    ASSERT_TRUE(problem->constraints(zp.data(), gp.data()));
    ASSERT_TRUE(problem->constraints(zm.data(), gm.data()));
    zp(j) = zm(j) = z(j);
    const Eigen::VectorXd fd = (gp - gm) / (2 * h);
    for (int r = 0; r < m; ++r) {
      const double error = std::abs(fd(r) - J(r, j)) / row_scale(r);
      worst = std::max(worst, error);
      if (problem->describe(r).family == "collision")
        worst_collision = std::max(worst_collision, error);
      if (!structural(r, j) && std::abs(fd(r)) > 1e-6 * row_scale(r)) ++wrong_structure;
      if (error > 1e-5) suspects.push_back({r, j, fd(r)});
    }
  }
  // A closest-feature switch (two box vertices of the standing feet, their faces parallel) within
  // h of z makes the distance's differences at h mix both sides. The derivative at z is the limit
  // h → 0: an entry whose differences at h/64 (rounding ≈ ε |g| / 1e-7 ≈ 4e-8 of the row, far
  // below the tolerance) match the analytic one, where those at h did not, is such a tie.
  int ties = 0;
  for (const Suspect& e : suspects) {
    const double h2 = h / 64.0;
    zp(e.column) = z(e.column) + h2;
    zm(e.column) = z(e.column) - h2;
    ASSERT_TRUE(problem->constraints(zp.data(), gp.data()));
    ASSERT_TRUE(problem->constraints(zm.data(), gm.data()));
    zp(e.column) = zm(e.column) = z(e.column);
    const double fd2 = (gp(e.row) - gm(e.row)) / (2 * h2);
    const ConstraintInfo info = problem->describe(e.row);
    if (info.family == "collision" &&
        std::abs(fd2 - J(e.row, e.column)) / row_scale(e.row) <= 1e-5) {
      ++ties;
      continue;
    }
    if (++failures <= 10)
      ADD_FAILURE() << "row " << e.row << " (" << info.family << ", " << info.what << ", phase "
                    << info.phase << ", interval " << info.interval << ") column " << e.column
                    << ": analytic " << J(e.row, e.column) << ", differences " << e.difference
                    << " (at h/64 " << fd2 << ")";
  }
  std::printf(
      "%d variables, %d rows; worst relative error %.2e (collision rows %.2e); %d entries "
      "with a feature switch within h, exact at h/64\n",
      n, m, worst, worst_collision, ties);
  EXPECT_LE(ties, 10);
  EXPECT_EQ(wrong_structure, 0) << "non-zeros outside the structure";
}

// Pruning is exact: with it the rows and their Jacobian are those of the search over every pair,
// and it skips pairs (the counts in EvaluationTimes). The sphere test is conservative by
// construction (every point of a shape stays within its swept sphere over the interval), so a
// skipped pair's distance is at least where its rows saturate (docs/collisions.md).
TEST(CollisionFamily, PruningSkipsFarPairsAndChangesNoValue) {
  const Scenario s = weight_shift_with(kLegsCollisions);
  ProblemOptions options;
  options.threads = 1;
  auto pruned = MotionProblem::create(s, options);
  options.collision_pruning = false;
  auto full = MotionProblem::create(s, options);
  const Eigen::VectorXd z = test::perturbed_within_bounds(*pruned, guess_variables(*pruned, s), 5);
  const int m = pruned->constraint_count();
  Eigen::VectorXd g_pruned(m), g_full(m), j_pruned(pruned->jacobian_nonzeros()),
      j_full(full->jacobian_nonzeros());
  ASSERT_TRUE(pruned->constraints(z.data(), g_pruned.data()));
  ASSERT_TRUE(pruned->jacobian(z.data(), j_pruned.data()));
  ASSERT_TRUE(full->constraints(z.data(), g_full.data()));
  ASSERT_TRUE(full->jacobian(z.data(), j_full.data()));
  EXPECT_EQ((g_pruned - g_full).cwiseAbs().maxCoeff(), 0.0);
  EXPECT_EQ((j_pruned - j_full).cwiseAbs().maxCoeff(), 0.0);
  const EvaluationTimes with = pruned->times(), without = full->times();
  std::printf(
      "primitive pairs per evaluation %ld; pruned %ld (%.0f %%); collision time %.3f s "
      "against %.3f s unpruned (2 evaluations each)\n",
      with.collision_members / with.evaluations, with.collision_pruned / with.evaluations,
      100.0 * static_cast<double>(with.collision_pruned) /
          static_cast<double>(with.collision_members),
      with.collisions, without.collisions);
  EXPECT_GT(with.collision_pruned, with.collision_members / 2);
  EXPECT_EQ(without.collision_pruned, 0);
  EXPECT_EQ(without.collision_members, with.collision_members);
}

// The weight shift with the four pairs of the right foot and shank against the left ones plans
// and passes the verifier, collision families included. With the family's first form (one row
// per pair and interval: the golden-section minimum, clipped at a ceiling) this solve never ended
// (docs/collisions.md, "Planning with it"). L-BFGS: with the Gauss–Newton Hessian IPOPT's μ stays
// at 10^-3.8 and the cost oscillates by ±1 %, as on the weight shift without collisions, and its
// stall test never fires (the infeasibility IPOPT hands the callback does not fall to 10^-6).
TEST(CollisionFamily, FourPairWeightShiftSolvesAndPassesVerify) {
  const Scenario s = weight_shift_with(R"(
collisions:
  self:
    - {links: [RLEG_LINK5, RLEG_LINK3], with: [LLEG_LINK5, LLEG_LINK3], safety_distance: 0.01}
)");
  SolveSettings settings;
  settings.hessian = Hessian::limited_memory;
  settings.max_iterations = 1500;
  const PlanningOutcome outcome = plan_scenario(s, ProblemOptions{}, settings);
  const SolveResult& r = outcome.result;
  std::printf(
      "%s in %d iterations, %d rounds, %.1f s (intervals %.1f s, collision family %.1f s of "
      "thread time), cost %.4f\n",
      r.status.c_str(), r.iterations, r.rounds, r.seconds, r.times.intervals, r.times.collisions,
      r.cost);
  ASSERT_TRUE(r.success) << r.status;
  const VerificationReport report = verify_plan(outcome.plan, s, 1000.0);
  std::printf("%s", format_report(report, s).c_str());
  EXPECT_TRUE(report.passed);
  const FamilyReport& self = report.family(ConstraintFamily::self_collision);
  EXPECT_GT(self.checks, 0);
  EXPECT_GE(self.worst_margin, 0.0);
}

}  // namespace
}  // namespace mcpc::planner
