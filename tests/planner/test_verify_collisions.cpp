// The verifier's collision families: the scenario's pairs checked with FCL at every sample, the
// worst margin (distance − bound) per family with the pair named, touching phases left out, and
// the FCL distances equal to the closed-form ones where both are exact.
#include <gtest/gtest.h>

#include <cmath>
#include <sstream>
#include <string>
#include <vector>

#include "mcpc/collision/scenario_pairs.hpp"
#include "mcpc/planner/collision_check.hpp"
#include "mcpc/planner/sampler.hpp"
#include "mcpc/planner/verify.hpp"
#include "plan_test_support.hpp"

namespace mcpc::planner {
namespace {

using F = ConstraintFamily;

inline CollisionPair self_pair(const Scenario& s, const std::string& a, const std::string& b,
                               double safety) {
  CollisionPair p;
  p.link = a;
  p.other = b;
  p.body = s.robot.model.frames[static_cast<std::size_t>(s.robot.model.require_frame(a))].body;
  p.other_body =
      s.robot.model.frames[static_cast<std::size_t>(s.robot.model.require_frame(b))].body;
  p.safety_distance_m = safety;
  p.touching.assign(s.phases.size(), false);
  return p;
}

inline CollisionPair floor_pair(const Scenario& s, const std::string& link, double safety) {
  CollisionPair p;
  p.link = link;
  p.other = "floor";
  p.body = s.robot.model.frames[static_cast<std::size_t>(s.robot.model.require_frame(link))].body;
  p.obstacle = 0;
  p.safety_distance_m = safety;
  p.touching.assign(s.phases.size(), false);
  return p;
}

// Half-sitting: the right upper arm is 2.5 cm from the chest box (the closest self pair), the
// shin 5.5 cm above the floor.
TEST(VerifyCollisions, ClearPairsPassAndTheWorstIsReportedPerFamily) {
  Scenario s = test::standing_scenario();
  s.collision_pairs = {self_pair(s, "RARM_LINK2", "CHEST_LINK1", 0.01),
                       self_pair(s, "RLEG_LINK3", "LLEG_LINK3", 0.01),
                       floor_pair(s, "RLEG_LINK3", 0.02)};
  const Plan plan = test::static_plan(s);
  const VerificationReport report = verify_plan(plan, s, 100.0);
  EXPECT_TRUE(report.passed) << format_report(report, s);
  const FamilyReport& self = report.family(F::self_collision);
  const FamilyReport& env = report.family(F::environment_collision);
  EXPECT_EQ(self.checks, 2 * report.samples);
  EXPECT_EQ(env.checks, report.samples);
  EXPECT_NEAR(self.worst_margin, 0.025 - 0.01, 1e-6);
  EXPECT_EQ(self.where.pair, 0);
  EXPECT_NEAR(env.worst_margin, 0.104998 - 0.05 - 0.02, 1e-6);
  const std::string table = format_report(report, s);
  EXPECT_NE(table.find("pair RARM_LINK2 - CHEST_LINK1"), std::string::npos) << table;
  EXPECT_NE(table.find("environment_collision"), std::string::npos) << table;
  const auto json = report_json(report, s);
  EXPECT_EQ(json["families"][static_cast<int>(F::self_collision)]["where"]["pair"],
            "RARM_LINK2 - CHEST_LINK1");
}

TEST(VerifyCollisions, PairCloserThanItsSafetyDistanceIsAViolation) {
  Scenario s = test::standing_scenario();
  s.collision_pairs = {self_pair(s, "RARM_LINK2", "CHEST_LINK1", 0.04)};
  const Plan plan = test::static_plan(s);
  const VerificationReport report = verify_plan(plan, s, 100.0);
  EXPECT_FALSE(report.passed);
  const FamilyReport& self = report.family(F::self_collision);
  EXPECT_EQ(self.violations, report.samples);
  EXPECT_NEAR(self.worst_margin, 0.025 - 0.04, 1e-6);
  EXPECT_FALSE(report.family(F::torque).violated());
}

// A foot standing on the floor touches it: dropped while it does, and a violation when it is not
// marked as touching (the distance is 0, below any positive safety distance).
TEST(VerifyCollisions, TouchingPhasesAreNotChecked) {
  Scenario s = test::standing_scenario();
  CollisionPair foot = floor_pair(s, "RLEG_LINK5", 0.01);
  foot.touching = {true};
  s.collision_pairs = {foot};
  const Plan plan = test::static_plan(s);
  const VerificationReport dropped = verify_plan(plan, s, 100.0);
  EXPECT_TRUE(dropped.passed) << format_report(dropped, s);
  EXPECT_EQ(dropped.family(F::environment_collision).checks, 0);
  s.collision_pairs[0].touching = {false};
  const VerificationReport checked = verify_plan(plan, s, 100.0);
  EXPECT_FALSE(checked.passed);
  EXPECT_NEAR(checked.family(F::environment_collision).worst_margin, -0.01, 1e-6);
}

// FCL against the closed form on the robot, and a box obstacle through the shins.
TEST(VerifyCollisions, FclAndClosedFormDistancesAgree) {
  Scenario s = test::standing_scenario();
  Obstacle bar;
  bar.name = "bar";
  bar.type = ObstacleType::box;
  bar.size = {0.05, 1.0, 0.05};
  bar.p_world = {0.15, 0.0, 0.3};
  s.obstacles.push_back(bar);
  s.collision_pairs = {self_pair(s, "RARM_LINK2", "CHEST_LINK1", 0.01),
                       self_pair(s, "RARM_LINK5", "RLEG_LINK2", 0.01),
                       floor_pair(s, "RLEG_LINK3", 0.02), floor_pair(s, "LLEG_LINK2", 0.02)};
  CollisionPair shin_bar = floor_pair(s, "RLEG_LINK3", 0.01);
  shin_bar.other = "bar";
  shin_bar.obstacle = 1;
  s.collision_pairs.push_back(shin_bar);
  const Plan plan = test::static_plan(s);
  PlanSampler sampler(plan, s);
  (void)sampler.sample(0.3);
  FclCollisionCheck fcl(s);
  const collision::ScenarioPairs closed(s);
  std::vector<double> a, b;
  fcl.distances(sampler.data().oRi, sampler.data().oPi, a);
  closed.distances(sampler.data().oRi, sampler.data().oPi, b);
  ASSERT_EQ(a.size(), 5u);
  // Apart, the two agree; overlapping (the shin in the bar), FCL's depth is along MPR's portal
  // direction, never less than the least depth, which the closed form gives here (the shin's
  // core stays outside the bar).
  for (std::size_t i = 0; i < a.size(); ++i) {
    const std::string name = s.collision_pairs[i].link + " - " + s.collision_pairs[i].other;
    if (b[i] > 1e-6) {
      EXPECT_NEAR(a[i], b[i], 1e-6) << name;
    } else {
      EXPECT_LE(a[i], b[i] + 1e-9) << name;
      EXPECT_LT(a[i], 0.0) << name;
    }
  }
  EXPECT_LT(b[4], -0.01) << "the bar cuts the shin";
  const VerificationReport report = verify_plan(plan, s, 100.0);
  EXPECT_TRUE(report.family(F::environment_collision).violated());
  EXPECT_EQ(report.family(F::environment_collision).where.pair, 4);
}

}  // namespace
}  // namespace mcpc::planner

