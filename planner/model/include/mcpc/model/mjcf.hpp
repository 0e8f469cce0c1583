// URDF → MuJoCo MJCF text, written straight from the urdfdom tree (not from mcpc's Model), so
// that MuJoCo is an independent check of mcpc's loading as well as of its algorithms, and so that
// the mock robot simulates the very file the planner reads.
//
// Links become bodies (URDF joint origin → body pos/quat; child link frame = joint frame), with
// their inertial as <inertial fullinertia>; revolute/continuous/prismatic joints become
// hinge/slide joints; fixed joints weld the child body to its parent; a massless fixed leaf link
// (a frame) becomes a <site>. The root gets a <freejoint name="root"> with a floating base.
#pragma once

#include <Eigen/Core>
#include <string>
#include <vector>

namespace mcpc::model {

struct MjcfOptions {
  bool floating_base = true;
  bool joint_ranges = true;     // URDF position limits as MuJoCo joint ranges
  bool collision_geoms = true;  // URDF collision primitives as geoms
  bool contacts = true;         // false: <flag contact="disable"/>
  bool constraints = true;      // false: <flag constraint="disable"/> (pure rigid-body dynamics)
  std::vector<std::string> capsule_links;  // links whose <cylinder> is a capsule
  double timestep_s = 0.001;
  Eigen::Vector3d base_position = Eigen::Vector3d::Zero();  // initial pose of the root body
  std::string extra_worldbody;  // MJCF inserted in <worldbody> (floor, obstacles)
  std::string extra_model;      // MJCF inserted in <mujoco> (actuators, sensors, contact)
  std::string geom_defaults;    // attributes of <default><geom .../></default>, e.g. friction
};

// Throws ModelError (malformed file) with the same checks as load_urdf.
std::string urdf_to_mjcf(const std::string& urdf_path, const MjcfOptions& options = {});
std::string urdf_string_to_mjcf(const std::string& urdf_xml, const std::string& source,
                                const MjcfOptions& options = {});

}  // namespace mcpc::model
