// The robot side's sensors and base estimator against recorded MuJoCo runs of the mock robot,
// and the mock's world (obstacles, fall rule, push).
#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <memory>
#include <vector>

#include "mcpc/hardware/estimation/base_estimator.hpp"
#include "mcpc/hardware/mock/mujoco_robot.hpp"
#include "mcpc/hardware/motion.hpp"
#include "mcpc/model/robot.hpp"
#include "mock_rig.hpp"

namespace mcpc::hardware::mock {
namespace {

MockOptions options(bool noise) {
  MockOptions o = load_mock_options(std::string(MCPC_CONFIG_DIR) + "/hardware/mock.yaml");
  o.noise.enabled = noise;
  o.crane_release_after_s = 1.2;
  return o;
}

// The mock with its sensors read every cycle.
struct Rig : test::MockRig {
  explicit Rig(const MockOptions& o) : MockRig(o, true) {}
};

// One servo period of a recorded run: what the robot measured and what MuJoCo knew.
struct Frame {
  JointState joints;
  SensorState sensors;
  BaseSample truth;
};

// The mock on the crane, lowered, then playing the slow squat (base 8 cm down and back up over
// 6 s): 9 s recorded at the servo rate.
std::vector<Frame> record_squat(bool noise) {
  Rig rig(options(noise));
  const Motion motion = load_motion(std::string(MCPC_CONFIG_DIR) + "/motions/slow_squat.csv",
                                    rig.iface->joint_names());
  std::vector<Frame> frames;
  const double period = rig.iface->period_s();
  const std::vector<double> hold = rig.command.position_rad;
  for (int k = 0; k < static_cast<int>(9.0 / period); ++k) {
    const double t = k * period;
    const double t_motion = t - 3.0;  // after the ramp (1 s), the crane (1.2 s + 1 s) and a rest
    if (t_motion >= 0.0) {
      rig.command.position_rad = hold;
      sample_motion(motion, t_motion, rig.command.position_rad, rig.command.velocity_rad_s,
                    rig.command.torque_ff_nm);
    }
    EXPECT_EQ(rig.cycle(), Result::ok) << "t " << t;
    Frame f{rig.state, rig.sensors, {}};
    EXPECT_TRUE(rig.iface->base_truth(f.truth));
    frames.push_back(std::move(f));
  }
  EXPECT_FALSE(rig.backend->fallen()) << rig.backend->ground_truth().fall_reason;
  return frames;
}

struct Errors {
  double position_m = 0.0;
  double velocity_m_s = 0.0;
  double attitude_rad = 0.0;
  double z_travel_m = 0.0;  // how far the true base moved vertically (the test's own check)
};

Errors estimate(const std::vector<Frame>& frames, double from_s, Eigen::Vector3d* bias = nullptr) {
  const std::string robot_yaml = std::string(MCPC_CONFIG_DIR) + "/robots/hrp2/hrp2.yaml";
  const model::Robot robot = model::load_robot(robot_yaml);
  MujocoRobot layout_source(options(false), robot);
  const auto names = layout_source.joint_names();
  BaseEstimator estimator(robot, names, layout_source.sensor_layout());
  Errors e;
  double z_min = 1e9, z_max = -1e9;
  for (std::size_t k = 0; k < frames.size(); ++k) {
    EXPECT_EQ(estimator.update(frames[k].joints, frames[k].sensors, 0.005), Result::ok);
    if (k * 0.005 < from_s) continue;
    const BaseSample& est = estimator.estimate();
    const BaseSample& truth = frames[k].truth;
    double dp = 0.0, dv = 0.0;
    for (std::size_t i = 0; i < 3; ++i) {
      dp += std::pow(est.position_m[i] - truth.position_m[i], 2);
      dv += std::pow(est.linear_velocity_m_s[i] - truth.linear_velocity_m_s[i], 2);
    }
    const Eigen::Quaterniond qe(est.orientation_wxyz[0], est.orientation_wxyz[1],
                                est.orientation_wxyz[2], est.orientation_wxyz[3]);
    const Eigen::Quaterniond qt(truth.orientation_wxyz[0], truth.orientation_wxyz[1],
                                truth.orientation_wxyz[2], truth.orientation_wxyz[3]);
    e.position_m = std::max(e.position_m, std::sqrt(dp));
    e.velocity_m_s = std::max(e.velocity_m_s, std::sqrt(dv));
    e.attitude_rad = std::max(e.attitude_rad, qe.angularDistance(qt));
    z_min = std::min(z_min, truth.position_m[2]);
    z_max = std::max(z_max, truth.position_m[2]);
    // Both soles carry the robot: both detected in contact from the force sensors.
    EXPECT_TRUE(est.contacts[0].in_contact && est.contacts[1].in_contact) << "t " << k * 0.005;
  }
  e.z_travel_m = z_max - z_min;
  if (bias != nullptr) *bias = estimator.gyro_bias();
  return e;
}

TEST(Sensors, MockReadsTheWeightOnItsAnkleSensorsAndGravityOnItsImu) {
  Rig rig(options(false));
  for (int k = 0; k < 700; ++k) ASSERT_EQ(rig.cycle(), Result::ok);  // ramp, crane, rest
  const SensorLayout* layout = rig.iface->sensors();
  ASSERT_NE(layout, nullptr);
  EXPECT_EQ(layout->imu_link, "CHEST_LINK1");
  ASSERT_EQ(layout->force_sensors.size(), 4u);  // ankles and wrists; the seat has none
  EXPECT_EQ(layout->force_sensors[0].contact, "right_foot");
  EXPECT_EQ(layout->force_sensors[3].contact, "left_hand");
  const double weight = 58.5 * 9.81;
  const double fz = rig.sensors.wrenches[0].force_n[2] + rig.sensors.wrenches[1].force_n[2];
  EXPECT_NEAR(fz, weight, 0.05 * weight);  // the soles' frames are level: z is the normal
  EXPECT_NEAR(rig.sensors.wrenches[2].force_n[2], 0.0, 1e-9);  // hands touch nothing
  const auto& a = rig.sensors.imu.linear_acceleration_m_s2;
  EXPECT_NEAR(std::sqrt(a[0] * a[0] + a[1] * a[1] + a[2] * a[2]), 9.81, 0.05);
  // Standing, it sways on MuJoCo's soft contacts by a few mrad/s.
  for (const double w : rig.sensors.imu.angular_velocity_rad_s) EXPECT_NEAR(w, 0.0, 5e-3);
}

TEST(Sensors, NoiseIsSeededAndTheGyroCarriesItsBias) {
  // The noise does not feed back into the physics: the same run with and without it differs by
  // the noise alone.
  const auto gyro = [](bool noise, std::uint64_t seed) {
    MockOptions o = options(noise);
    o.noise.seed = seed;
    Rig rig(o);
    std::vector<std::array<double, 3>> samples;
    for (int k = 0; k < 400; ++k) {
      EXPECT_EQ(rig.cycle(), Result::ok);
      samples.push_back(rig.sensors.imu.angular_velocity_rad_s);
    }
    return samples;
  };
  const auto exact = gyro(false, 7);
  const auto a = gyro(true, 7);
  const auto b = gyro(true, 7);
  const auto c = gyro(true, 8);
  EXPECT_EQ(a.front(), b.front());  // same seed, same noise
  EXPECT_NE(a.front(), c.front());
  const SensorNoise n;
  for (std::size_t i = 0; i < 3; ++i) {
    double mean = 0.0, square = 0.0;
    for (std::size_t k = 0; k < a.size(); ++k) {
      const double d = a[k][i] - exact[k][i];
      mean += d;
      square += d * d;
    }
    mean /= static_cast<double>(a.size());
    const double sigma = std::sqrt(square / static_cast<double>(a.size()) - mean * mean);
    // The bias within 4 σ/√400 = 0.0004 rad/s; σ within 20 % (400 samples: ±3.5 % per σ).
    EXPECT_NEAR(mean, n.gyro_bias_rad_s[i], 4 * n.gyro_rad_s / 20);
    EXPECT_NEAR(sigma, n.gyro_rad_s, 0.2 * n.gyro_rad_s);
  }
}

// Error bounds (the squat, both soles flat on the floor, no slip):
// - noise-free: the estimate's only errors are where the first anchors put the soles (z = 0
//   and level, where MuJoCo's soft contact has them a few mm into the floor and tilted by the
//   contact's compliance, ~1 mrad: 0.6 m of leg x 1 mrad = 0.6 mm) and the filter's lag behind
//   the legs' attitude (kp = 2/s, the squat turns the base by < 0.05 rad/s: 25 mrad/s / 2 =
//   ... the legs' attitude is exact, the lag only shows through R in p = anchor - R p_foot);
//   bound: 5 mm, 0.01 rad.
// - with noise: plus the gyro bias's error until attitude_ki has learnt it, b / kp = 2.5 mrad
//   (0.005 rad/s over 2/s), over 0.6 m: 1.5 mm; white gyro noise filtered at kp: 0.002 x
//   sqrt(0.005 / (2 x 2)) = 7e-5 rad; force noise (2 N) only moves the loads' weights. Bound:
//   5 mm + 2 mm = 7 mm, 0.015 rad.
// Velocity: the kinematic velocity is the difference of positions over 5 ms, blended at 20/s;
// bound 0.05 m/s both ways (MuJoCo's contact vibrations at the soles show in it).
TEST(BaseEstimator, FollowsTheSquatWithoutNoise) {
  const auto frames = record_squat(false);
  const Errors e = estimate(frames, 2.5);
  EXPECT_GT(e.z_travel_m, 0.03) << "the squat moved the base";
  EXPECT_LT(e.position_m, 0.005);
  EXPECT_LT(e.attitude_rad, 0.01);
  EXPECT_LT(e.velocity_m_s, 0.05);
  std::printf("noise-free: position %.4f m, attitude %.4f rad, velocity %.4f m/s (z travel %.3f)\n",
              e.position_m, e.attitude_rad, e.velocity_m_s, e.z_travel_m);
}

TEST(BaseEstimator, FollowsTheSquatWithNoiseAndLearnsTheGyroBias) {
  const auto frames = record_squat(true);
  Eigen::Vector3d bias;
  const Errors e = estimate(frames, 2.5, &bias);
  EXPECT_LT(e.position_m, 0.007);
  EXPECT_LT(e.attitude_rad, 0.015);
  EXPECT_LT(e.velocity_m_s, 0.05);
  std::printf("noisy: position %.4f m, attitude %.4f rad, velocity %.4f m/s; bias %.4f %.4f %.4f\n",
              e.position_m, e.attitude_rad, e.velocity_m_s, bias.x(), bias.y(), bias.z());
  const SensorNoise n;
  // ki = 0.2/s² learns the bias with a time constant of about kp / ki = 10 s: after 9 s it has
  // the right sign on the largest axis.
  EXPECT_GT(bias.x() * n.gyro_bias_rad_s[0], 0.0);
}

TEST(BaseEstimator, RejectsBadInput) {
  const model::Robot robot =
      model::load_robot(std::string(MCPC_CONFIG_DIR) + "/robots/hrp2/hrp2.yaml");
  MujocoRobot mock(options(false), robot);
  BaseEstimator estimator(robot, mock.joint_names(), mock.sensor_layout());
  JointState joints;
  joints.position_rad.assign(mock.joint_count(), 0.0);
  SensorState sensors;
  sensors.wrenches.resize(4);
  EXPECT_EQ(estimator.update(joints, sensors, 0.0), Result::invalid_command);
  joints.position_rad[3] = std::nan("");
  EXPECT_EQ(estimator.update(joints, sensors, 0.005), Result::invalid_command);
  sensors.wrenches.resize(3);
  EXPECT_EQ(estimator.update(joints, sensors, 0.005), Result::wrong_state);
  SensorLayout bad = mock.sensor_layout();
  bad.imu_link = "NO_SUCH_LINK";
  EXPECT_THROW(BaseEstimator(robot, mock.joint_names(), bad), std::runtime_error);
}

}  // namespace
}  // namespace mcpc::hardware::mock