namespace mcpc::planner {
namespace {

// `mcpc sample` gains one dist_ column per pair, after the documented ones, with the closed-form
// distances at each row; no pairs, no columns.
TEST(VerifyCollisions, SampleCsvHasADistanceColumnPerPair) {
  Scenario s = test::standing_scenario();
  const std::size_t plain = sample_csv_columns(s).size();
  s.collision_pairs = {self_pair(s, "RARM_LINK2", "CHEST_LINK1", 0.01),
                       floor_pair(s, "RLEG_LINK3", 0.02)};
  const std::vector<std::string> columns = sample_csv_columns(s);
  ASSERT_EQ(columns.size(), plain + 2);
  EXPECT_EQ(columns[plain], "dist_RARM_LINK2_CHEST_LINK1");
  EXPECT_EQ(columns[plain + 1], "dist_RLEG_LINK3_floor");
  const Plan plan = test::static_plan(s);
  std::ostringstream csv;
  write_samples_csv(csv, plan, s, 10.0);
  std::istringstream lines(csv.str());
  std::string header, row;
  std::getline(lines, header);
  std::getline(lines, row);
  std::vector<std::string> cells;
  std::stringstream cut(row);
  for (std::string cell; std::getline(cut, cell, ',');) cells.push_back(cell);
  ASSERT_EQ(cells.size(), columns.size());
  EXPECT_NEAR(std::stod(cells[plain]), 0.025, 1e-6);
  EXPECT_NEAR(std::stod(cells[plain + 1]), 0.104998 - 0.05, 1e-6);
}

}  // namespace
}  // namespace mcpc::planner
