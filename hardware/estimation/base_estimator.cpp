#include "mcpc/hardware/estimation/base_estimator.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>

#include "mcpc/model/algorithms.hpp"

namespace mcpc::hardware {
namespace {

// Rotation by the rotation vector `w` (Rodrigues).
Eigen::Matrix3d exp_so3(const Eigen::Vector3d& w) {
  const double angle = w.norm();
  if (angle < 1e-12) return Eigen::Matrix3d::Identity();
  return Eigen::AngleAxisd(angle, w / angle).toRotationMatrix();
}

// The rotation vector of R (its logarithm), for rotations well below π.
Eigen::Vector3d log_so3(const Eigen::Matrix3d& R) {
  const Eigen::AngleAxisd aa(R);
  return aa.angle() * aa.axis();
}

// The attitude error that turns `estimate` towards `reference`, in the estimate's frame:
// vee of the skew part of estimateᵀ reference (small-angle rotation vector).
Eigen::Vector3d attitude_error(const Eigen::Matrix3d& estimate, const Eigen::Matrix3d& reference) {
  const Eigen::Matrix3d E = estimate.transpose() * reference;
  return 0.5 * Eigen::Vector3d(E(2, 1) - E(1, 2), E(0, 2) - E(2, 0), E(1, 0) - E(0, 1));
}

// The yaw of R alone (roll and pitch removed): a levelled frame.
Eigen::Matrix3d level(const Eigen::Matrix3d& R) {
  const double yaw = std::atan2(R(1, 0), R(0, 0));
  return Eigen::AngleAxisd(yaw, Eigen::Vector3d::UnitZ()).toRotationMatrix();
}

bool finite3(const std::array<double, 3>& v) {
  return std::isfinite(v[0]) && std::isfinite(v[1]) && std::isfinite(v[2]);
}

}  // namespace

BaseEstimator::BaseEstimator(const model::Robot& robot, const std::vector<std::string>& joint_names,
                             const SensorLayout& layout, EstimatorConfig config)
    : robot_(robot), config_(config), data_(robot.model) {
  if (!(config_.contact_on_n > config_.contact_off_n) || !(config_.contact_off_n >= 0.0) ||
      !(config_.attitude_kp >= 0.0) || !(config_.attitude_ki >= 0.0) ||
      !(config_.accel_kp >= 0.0) || !(config_.velocity_blend >= 0.0)) {
    throw std::runtime_error(
        "base estimator: needs contact_on_n > contact_off_n >= 0 and gains >= 0");
  }
  for (const std::string& name : joint_names) {
    const int index = robot.model.joint_index(name);
    if (index < 0) {
      throw std::runtime_error("base estimator: joint '" + name + "' is not in " +
                               robot.config_path);
    }
    model_index_.push_back(index);
  }
  imu_frame_ = robot.model.frame_index(layout.imu_link);
  if (imu_frame_ < 0) {
    throw std::runtime_error("base estimator: IMU link '" + layout.imu_link + "' is not in " +
                             robot.config_path);
  }
  for (std::size_t s = 0; s < layout.force_sensors.size(); ++s) {
    const ForceSensorInfo& info = layout.force_sensors[s];
    Foot foot;
    foot.sensor = static_cast<int>(s);
    foot.frame = robot.model.frame_index(info.frame);
    if (foot.frame < 0) {
      throw std::runtime_error("base estimator: force sensor '" + info.contact + "': frame '" +
                               info.frame + "' is not in " + robot.config_path);
    }
    for (const auto& surface : robot.contacts) {
      if (surface.name == info.contact) {
        foot.planar = surface.type == model::ContactType::planar;
      }
    }
    feet_.push_back(foot);
    ContactSample contact;
    contact.name = info.contact;
    estimate_.contacts.push_back(contact);
  }
  q_ = robot.half_sitting;
  reset();
}

void BaseEstimator::reset() {
  R_ = robot_.half_sitting_base.R;
  p_ = robot_.half_sitting_base.p;
  v_.setZero();
  bias_.setZero();
  omega_world_.setZero();
  have_kin_prev_ = false;
  first_anchor_done_ = false;
  have_imu_prev_ = false;
  for (Foot& foot : feet_) {
    foot.in_contact = false;
    foot.anchored = false;
    foot.normal_force = 0.0;
  }
  estimate_.stamp_ns = 0;
  const Eigen::Quaterniond q(R_);
  estimate_.position_m = {p_.x(), p_.y(), p_.z()};
  estimate_.orientation_wxyz = {q.w(), q.x(), q.y(), q.z()};
  estimate_.linear_velocity_m_s = {0, 0, 0};
  estimate_.angular_velocity_rad_s = {0, 0, 0};
}

Result BaseEstimator::update(const JointState& joints, const SensorState& sensors, double dt_s) {
  if (joints.position_rad.size() != model_index_.size() ||
      sensors.wrenches.size() != feet_.size()) {
    return Result::wrong_state;
  }
  if (!(dt_s > 0.0) || !finite3(sensors.imu.angular_velocity_rad_s) ||
      !finite3(sensors.imu.linear_acceleration_m_s2)) {
    return Result::invalid_command;
  }
  for (const double q : joints.position_rad) {
    if (!std::isfinite(q)) return Result::invalid_command;
  }
  for (const WrenchSample& w : sensors.wrenches) {
    if (!finite3(w.force_n) || !finite3(w.torque_nm)) return Result::invalid_command;
  }

  // Kinematics in the base frame.
  for (std::size_t j = 0; j < model_index_.size(); ++j) {
    q_(model_index_[j]) = joints.position_rad[j];
  }
  const model::BaseState identity;
  model::forward_kinematics(robot_.model, data_, identity, q_);
  Eigen::Matrix3d base_R_imu;
  Eigen::Vector3d base_p_imu;
  model::frame_pose(robot_.model, data_, imu_frame_, base_R_imu, base_p_imu);
  for (Foot& foot : feet_) {
    model::frame_pose(robot_.model, data_, foot.frame, foot.base_R_foot, foot.base_p_foot);
  }

  // Contact detection from the force sensors (hysteresis). Soles: the normal force is the
  // frame's z component (the floor pushes along +z); point contacts: the force's magnitude.
  for (Foot& foot : feet_) {
    const auto& f = sensors.wrenches[static_cast<std::size_t>(foot.sensor)].force_n;
    foot.normal_force = foot.planar ? f[2] : std::sqrt(f[0] * f[0] + f[1] * f[1] + f[2] * f[2]);
    if (!foot.in_contact && foot.normal_force > config_.contact_on_n) foot.in_contact = true;
    if (foot.in_contact && foot.normal_force < config_.contact_off_n) foot.in_contact = false;
    if (!foot.in_contact) foot.anchored = false;
  }

  // The base's angular velocity in its frame: the IMU's, less its bias, rotated into the base
  // frame, less the chest's rotation relative to the base (from the kinematics).
  const Eigen::Vector3d gyro(sensors.imu.angular_velocity_rad_s.data());
  Eigen::Vector3d omega_relative = Eigen::Vector3d::Zero();
  if (have_imu_prev_) {
    omega_relative = log_so3(base_R_imu * base_R_imu_prev_.transpose()) / dt_s;
  }
  base_R_imu_prev_ = base_R_imu;
  have_imu_prev_ = true;
  const Eigen::Vector3d omega_base = base_R_imu * (gyro - bias_) - omega_relative;

  // The reference attitude: from the most loaded anchored sole, else gravity.
  const Foot* reference = nullptr;
  for (const Foot& foot : feet_) {
    if (foot.planar && foot.anchored &&
        (reference == nullptr || foot.normal_force > reference->normal_force)) {
      reference = &foot;
    }
  }
  Eigen::Vector3d correction = Eigen::Vector3d::Zero();
  const Eigen::Vector3d specific_force(sensors.imu.linear_acceleration_m_s2.data());
  if (reference != nullptr) {
    const Eigen::Matrix3d R_legs = reference->anchor_R * reference->base_R_foot.transpose();
    const Eigen::Vector3d e = attitude_error(R_, R_legs);
    correction = config_.attitude_kp * e;
    bias_ -= config_.attitude_ki * (base_R_imu.transpose() * e) * dt_s;
  } else {
    const double g = robot_.model.gravity.norm();
    const double a = specific_force.norm();
    if (a > 0.0 && std::abs(a - g) < 1.0) {
      const Eigen::Vector3d measured_up = (base_R_imu * specific_force) / a;
      const Eigen::Vector3d predicted_up = R_.transpose() * Eigen::Vector3d::UnitZ();
      correction = config_.accel_kp * measured_up.cross(predicted_up);
    }
  }
  R_ = R_ * exp_so3((omega_base + correction) * dt_s);
  R_ = Eigen::Quaterniond(R_).normalized().toRotationMatrix();
  omega_world_ = R_ * omega_base;

  // Anchors: a sole that touched down is put where the estimate has it, levelled; the very
  // first ones on the floor.
  bool any_anchored = false;
  for (const Foot& foot : feet_) any_anchored = any_anchored || (foot.planar && foot.anchored);
  for (Foot& foot : feet_) {
    if (!foot.planar || !foot.in_contact || foot.anchored) continue;
    foot.anchor_R = level(R_ * foot.base_R_foot);
    foot.anchor_p = p_ + R_ * foot.base_p_foot;
    if (!first_anchor_done_ && !any_anchored) foot.anchor_p.z() = 0.0;
    foot.anchored = true;
  }
  bool anchored_now = false;
  for (const Foot& foot : feet_) anchored_now = anchored_now || (foot.planar && foot.anchored);
  if (anchored_now) first_anchor_done_ = true;

  // Position from the anchored soles, weighted by their loads.
  Eigen::Vector3d p_kin = Eigen::Vector3d::Zero();
  double weight = 0.0;
  for (const Foot& foot : feet_) {
    if (!foot.planar || !foot.anchored) continue;
    const double w = std::max(foot.normal_force, 1.0);
    p_kin += w * (foot.anchor_p - R_ * foot.base_p_foot);
    weight += w;
  }
  // Velocity: the accelerometer integrated (the IMU's acceleration standing for the base's),
  // pulled towards the kinematic velocity.
  const Eigen::Vector3d acceleration = R_ * base_R_imu * specific_force + robot_.model.gravity;
  v_ += acceleration * dt_s;
  if (weight > 0.0) {
    p_kin /= weight;
    if (have_kin_prev_) {
      const Eigen::Vector3d v_kin = (p_kin - p_kin_prev_) / dt_s;
      v_ += std::min(1.0, config_.velocity_blend * dt_s) * (v_kin - v_);
    }
    p_ = p_kin;
    p_kin_prev_ = p_kin;
    have_kin_prev_ = true;
  } else {
    p_ += v_ * dt_s;
    have_kin_prev_ = false;
  }

  estimate_.stamp_ns = sensors.stamp_ns;
  const Eigen::Quaterniond q(R_);
  estimate_.position_m = {p_.x(), p_.y(), p_.z()};
  estimate_.orientation_wxyz = {q.w(), q.x(), q.y(), q.z()};
  estimate_.linear_velocity_m_s = {v_.x(), v_.y(), v_.z()};
  estimate_.angular_velocity_rad_s = {omega_world_.x(), omega_world_.y(), omega_world_.z()};
  for (std::size_t i = 0; i < feet_.size(); ++i) {
    const Foot& foot = feet_[i];
    const WrenchSample& w = sensors.wrenches[static_cast<std::size_t>(foot.sensor)];
    const Eigen::Matrix3d world_R_frame = R_ * foot.base_R_foot;
    const Eigen::Vector3d position = p_ + R_ * foot.base_p_foot;
    const Eigen::Vector3d force = world_R_frame * Eigen::Vector3d(w.force_n.data());
    const Eigen::Vector3d torque = world_R_frame * Eigen::Vector3d(w.torque_nm.data());
    ContactSample& c = estimate_.contacts[i];
    c.force_world_n = {force.x(), force.y(), force.z()};
    c.torque_world_nm = {torque.x(), torque.y(), torque.z()};
    c.position_world_m = {position.x(), position.y(), position.z()};
    c.in_contact = foot.in_contact;
  }
  return Result::ok;
}

}  // namespace mcpc::hardware
