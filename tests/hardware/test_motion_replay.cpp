// Motion files (config/motions/) and `mcpc replay` on the mock robot: the shipped motions load,
// bad files are refused with the line and column, and the robot stays standing on every motion.
#include <gtest/gtest.h>

#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <nlohmann/json.hpp>
#include <string>

#include "mcpc/hardware/can/can_config.hpp"
#include "mcpc/hardware/motion.hpp"

namespace mcpc::hardware {
namespace {

std::vector<std::string> joints() {
  return can::load_can_config(std::string(MCPC_CONFIG_DIR) + "/hardware/hrp2.yaml").joint_names();
}

std::string write_file(const std::string& name, const std::string& text) {
  const std::string path = std::string(MCPC_BINARY_DIR) + "/" + name;
  std::ofstream(path) << text;
  return path;
}

TEST(Motion, InterpolatesAndHoldsUnlistedJoints) {
  const auto path = write_file("motion_ok.csv",
                               "# comment\nt_s,q_RLEG_JOINT3,v_RLEG_JOINT3,tau_RARM_JOINT0\n"
                               "0,0.8,0,1\n1.0,1.0,0.2,3\n");
  const Motion motion = load_motion(path, joints());
  EXPECT_DOUBLE_EQ(motion.duration_s(), 1.0);
  std::vector<double> q(30, 0.25), v(30, 9.0), tau(30, 9.0);
  sample_motion(motion, 0.25, q, v, tau);
  EXPECT_DOUBLE_EQ(q[3], 0.85);
  EXPECT_DOUBLE_EQ(v[3], 0.05);
  EXPECT_DOUBLE_EQ(tau[16], 1.5);
  EXPECT_DOUBLE_EQ(q[0], 0.25) << "a joint without q_ column keeps the caller's hold angle";
  EXPECT_DOUBLE_EQ(v[0], 0.0);
  sample_motion(motion, 5.0, q, v, tau);  // after the end: last row
  EXPECT_DOUBLE_EQ(q[3], 1.0);
  std::remove(path.c_str());
}

TEST(Motion, IgnoresColumnsOtherThanJointReferences) {
  // `mcpc sample`'s output: base, acceleration, phase and contact columns around the references.
  const auto path = write_file("motion_sampled.csv",
                               "t_s,phase,base_x,q_RLEG_JOINT3,v_RLEG_JOINT3,a_RLEG_JOINT3,"
                               "tau_RLEG_JOINT3,active_right_foot,f_right_foot_0_z\n"
                               "0,0,0.1,0.8,0,5,1,1,150\n1.0,0,0.2,1.0,0.2,5,3,1,160\n");
  const Motion motion = load_motion(path, joints());
  ASSERT_EQ(motion.position.size(), 1u);
  ASSERT_EQ(motion.velocity.size(), 1u);
  ASSERT_EQ(motion.torque.size(), 1u);
  std::vector<double> q(30, 0.0), v(30, 0.0), tau(30, 0.0);
  sample_motion(motion, 0.5, q, v, tau);
  EXPECT_DOUBLE_EQ(q[3], 0.9);
  EXPECT_DOUBLE_EQ(v[3], 0.1);
  EXPECT_DOUBLE_EQ(tau[3], 2.0);
  std::remove(path.c_str());
}

TEST(Motion, BadFilesNameLineAndColumn) {
  struct Case {
    const char* text;
    const char* expect;
  } cases[] = {
      {"t_s,q_NOSE\n0,1\n", "unknown joint 'NOSE'"},
      {"t_s,q_RLEG_JOINT3\n0,1\n0,1\n", "increase strictly"},
      {"t_s,q_RLEG_JOINT3\n0,1,2\n", "3 values"},
      {"t_s,q_RLEG_JOINT3\n0,nan\n", "not a finite number"},
      {"time,q_RLEG_JOINT3\n0,1\n", "first column must be t_s"},
  };
  for (const auto& c : cases) {
    const auto path = write_file("motion_bad.csv", c.text);
    try {
      (void)load_motion(path, joints());
      ADD_FAILURE() << "accepted: " << c.text;
    } catch (const std::runtime_error& e) {
      EXPECT_NE(std::string(e.what()).find(c.expect), std::string::npos) << e.what();
      EXPECT_NE(std::string(e.what()).find(path + ":"), std::string::npos) << e.what();
    }
    std::remove(path.c_str());
  }
}

TEST(Motion, ShippedMotionsLoad) {
  for (const char* name : {"half_sitting_hold", "slow_squat", "arm_wave"}) {
    const Motion motion =
        load_motion(std::string(MCPC_CONFIG_DIR) + "/motions/" + name + ".csv", joints());
    EXPECT_GT(motion.duration_s(), 5.0) << name;
  }
}

#if defined(MCPC_HARDWARE_HAS_MOCK)
class Replay : public ::testing::TestWithParam<const char*> {};

TEST_P(Replay, RobotStaysStanding) {
  const std::string name = GetParam();
  const std::string out = std::string(MCPC_BINARY_DIR) + "/replay_test_" + name;
  const std::string command = std::string(MCPC_BINARY_DIR) + "/bin/mcpc replay " + MCPC_CONFIG_DIR +
                              "/motions/" + name + ".csv --backend mock --inproc --no-plots -o " +
                              out + " > " + out + ".log 2>&1";
  const int status = std::system(command.c_str());
  std::ifstream file(out + "/replay.json");
  ASSERT_TRUE(file) << "no replay.json; see " << out << ".log";
  const auto report = nlohmann::json::parse(file);
  EXPECT_EQ(status, 0) << report.dump(2);
  EXPECT_FALSE(report.at("fell").get<bool>()) << report.dump(2);
  EXPECT_TRUE(report.at("completed").get<bool>()) << report.dump(2);
  // Physical plausibility of a standing robot under stiff position servos.
  EXPECT_LT(report.at("max_tracking_error_rad").get<double>(), 0.1);
  EXPECT_LT(report.at("max_base_drift_m").get<double>(), 0.05);
  EXPECT_LT(report.at("max_contact_slip_m").get<double>(), 0.01);
}

INSTANTIATE_TEST_SUITE_P(Motions, Replay,
                         ::testing::Values("half_sitting_hold", "slow_squat", "arm_wave"));
#endif

}  // namespace
}  // namespace mcpc::hardware
