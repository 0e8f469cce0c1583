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
#include "mcpc/model/urdf.hpp"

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

struct Robot {
  Model model;
  std::string config_path;
  Eigen::VectorXd half_sitting;  // joint positions in model order (zero where not given)
  BaseState half_sitting_base;   // base pose in half-sitting (velocities zero)
  std::vector<ContactSurface> contacts;
  std::vector<PdGains> servo_gains;  // one per joint (zero where not given)
  // Link pairs never checked for self-collision besides parent–child pairs: links that always
  // overlap because they meet at a co-located multi-axis joint (robot YAML).
  std::vector<std::pair<std::string, std::string>> self_collision_exclude;
  // The distance (m) every other self-collision pair keeps by default (robot YAML).
  double self_collision_safety_distance = 0.0;
  // Per joint, the reflected rotor inertia a simulator adds (kg·m²), where the YAML gives one.
  std::vector<std::optional<double>> armature;
  std::vector<std::string> capsule_links;  // links whose <cylinder> collision is a capsule
  // The contacts (indices into `contacts`) the robot stands on in half-sitting: the planar ones
  // whose centre lies on the ground plane z = 0 in that posture.
  std::vector<int> feet;

  const ContactSurface& contact(const std::string& name) const;  // throws when unknown
  const std::string& root_link() const;  // the URDF link of the base (body 0)
};

struct RobotLoadOptions {
  std::optional<bool> floating_base;    // overrides the YAML's `base:` when set
  std::optional<InertiaCheck> inertia;  // overrides the YAML's `inertia_check:` when set
  bool all_warnings = false;            // LoadOptions::all_warnings
};

// Loads config/robots/NAME/NAME.yaml and the URDF it names. Throws ModelError (ConfigError for
// the YAML) naming the file, line and key of anything wrong (an unknown key, an unknown joint, an
// unknown link in a contact definition, …).
Robot load_robot(const std::string& yaml_path, const RobotLoadOptions& options = {});

// A robot from a bare URDF (no YAML): the model, zero posture, no contacts.
Robot robot_from_urdf(const std::string& urdf_path, const RobotLoadOptions& options = {});

}  // namespace mcpc::model
