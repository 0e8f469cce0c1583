// The base-state estimator of the robot side: what a real HRP-2 can know of its floating base,
// from its joint encoders, its chest IMU (gyro, accelerometer) and its ankle force sensors.
//
// - Contact detection: a foot is in contact when the normal force its ankle sensor measures
//   exceeds contact_on_n, and out of contact again below contact_off_n (hysteresis).
// - Leg kinematics: a foot in contact does not move. When it touches down, its pose is anchored
//   where the estimate puts it, levelled (roll and pitch zero: every support surface of the
//   scenarios is horizontal); the very first anchors are put on the floor, z = 0. While anchored,
//   the base pose follows from the anchor and the joint angles (forward kinematics), averaged
//   over the anchored feet weighted by their normal forces.
// - Attitude: a complementary filter on SO(3) (Mahony's nonlinear complementary filter): the
//   gyro's rate, less its estimated bias, integrated; corrected towards the legs' attitude with
//   gain attitude_kp and the bias with attitude_ki; with no foot in contact, towards the
//   accelerometer's gravity direction with accel_kp (tilt only).
// - Velocity: the accelerometer's specific force plus gravity, integrated, and pulled towards the
//   kinematic velocity (the difference of the kinematic positions over the period) with
//   velocity_blend.
//
// Frame: the world frame of the plans (z up, the floor at z = 0), the estimate starting at the
// robot's half-sitting base pose. Clock: the estimate carries the stamp of the sensor state it
// was made from (CLOCK_MONOTONIC); `dt_s` is the servo period.
//
// Real-time rule: update() allocates nothing and never throws; the constructor throws on a
// layout that does not fit the robot.
#pragma once

#include <array>
#include <string>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "mcpc/hardware/hardware_interface.hpp"
#include "mcpc/model/data.hpp"
#include "mcpc/model/robot.hpp"

namespace mcpc::hardware {

struct EstimatorConfig {
  double contact_on_n = 60.0;    // normal force above which a foot is in contact (N)
  double contact_off_n = 30.0;   // ... and below which it is no longer (N)
  double attitude_kp = 2.0;      // 1/s: pull of the attitude towards the legs' attitude
  double attitude_ki = 0.2;      // 1/s²: gyro bias integration
  double accel_kp = 0.5;         // 1/s: tilt correction from gravity, without a foot in contact
  double velocity_blend = 20.0;  // 1/s: pull of the integrated velocity to the kinematic one
};

class BaseEstimator {
 public:
  // `joint_names`: the backend's joint order; `layout`: its sensors (every force sensor's
  // contact must be one of the robot's contacts). Throws std::runtime_error naming what is wrong.
  BaseEstimator(const model::Robot& robot, const std::vector<std::string>& joint_names,
                const SensorLayout& layout, EstimatorConfig config = {});

  // Back to the initial frame: the base at the robot's half-sitting base pose, at rest, no foot
  // anchored, zero gyro bias.
  void reset();

  // One servo period. wrong_state: sizes do not match the construction's; invalid_command:
  // non-finite input or dt_s <= 0. The estimate is kept on error.
  [[nodiscard]] Result update(const JointState& joints, const SensorState& sensors, double dt_s);

  // The estimate; contacts: one per force sensor, in the layout's order (wrenches in the world
  // frame about the contact frame's origin, in_contact from the detection).
  const BaseSample& estimate() const { return estimate_; }
  const Eigen::Vector3d& gyro_bias() const { return bias_; }
  const EstimatorConfig& config() const { return config_; }

 private:
  struct Foot {
    int sensor = -1;      // index in the layout
    int frame = -1;       // model frame of the contact surface
    bool planar = false;  // a sole: used for kinematics
    bool in_contact = false;
    bool anchored = false;
    Eigen::Matrix3d anchor_R = Eigen::Matrix3d::Identity();
    Eigen::Vector3d anchor_p = Eigen::Vector3d::Zero();
    Eigen::Matrix3d base_R_foot = Eigen::Matrix3d::Identity();  // foot in the base frame (FK)
    Eigen::Vector3d base_p_foot = Eigen::Vector3d::Zero();
    double normal_force = 0.0;
  };

  const model::Robot& robot_;
  EstimatorConfig config_;
  std::vector<int> model_index_;  // backend joint -> model joint
  int imu_frame_ = -1;
  std::vector<Foot> feet_;
  model::Data data_;
  Eigen::VectorXd q_;
  Eigen::Matrix3d R_;  // base attitude estimate
  Eigen::Vector3d p_, v_, bias_, omega_world_;
  Eigen::Vector3d p_kin_prev_;
  bool have_kin_prev_ = false;
  bool first_anchor_done_ = false;
  Eigen::Matrix3d base_R_imu_prev_ = Eigen::Matrix3d::Identity();
  bool have_imu_prev_ = false;
  BaseSample estimate_;
};

}  // namespace mcpc::hardware
