// A robot as mcpc uses it: the Model from its URDF plus the robot YAML (config/robots/NAME/):
// joint order, limit overrides, half-sitting posture, contact surfaces, capsules, servo gains.
#pragma once

#include <Eigen/Core>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "mcpc/model/data.hpp"
#include "mcpc/model/model.hpp"

namespace mcpc::model {

enum class ContactType { planar, point };

struct ContactSurface {
  std::string name;
  std::string link;
  int frame = -1;           // the surface centre
  std::vector<int> points;  // frame indices of the contact points
  ContactType type = ContactType::planar;
  double friction = 0.5;  // Coulomb coefficient μ
};

struct ServoGains {
  double kp = 0.0;  // N·m/rad
  double kd = 0.0;  // N·m·s/rad
};

struct Robot {
  Model model;
  std::string config_path;
  Eigen::VectorXd half_sitting;  // joint positions in model order (zero where not given)
  BaseState half_sitting_base;   // base pose in half-sitting (velocities zero)
  std::vector<ContactSurface> contacts;
  std::vector<ServoGains> servo_gains;  // one per joint (zero where not given)
  std::vector<std::pair<std::string, std::string>> self_collision_exclude;

  const ContactSurface& contact(const std::string& name) const;  // throws when unknown
};

struct RobotLoadOptions {
  std::optional<bool> floating_base;  // overrides the YAML's `base:` when set
};

// Loads config/robots/NAME/NAME.yaml and the URDF it names. Throws ModelError naming the file,
// line and key of anything wrong (unknown joint, unknown link in a contact definition, …).
Robot load_robot(const std::string& yaml_path, const RobotLoadOptions& options = {});

// A robot from a bare URDF (no YAML): the model, zero posture, no contacts.
Robot robot_from_urdf(const std::string& urdf_path, const RobotLoadOptions& options = {});

// Rotation matrix from roll, pitch, yaw (URDF convention: R = Rz(yaw) Ry(pitch) Rx(roll)).
Eigen::Matrix3d rpy_to_matrix(double roll, double pitch, double yaw);

}  // namespace mcpc::model
