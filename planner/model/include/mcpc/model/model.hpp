// The immutable rigid-body model of a robot, loaded from URDF (see urdf.hpp).
//
// Bodies are numbered in topological order: body 0 is the root link (the floating base, or the
// fixed base) and body i > 0 hangs from body parent[i] < i by the actuated joint i − 1, so joint
// index j moves body j + 1. Links attached by fixed joints are merged into the body they hang
// from (their inertia is added, their frames are kept). Everything is in SI units.
//
// Generalised velocity ordering used everywhere (Jacobians, `mcpc model id`): for a floating base
// ν = [v_base(3), ω_base(3), q̇(n)], where v_base is the velocity of the base origin and ω_base the
// base angular velocity, both in world coordinates; for a fixed base ν = q̇(n).
#pragma once

#include <Eigen/Core>
#include <limits>
#include <string>
#include <vector>

namespace mcpc::model {

enum class JointType { revolute, prismatic };

// Mass properties in the body frame: mass, centre of mass, rotational inertia about the centre of
// mass (kg, m, kg·m²).
struct Inertia {
  double mass = 0.0;
  Eigen::Vector3d com = Eigen::Vector3d::Zero();
  Eigen::Matrix3d inertia_com = Eigen::Matrix3d::Zero();

  // Combines two inertias expressed in the same frame (parallel-axis theorem).
  Inertia operator+(const Inertia& other) const;
  // The same mass properties in the frame `parent`, given the pose (R, p) of this frame there.
  Inertia transformed(const Eigen::Matrix3d& parent_R_this,
                      const Eigen::Vector3d& parent_p_this) const;
};

// A joint's limits, used by the planner (the URDF's, with the robot YAML's overrides) and by the
// hardware layer (the servo map's). Unset: no limit.
struct JointLimits {
  double position_min = -std::numeric_limits<double>::infinity();  // rad or m
  double position_max = std::numeric_limits<double>::infinity();
  double velocity_max = std::numeric_limits<double>::infinity();  // rad/s or m/s
  double effort_max = std::numeric_limits<double>::infinity();    // N·m or N
};

// A joint servo's PD gains: τ = kp (q_ref − q) + kd (v_ref − v) + τ_ff.
struct PdGains {
  double kp = 0.0;  // N·m/rad (N/m for a prismatic joint)
  double kd = 0.0;  // N·m·s/rad (N·s/m)
};

struct Body {
  std::string link_name;  // the URDF link this body starts at
  int parent = -1;        // parent body index, −1 for the root
  // The actuated joint that moves this body (unused for the root).
  std::string joint_name;
  JointType joint_type = JointType::revolute;
  Eigen::Vector3d axis = Eigen::Vector3d::UnitZ();  // unit, in the joint (= body) frame
  // Pose of the joint frame at q = 0 in the parent body frame (URDF joint origin, composed with
  // the poses of fixed links merged on the way).
  Eigen::Matrix3d parent_R_joint = Eigen::Matrix3d::Identity();
  Eigen::Vector3d parent_p_joint = Eigen::Vector3d::Zero();
  // Structure the algorithms exploit (derived at load): the joint frame is not rotated in its
  // parent, and the axis is +x, +y or +z (0, 1, 2) or general (−1).
  bool unrotated_joint = false;
  int axis_index = -1;
  Inertia inertia;  // including merged fixed children, in the body frame
};

// A named frame rigidly attached to a body: every URDF link is one (merged links included).
struct Frame {
  std::string name;
  int body = 0;
  Eigen::Matrix3d body_R_frame = Eigen::Matrix3d::Identity();
  Eigen::Vector3d body_p_frame = Eigen::Vector3d::Zero();
};

enum class ShapeType { box, sphere, cylinder, capsule };

// A collision primitive (kept for FCL), in its body frame. Cylinders and capsules run along their
// local z axis.
struct CollisionShape {
  std::string link_name;
  int body = 0;
  ShapeType type = ShapeType::box;
  Eigen::Vector3d size = Eigen::Vector3d::Zero();  // box: full extents; sphere: (r,·,·);
                                                   // cylinder/capsule: (r, length,·)
  Eigen::Matrix3d body_R_shape = Eigen::Matrix3d::Identity();
  Eigen::Vector3d body_p_shape = Eigen::Vector3d::Zero();
};

class Model {
 public:
  std::string name;
  std::string source;  // the file it was loaded from
  bool floating_base = true;
  std::vector<Body> bodies;            // topological order, bodies[0] is the root
  std::vector<JointLimits> limits;     // one per actuated joint
  std::vector<Frame> frames;           // one per URDF link, in body order
  std::vector<CollisionShape> shapes;  // collision primitives
  Eigen::Vector3d gravity{0.0, 0.0, -9.81};

  int joint_count() const { return static_cast<int>(bodies.size()) - 1; }
  // Dimension of the generalised velocity (6 + n with a floating base, n without).
  int velocity_dimension() const { return joint_count() + (floating_base ? 6 : 0); }
  double total_mass() const;

  // Index of a named joint or frame; −1 when there is none (configuration time only).
  int joint_index(const std::string& joint_name) const;
  int frame_index(const std::string& frame_name) const;
  // Index of a named frame; throws naming the frame when it does not exist.
  int require_frame(const std::string& frame_name) const;
  std::vector<std::string> joint_names() const;
};

}  // namespace mcpc::model
