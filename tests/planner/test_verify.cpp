// The dense verifier: a static standing plan passes; a plan perturbed to break one constraint
// family is caught in that family, at the right joint or contact and time — including a velocity
// spike that lies only between the interval ends, which a check at the knots misses.
#include <gtest/gtest.h>

#include <Eigen/LU>
#include <cmath>
#include <string>

#include "mcpc/planner/sampler.hpp"
#include "mcpc/planner/verify.hpp"
#include "plan_test_support.hpp"

namespace mcpc::planner {
namespace {

using F = ConstraintFamily;

int joint(const Scenario& s, const char* name) {
  const int j = s.robot.model.joint_index(name);
  EXPECT_GE(j, 0) << name;
  return j;
}

// The family is violated, and `clean` ones are not; its report (a copy: `report` may be a
// temporary).
FamilyReport expect_violated(const VerificationReport& report, const Scenario& s, F family,
                             std::initializer_list<F> clean = {}) {
  EXPECT_FALSE(report.passed) << format_report(report, s);
  const FamilyReport& f = report.family(family);
  EXPECT_TRUE(f.violated()) << family_name(family) << "\n" << format_report(report, s);
  EXPECT_LT(f.worst_margin, 0.0);
  for (F other : clean)
    EXPECT_FALSE(report.family(other).violated()) << family_name(other) << "\n"
                                                  << format_report(report, s);
  return f;
}

TEST(Verify, StaticStandingPlanPasses) {
  const Scenario s = test::standing_scenario();
  const Plan plan = test::static_plan(s);
  const VerificationReport report = verify_plan(plan, s);
  EXPECT_TRUE(report.passed) << format_report(report, s);
  EXPECT_EQ(report.samples, 1001);
  EXPECT_EQ(report.singular_samples, 0);
  for (const F f : {F::joint_position, F::joint_velocity, F::torque, F::normal_force, F::friction,
                    F::contact_position, F::contact_orientation, F::placement_target})
    EXPECT_GT(report.family(f).checks, 0) << family_name(f);
  EXPECT_EQ(report.family(F::swing_clearance).checks, 0) << "no swing foot";
  EXPECT_NEAR(report.family(F::contact_position).worst_margin, s.position_tolerance_m, 1e-9);
  EXPECT_NEAR(report.family(F::joint_velocity).worst_margin, 3.0, 1e-9) << "the smallest v_max\n"
                                                                        << format_report(report, s);
}

TEST(Verify, LoweredTorqueLimitIsCaughtAtItsJoint) {
  Scenario s = test::standing_scenario();
  const Plan plan = test::static_plan(s);
  const int knee = joint(s, "RLEG_JOINT3");
  PlanSampler sampler(plan, s);
  const double tau = std::abs(sampler.sample(0.0).tau(knee));
  ASSERT_GT(tau, 1.0);
  s.robot.model.limits[static_cast<std::size_t>(knee)].effort_max = 0.5 * tau;
  const VerificationReport report = verify_plan(plan, s);
  const FamilyReport f =
      expect_violated(report, s, F::torque, {F::joint_position, F::friction, F::contact_position});
  EXPECT_EQ(f.where.joint, knee);
  EXPECT_NEAR(f.worst_margin, -0.5 * tau, 1e-9 * tau);
  EXPECT_EQ(f.violations, 1001);
  EXPECT_NE(describe(f.where, F::torque, s).find("joint RLEG_JOINT3"), std::string::npos);
}

TEST(Verify, JointPositionLimitIsCaught) {
  Scenario s = test::standing_scenario();
  const Plan plan = test::static_plan(s);
  const int knee = joint(s, "LLEG_JOINT3");
  s.robot.model.limits[static_cast<std::size_t>(knee)].position_max =
      s.robot.half_sitting(knee) - 0.01;
  const FamilyReport f = expect_violated(verify_plan(plan, s), s, F::joint_position, {F::torque});
  EXPECT_EQ(f.where.joint, knee);
  EXPECT_EQ(f.where.component, 1);  // the upper limit
  EXPECT_NEAR(f.worst_margin, -0.01, 1e-12);
}

TEST(Verify, FootTwoMillimetresOffItsPlacementIsCaught) {
  Scenario s = test::standing_scenario();
  Plan plan = test::static_plan(s);
  // The placement (scenario target and solved pose alike) 2 mm ahead of where the foot stays.
  s.placements[0].target(0) += 0.002;
  plan.placements[0](0) += 0.002;
  const FamilyReport f = expect_violated(verify_plan(plan, s), s, F::contact_position,
                                         {F::placement_target, F::contact_orientation});
  EXPECT_EQ(f.where.contact, 0);
  EXPECT_EQ(f.where.component, 0);
  EXPECT_NEAR(f.worst_margin, s.position_tolerance_m - 0.002, 1e-9);
  EXPECT_NE(describe(f.where, F::contact_position, s).find("contact right_foot, x"),
            std::string::npos)
      << describe(f.where, F::contact_position, s);
}

TEST(Verify, TiltedPlacementIsAnOrientationError) {
  Scenario s = test::standing_scenario();
  Plan plan = test::static_plan(s);
  s.placements[1].target(3) += 0.02;  // roll
  plan.placements[1](3) += 0.02;
  const FamilyReport f =
      expect_violated(verify_plan(plan, s), s, F::contact_orientation, {F::contact_position});
  EXPECT_EQ(f.where.contact, 1);
  EXPECT_EQ(f.where.component, 0);
  // e = ½ (E₃₂ − E₂₃) = sin(0.02) for a rotation of 0.02 about x.
  EXPECT_NEAR(f.worst_margin, s.orientation_tolerance_rad - std::sin(0.02), 1e-9);
}

TEST(Verify, ImposedComponentOffTheScenarioTargetIsCaught) {
  Scenario s = test::standing_scenario();
  Plan plan = test::static_plan(s);
  plan.placements[1](5) += 1e-4;  // yaw, imposed (κ = 1)
  const FamilyReport f = expect_violated(verify_plan(plan, s), s, F::placement_target);
  EXPECT_EQ(f.where.placement, 1);
  EXPECT_EQ(f.where.component, 5);
  s.placements[1].kappa[5] = false;  // free: the solved yaw is the plan's business
  EXPECT_FALSE(verify_plan(plan, s).family(F::placement_target).violated());
}

TEST(Verify, FreeComponentOutsideItsBoundsIsCaught) {
  Scenario s = test::standing_scenario();
  Plan plan = test::static_plan(s);
  s.placements[1].kappa[5] = false;  // yaw free within ±0.01 rad of its target
  s.placements[1].free_lower(5) = s.placements[1].target(5) - 0.01;
  s.placements[1].free_upper(5) = s.placements[1].target(5) + 0.01;
  EXPECT_FALSE(verify_plan(plan, s).family(F::placement_target).violated());
  plan.placements[1](5) += 0.02;
  const FamilyReport f = expect_violated(verify_plan(plan, s), s, F::placement_target);
  EXPECT_EQ(f.where.placement, 1);
  EXPECT_EQ(f.where.component, 5);
  EXPECT_NEAR(f.worst_margin, -0.01, 1e-12);
}

TEST(Verify, NormalForceAboveTheSoreFootsMaximumIsCaught) {
  Scenario s = test::standing_scenario();
  const Plan plan = test::static_plan(s);
  s.contacts[1].max_normal_force_N = 50.0;  // about 70 N per point in half-sitting
  const FamilyReport f = expect_violated(verify_plan(plan, s), s, F::normal_force, {F::friction});
  EXPECT_EQ(f.where.contact, 1);
  EXPECT_EQ(f.where.component, 1);  // the maximum
}

// Both arms swing to the left and back (shoulder roll, the right arm towards the body, the left
// one away from it): a lateral acceleration of the centre of mass that the feet must supply by
// friction.
Plan arm_swing(const Scenario& s) {
  Plan plan = test::static_plan(s);
  for (const char* name : {"RARM_JOINT1", "LARM_JOINT1"})
    for (int i = 3; i <= 5; ++i) plan.phases[0].control_points(6 + joint(s, name), i) += 0.15;
  return plan;
}

TEST(Verify, TinyFrictionWithALateralAccelerationIsCaught) {
  Scenario s = test::standing_scenario();
  const Plan plan = arm_swing(s);
  EXPECT_TRUE(verify_plan(plan, s).passed) << "μ = 0.7 holds the swing";
  for (auto& placement : s.placements) placement.friction = 0.01;
  const VerificationReport report = verify_plan(plan, s);
  const FamilyReport f = expect_violated(
      report, s, F::friction, {F::contact_position, F::torque, F::joint_velocity, F::normal_force});
  EXPECT_GE(f.where.contact, 0);
  EXPECT_GE(f.where.point, 0);
  EXPECT_GT(f.where.t_s, 0.0);
  EXPECT_LT(f.where.t_s, 1.0);
  // The feet push sideways there: the friction the lateral acceleration needs.
  PlanSampler sampler(plan, s);
  const PlanSample& worst = sampler.sample(f.where.t_s);
  Eigen::Vector3d total = Eigen::Vector3d::Zero();
  for (const auto& contact : worst.contacts)
    for (const auto& force : contact.f_world) total += force;
  EXPECT_GT(std::abs(total.y()), 2.0 * std::abs(total.x()));
  EXPECT_GT(std::abs(total.y()), 0.01 * total.z());
  // Standing still, the same μ holds: the violation is the acceleration's.
  EXPECT_FALSE(verify_plan(test::static_plan(s), s).family(F::friction).violated());
}

TEST(Verify, VelocitySpikeBetweenTheIntervalEndsIsCaughtDenselyOnly) {
  Scenario s = test::standing_scenario();
  const double T = 1.2, h = T / kIntervalsPerPhase;
  Plan plan = test::static_plan(s, T);
  const int j = joint(s, "RARM_JOINT2");
  const double v_max = 1.0;
  s.robot.model.limits[static_cast<std::size_t>(j)].velocity_max = v_max;
  // A change δ of the 9 control points with zero velocity at the 7 interval ends (and δ₀ = 0):
  // a vector of the kernel of the 8 × 9 map from δ to those velocities.
  Eigen::Matrix<double, 8, 9> A = Eigen::Matrix<double, 8, 9>::Zero();
  for (int i = 0; i < kIntervalsPerPhase; ++i) {
    const Eigen::Matrix4d B = segment_basis(i, 1, h);  // row k: ∂(q̇ coefficients)/∂p_{i+k}
    for (int k = 0; k < 4; ++k) {
      A(i, i + k) += B(k, 0);                                          // q̇ at s = 0
      if (i == kIntervalsPerPhase - 1) A(6, i + k) += B.row(k).sum();  // q̇ at s = 1, the end
    }
  }
  A(7, 0) = 1.0;
  const Eigen::MatrixXd kernel = Eigen::FullPivLU<Eigen::MatrixXd>(A).kernel();
  ASSERT_GE(kernel.cols(), 1);
  Eigen::VectorXd delta = kernel.col(0);
  // Scale it so that its peak velocity (dense) is 1.5 v_max.
  const auto peak_velocity = [&](const Plan& p) {
    PlanSampler sampler(p, s);
    double peak = 0.0;
    for (const double t : sample_times(T, 1000.0))
      peak = std::max(peak, std::abs(sampler.sample(t).dx(6 + j)));
    return peak;
  };
  Plan probe = plan;
  probe.phases[0].control_points.row(6 + j) += delta.transpose();
  delta *= 1.5 * v_max / peak_velocity(probe);
  plan.phases[0].control_points.row(6 + j) += delta.transpose();

  // At the interval ends only (6 / T Hz: 0, h, …, T) the velocity looks fine.
  const VerificationReport coarse = verify_plan(plan, s, kIntervalsPerPhase / T);
  EXPECT_EQ(coarse.samples, 7);
  EXPECT_FALSE(coarse.family(F::joint_velocity).violated()) << format_report(coarse, s);
  EXPECT_NEAR(coarse.family(F::joint_velocity).worst_margin, 1.0, 1e-6)
      << "the spike's joint is at rest at every interval end";
  // Densely it does not.
  const VerificationReport dense = verify_plan(plan, s);
  const FamilyReport f =
      expect_violated(dense, s, F::joint_velocity, {F::joint_position, F::contact_position});
  EXPECT_EQ(f.where.joint, j);
  EXPECT_NEAR(f.worst_margin, -0.5 * v_max, 1e-9);
  const double knots = f.where.t_s / h;
  EXPECT_GT(std::abs(knots - std::round(knots)), 0.05) << "t = " << f.where.t_s;
}

TEST(Verify, SwingFootOnTheFloorIsCaughtBetweenLiftOffAndLanding) {
  Scenario s = test::standing_scenario(true);
  const Plan plan = test::static_plan(s);  // the right foot never lifts
  const VerificationReport report = verify_plan(plan, s);
  const FamilyReport f = expect_violated(report, s, F::swing_clearance);
  EXPECT_EQ(f.where.contact, 0);
  EXPECT_EQ(f.where.phase, 1);
  EXPECT_NEAR(f.worst_margin, -s.swing_clearance_m, 1e-6);
  // Violated after the first interval of phase 1 only: there the foot leaves the floor (in
  // contact in phase 0), z ≥ 0 holds. Phase 1 is the last, the foot never lands: its last
  // interval keeps the full clearance.
  const double after_first = 1000.0 * 5.0 / 6.0;  // samples per point, t in (1 + 1/6, 2]
  EXPECT_NEAR(static_cast<double>(f.violations) / 4.0, after_first, 2.0);
  EXPECT_GT(f.where.t_s, 1.0 + 1.0 / 6.0);
}

// The ceiling of a swing (max_swing_height above the surface it leaves): the right foot stays on
// the floor in phase 1, 0.1 m under its ceiling; with a ceiling 5 mm under the floor (a test value
// only) every sample of phase 1 breaks it by 5 mm.
TEST(Verify, SwingFootAboveItsCeilingIsCaught) {
  Scenario s = test::standing_scenario(true);
  const Plan plan = test::static_plan(s);
  const VerificationReport held = verify_plan(plan, s);
  EXPECT_FALSE(held.family(F::swing_height).violated());
  EXPECT_NEAR(held.family(F::swing_height).worst_margin, s.max_swing_height_m, 1e-6);
  s.max_swing_height_m = -0.005;
  const VerificationReport report = verify_plan(plan, s);
  const FamilyReport f = expect_violated(report, s, F::swing_height, {F::joint_position});
  EXPECT_EQ(f.where.contact, 0);
  EXPECT_EQ(f.where.phase, 1);
  EXPECT_NEAR(f.worst_margin, -0.005, 1e-6);
  EXPECT_NEAR(static_cast<double>(f.violations) / 4.0, 1000.0, 2.0);  // all of phase 1, 4 points
}

TEST(Verify, SwingFootThatLandsIsRelaxedInTheLastIntervalToo) {
  // Both feet, the left foot alone, both feet again (the right foot lands on a new placement at
  // the same pose): the right foot stays on the floor throughout.
  Scenario s = test::standing_scenario(true);
  Placement landing = s.placements[0];
  landing.name = "right_foot_landing";
  landing.first_phase = landing.last_phase = 2;
  s.placements.push_back(landing);
  s.placements[1].last_phase = 2;
  Phase both;
  both.placements = {2, 1};
  s.phases.push_back(both);
  Plan plan = test::static_plan(s);
  plan.phases[2].share_start = {0.0, 0.5};
  plan.phases[2].share_end = {0.5, 0.5};
  const VerificationReport report = verify_plan(plan, s);
  const FamilyReport f = expect_violated(report, s, F::swing_clearance);
  EXPECT_EQ(f.where.phase, 1);
  // Only intervals 1..4 of phase 1: t in (1 + 1/6, 1 + 5/6).
  EXPECT_NEAR(static_cast<double>(f.violations) / 4.0, 1000.0 * 4.0 / 6.0, 2.0);
  EXPECT_GT(f.where.t_s, 1.0 + 1.0 / 6.0);
  EXPECT_LT(f.where.t_s, 1.0 + 5.0 / 6.0);
}

TEST(Verify, ReportAsJsonAndSummary) {
  Scenario s = test::standing_scenario();
  const Plan plan = test::static_plan(s);
  s.robot.model.limits[static_cast<std::size_t>(joint(s, "RLEG_JOINT3"))].effort_max = 1.0;
  const VerificationReport report = verify_plan(plan, s, 100.0);
  const nlohmann::json j = report_json(report, s);
  EXPECT_FALSE(j["passed"].get<bool>());
  EXPECT_EQ(j["samples"].get<long>(), 101);
  ASSERT_EQ(j["families"].size(), static_cast<std::size_t>(kConstraintFamilies));
  EXPECT_EQ(j["families"][2]["name"], "torque");
  EXPECT_EQ(j["families"][2]["where"]["joint"], "RLEG_JOINT3");
  EXPECT_TRUE(j["families"][7]["worst_margin"].is_null()) << "no swing foot: nothing checked";
  const VerificationSummary summary = summarize(report, s);
  EXPECT_TRUE(summary.verified);
  EXPECT_FALSE(summary.passed);
  EXPECT_EQ(summary.families[2].violations, 101);
  EXPECT_NE(summary.families[2].where.find("RLEG_JOINT3"), std::string::npos);
}

}  // namespace
}  // namespace mcpc::planner
