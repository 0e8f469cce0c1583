// plan.json (write → read gives the same motion; a bad file names the field), the sampler on a
// static standing plan (forces balance gravity, torques are the RNEA's with those forces) and the
// CSV of `mcpc sample`.
#include <gtest/gtest.h>

#include <cstdio>
#include <fstream>
#include <functional>
#include <limits>
#include <nlohmann/json.hpp>
#include <random>
#include <sstream>
#include <string>

#include "mcpc/model/algorithms.hpp"
#include "mcpc/planner/plan.hpp"
#include "mcpc/planner/sampler.hpp"
#include "plan_test_support.hpp"

namespace mcpc::planner {
namespace {

std::string temp_path(const std::string& name) {
  return std::string(MCPC_BINARY_DIR) + "/" + name;
}

// Two phases with random control points around half-sitting (continuity applied), random shares.
Plan random_plan(const Scenario& s, unsigned seed) {
  Plan plan = test::static_plan(s, 0.8);
  plan.phases[1].duration_s = 1.3;
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> u(-0.05, 0.05);
  for (auto& phase : plan.phases) {
    for (Eigen::Index c = 0; c < phase.control_points.rows(); ++c)
      for (Eigen::Index i = 0; i < phase.control_points.cols(); ++i)
        phase.control_points(c, i) += u(rng);
    for (double& share : phase.share_start) share = 0.5 + u(rng);
  }
  test::apply_continuity(plan);
  plan.taylor_order = 6;
  plan.discretisation = Discretisation::grid;
  plan.placements[0](5) = 0.1234567890123;
  plan.solver.iterations = 42;
  plan.solver.interval_seconds = 0.25;
  plan.verification.verified = true;
  plan.verification.passed = false;
  plan.verification.families.push_back({"torque", "N·m", -3.5, "t=0.1 s, joint RLEG_JOINT3", 7});
  plan.verification.families.push_back(
      {"swing_clearance", "m", std::numeric_limits<double>::infinity(), "", 0});
  return plan;
}

TEST(PlanFile, RoundTripGivesTheSameMotion) {
  const Scenario s = test::standing_scenario(true);
  const Plan plan = random_plan(s, 1);
  const std::string path = temp_path("plan_round_trip.json");
  write_plan(plan, path);
  const Plan back = read_plan(path);
  EXPECT_EQ(back.scenario_name, plan.scenario_name);
  EXPECT_EQ(back.scenario_text, plan.scenario_text);
  EXPECT_EQ(back.robot, plan.robot);
  EXPECT_EQ(back.discretisation, Discretisation::grid);
  EXPECT_EQ(back.taylor_order, 6);
  EXPECT_EQ(back.coordinate_names, plan.coordinate_names);
  ASSERT_EQ(back.phases.size(), plan.phases.size());
  for (std::size_t k = 0; k < plan.phases.size(); ++k) {
    EXPECT_EQ(back.phases[k].duration_s, plan.phases[k].duration_s);
    EXPECT_EQ(back.phases[k].control_points, plan.phases[k].control_points);
    EXPECT_EQ(back.phases[k].share_start, plan.phases[k].share_start);
    EXPECT_EQ(back.phases[k].share_end, plan.phases[k].share_end);
  }
  ASSERT_EQ(back.placements.size(), plan.placements.size());
  EXPECT_EQ(back.placements[0], plan.placements[0]);
  EXPECT_EQ(back.solver.status, plan.solver.status);
  EXPECT_EQ(back.solver.iterations, 42);
  EXPECT_EQ(back.solver.interval_seconds, 0.25);
  ASSERT_EQ(back.verification.families.size(), 2u);
  EXPECT_EQ(back.verification.families[0].worst_margin, -3.5);
  EXPECT_EQ(back.verification.families[0].violations, 7);
  EXPECT_TRUE(std::isinf(back.verification.families[1].worst_margin));

  // The same samples, bit for bit: states, torques and forces.
  PlanSampler a(plan, s), b(back, s);
  for (double t = 0.0; t <= plan.duration(); t += 0.0371) {
    const PlanSample& sa = a.sample(t);
    const PlanSample& sb = b.sample(t);
    ASSERT_EQ(sa.x, sb.x) << "t = " << t;
    ASSERT_EQ(sa.dx, sb.dx);
    ASSERT_EQ(sa.ddx, sb.ddx);
    ASSERT_EQ(sa.tau, sb.tau);
    for (std::size_t c = 0; c < sa.contacts.size(); ++c)
      for (std::size_t k = 0; k < sa.contacts[c].f_world.size(); ++k)
        ASSERT_EQ(sa.contacts[c].f_world[k], sb.contacts[c].f_world[k]);
  }
  std::remove(path.c_str());
}

// Writes plan.json after `edit` changed its JSON, reads it and expects an error naming the file
// and `field`.
void expect_error(const std::string& name, const std::function<void(nlohmann::json&)>& edit,
                  const std::string& field, const std::string& what = "") {
  const Scenario s = test::standing_scenario(true);
  const std::string path = temp_path("plan_bad_" + name + ".json");
  write_plan(random_plan(s, 2), path);
  nlohmann::json j;
  std::ifstream(path) >> j;
  edit(j);
  std::ofstream(path) << j.dump();
  try {
    (void)read_plan(path);
    ADD_FAILURE() << name << ": accepted";
  } catch (const std::runtime_error& e) {
    const std::string message = e.what();
    EXPECT_NE(message.find(path + ": " + field + ":"), std::string::npos)
        << name << ": " << message;
    EXPECT_NE(message.find(what), std::string::npos) << name << ": " << message;
  }
  std::remove(path.c_str());
}

TEST(PlanFile, BadFilesNameTheField) {
  using nlohmann::json;
  expect_error(
      "missing_duration", [](json& j) { j["phases"][1].erase("duration_s"); },
      "phases[1].duration_s", "missing");
  expect_error(
      "missing_solver", [](json& j) { j.erase("solver"); }, "solver", "missing");
  expect_error(
      "missing_time_split", [](json& j) { j["solver"]["time_s"].erase("nlp"); },
      "solver.time_s.nlp", "missing");
  expect_error(
      "short_row", [](json& j) { j["phases"][0]["control_points"][4].erase(8); },
      "phases[0].control_points[4]", "expected 9 entries, got 8");
  expect_error(
      "missing_row", [](json& j) { j["phases"][1]["control_points"].erase(0); },
      "phases[1].control_points", "expected 36 entries");
  expect_error(
      "text_in_numbers", [](json& j) { j["phases"][0]["control_points"][2][3] = "x"; },
      "phases[0].control_points[2][3]", "expected a number");
  expect_error(
      "share_sizes", [](json& j) { j["phases"][0]["share_end"] = json::array({0.5}); },
      "phases[0].share_end", "expected 2 entries, got 1");
  expect_error(
      "negative_duration", [](json& j) { j["phases"][0]["duration_s"] = -1.0; },
      "phases[0].duration_s", "positive");
  expect_error(
      "pose_size", [](json& j) { j["placements"][1].erase(5); }, "placements[1]",
      "expected 6 entries");
  expect_error(
      "discretisation", [](json& j) { j["discretisation"] = "spline"; }, "discretisation",
      "taylor or grid");
  expect_error(
      "shared_point",
      [](json& j) {
        j["phases"][1]["control_points"][7][1] =
            j["phases"][1]["control_points"][7][1].get<double>() + 0.01;
      },
      "phases[1].control_points[7][1]", "continuity");
}

TEST(PlanFile, ReadWithItsEmbeddedScenario) {
  const std::string file = MCPC_CONFIG_DIR "/scenarios/stand_both_feet.yaml";
  const Scenario shipped = load_scenario(file);
  Plan plan = test::static_plan(shipped);
  plan.scenario_file = file;
  plan.scenario_text = shipped.text;
  const std::string path = temp_path("plan_embedded.json");
  write_plan(plan, path);
  Scenario scenario;
  const Plan back = read_plan(path, scenario);
  EXPECT_EQ(scenario.name, "stand_both_feet");
  EXPECT_EQ(scenario.placements.size(), 2u);
  EXPECT_EQ(back.phases[0].control_points, plan.phases[0].control_points);

  plan.scenario_text = "name: [unclosed";
  write_plan(plan, path);
  try {
    (void)read_plan(path, scenario);
    ADD_FAILURE() << "accepted a broken embedded scenario";
  } catch (const std::exception& e) {
    EXPECT_NE(std::string(e.what()).find(path + ": scenario.text: "), std::string::npos)
        << e.what();
  }
  plan = test::static_plan(shipped);
  plan.scenario_file = file;
  plan.scenario_text = shipped.text;
  plan.phases[0].share_start = {0.5};
  plan.phases[0].share_end = {0.5};
  write_plan(plan, path);
  try {
    (void)read_plan(path, scenario);
    ADD_FAILURE() << "accepted one share for two placements";
  } catch (const std::exception& e) {
    EXPECT_NE(std::string(e.what()).find(path + ": phases[0].share_start: expected 2 shares"),
              std::string::npos)
        << e.what();
  }
  std::remove(path.c_str());
}

TEST(PlanFile, CheckAgainstTheScenarioNamesTheField) {
  const Scenario s = test::standing_scenario(true);
  Plan plan = test::static_plan(s);
  plan.phases[1].share_start = {0.5, 0.5};
  try {
    check_plan(plan, s, "plan.json");
    ADD_FAILURE() << "accepted two shares in a phase of one placement";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("plan.json: phases[1].share_start: expected 1 shares"),
              std::string::npos)
        << e.what();
  }
  plan = test::static_plan(s);
  plan.coordinate_names[8] = "NOSE";
  EXPECT_THROW(check_plan(plan, s, "plan.json"), std::runtime_error);
  plan = test::static_plan(s);
  plan.placements.pop_back();
  EXPECT_THROW(PlanSampler(plan, s), std::runtime_error);
}

TEST(Sampler, StaticStandingForcesBalanceGravityAndTorquesAreTheRnea) {
  const Scenario s = test::standing_scenario();
  const Plan plan = test::static_plan(s);
  PlanSampler sampler(plan, s);
  const model::Model& m = s.robot.model;
  const double weight = m.total_mass() * -m.gravity.z();
  for (const double t : {0.0, 0.37, 1.0}) {
    const PlanSample& sample = sampler.sample(t);
    ASSERT_TRUE(sample.forces_ok);
    EXPECT_EQ(sample.phase, 0);
    EXPECT_NEAR(sample.dx.norm() + sample.ddx.norm(), 0.0, 1e-9);
    Eigen::Vector3d total = Eigen::Vector3d::Zero();
    std::vector<model::PointForce> forces;
    for (std::size_t c = 0; c < s.contacts.size(); ++c) {
      EXPECT_TRUE(sample.contacts[c].active);
      EXPECT_EQ(sample.contacts[c].share, 0.5);
      for (std::size_t k = 0; k < s.contacts[c].points.size(); ++k) {
        total += sample.contacts[c].f_world[k];
        forces.push_back({s.contacts[c].points[k], sample.contacts[c].f_world[k]});
        EXPECT_GT(sample.contacts[c].f_local[k].z(), 0.0);
      }
    }
    EXPECT_NEAR(total.z(), weight, 1e-9 * weight);
    EXPECT_NEAR(total.head<2>().norm(), 0.0, 1e-9 * weight);
    // Torques: the RNEA of half-sitting with these forces applied, and they balance the base.
    model::Data data(m);
    const Eigen::VectorXd zero = Eigen::VectorXd::Zero(m.joint_count());
    model::rnea(m, data, s.robot.half_sitting_base, s.robot.half_sitting, zero, zero,
                std::span<const model::PointForce>(forces));
    EXPECT_LT((sample.tau - data.tau).norm(), 1e-9 * (1.0 + data.tau.norm()));
    EXPECT_LT(data.base_force_world.norm(), 1e-9 * weight);
    EXPECT_LT(data.base_moment_world.norm(), 1e-8 * weight);
    EXPECT_GT(data.tau.norm(), 1.0) << "half-sitting needs torques";
  }
}

TEST(Sampler, ContactBrokenAtThePhaseEndCarriesNoForceAndTheSwingFootNone) {
  const Scenario s = test::standing_scenario(true);
  const Plan plan = test::static_plan(s);
  PlanSampler sampler(plan, s);
  const PlanSample& end = sampler.sample(1.0 - 1e-12);
  ASSERT_EQ(end.phase, 0);
  EXPECT_NEAR(end.contacts[0].share, 0.0, 1e-9);
  for (const auto& f : end.contacts[0].f_world) EXPECT_LT(f.norm(), 1e-6);
  const PlanSample& swing = sampler.sample(1.5);
  EXPECT_EQ(swing.phase, 1);
  EXPECT_FALSE(swing.contacts[0].active);
  EXPECT_TRUE(swing.contacts[1].active);
  for (const auto& f : swing.contacts[0].f_world) EXPECT_EQ(f, Eigen::Vector3d::Zero());
  Eigen::Vector3d total = Eigen::Vector3d::Zero();
  for (const auto& f : swing.contacts[1].f_world) total += f;
  EXPECT_NEAR(total.z(), s.robot.model.total_mass() * 9.81, 1e-6);
}

TEST(Sampler, TimesCoverTheEndExactly) {
  EXPECT_EQ(sample_times(1.0, 4.0), (std::vector<double>{0.0, 0.25, 0.5, 0.75, 1.0}));
  EXPECT_EQ(sample_times(1.1, 4.0), (std::vector<double>{0.0, 0.25, 0.5, 0.75, 1.0, 1.1}));
  EXPECT_EQ(sample_times(0.3, 1000.0).size(), 301u);
  EXPECT_THROW(sample_times(1.0, 0.0), std::invalid_argument);
}

std::vector<std::string> split(const std::string& line) {
  std::vector<std::string> cells;
  std::stringstream in(line);
  std::string cell;
  while (std::getline(in, cell, ',')) cells.push_back(cell);
  return cells;
}

TEST(SampleCsv, HeaderIsTheDocumentedColumnsAndRowsCoverTheMotion) {
  const Scenario s = test::standing_scenario(true);
  const Plan plan = test::static_plan(s);
  std::ostringstream out;
  write_samples_csv(out, plan, s, 200.0);
  std::istringstream in(out.str());
  std::string line;
  ASSERT_TRUE(std::getline(in, line));
  const std::vector<std::string> header = split(line);
  // The columns as README.md and docs/plans.md list them.
  std::vector<std::string> expected = {
      "t_s",     "phase",   "base_x",  "base_y",  "base_z",   "base_qw",  "base_qx",
      "base_qy", "base_qz", "base_vx", "base_vy", "base_vz",  "base_wx",  "base_wy",
      "base_wz", "base_ax", "base_ay", "base_az", "base_dwx", "base_dwy", "base_dwz"};
  for (const auto& joint : s.robot.model.joint_names())
    for (const std::string prefix : {"q_", "v_", "a_", "tau_"}) expected.push_back(prefix + joint);
  for (const std::string c : {"right_foot", "left_foot"}) {
    expected.push_back("active_" + c);
    for (int k = 0; k < 4; ++k)
      for (const std::string kind : {"p_", "f_"})
        for (const std::string axis : {"x", "y", "z"})
          expected.push_back(kind + c + "_" + std::to_string(k) + "_" + axis);
  }
  EXPECT_EQ(header, expected);
  EXPECT_EQ(header, sample_csv_columns(s));
  EXPECT_EQ(header[21], "q_RLEG_JOINT0");
  std::vector<std::vector<std::string>> rows;
  while (std::getline(in, line)) rows.push_back(split(line));
  ASSERT_EQ(rows.size(), 401u);  // 2 s at 200 Hz, both ends
  for (const auto& row : rows) ASSERT_EQ(row.size(), header.size());
  EXPECT_EQ(rows.front()[0], "0");
  EXPECT_EQ(rows.back()[0], "2");
  EXPECT_EQ(rows.back()[1], "1");  // the last phase
  const std::size_t active_right = header.size() - 2 * (1 + 4 * 6);
  EXPECT_EQ(header[active_right], "active_right_foot");
  EXPECT_EQ(rows.front()[active_right], "1");
  EXPECT_EQ(rows.back()[active_right], "0");
}

}  // namespace
}  // namespace mcpc::planner
