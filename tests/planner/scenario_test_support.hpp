// Pieces of the scenarios that the NLP, plan, sampler and verifier tests build in code: HRP-2's
// coordinates in half-sitting and its feet as contact bodies placed where half-sitting puts them.
#pragma once

#include <string>

#include <Eigen/Core>

#include "mcpc/model/algorithms.hpp"
#include "mcpc/model/robot.hpp"
#include "mcpc/model/spatial.hpp"
#include "mcpc/planner/scenario.hpp"

namespace mcpc::planner::test {

// Pose (x y z roll pitch yaw) of `frame` with the robot in half-sitting.
inline Eigen::Matrix<double, 6, 1> frame_pose_in_half_sitting(const model::Robot& robot,
                                                              int frame) {
  model::Data data(robot.model);
  model::forward_kinematics<double>(robot.model, data, robot.half_sitting_base, robot.half_sitting);
  Eigen::Matrix3d R;
  Eigen::Vector3d p;
  model::frame_pose<double>(robot.model, data, frame, R, p);
  Eigen::Matrix<double, 6, 1> pose;
  pose << p, model::rpy_from_matrix(R);
  return pose;
}

// The half-sitting coordinates: base x y z roll pitch yaw, then the joints.
inline Eigen::VectorXd half_sitting_coordinates(const model::Robot& robot) {
  const int n = robot.model.joint_count();
  Eigen::VectorXd x(6 + n);
  x << robot.half_sitting_base.p, model::rpy_from_matrix(robot.half_sitting_base.R),
      robot.half_sitting;
  return x;
}

// The robot YAML's contact `name` (a sole: planar) as the scenario's `body`-th contact body, and
// a placement of it at its half-sitting pose; the caller names the placement and sets its phases.
struct HalfSittingFoot {
  ContactBody body;
  Placement placement;
};
inline HalfSittingFoot half_sitting_foot(const model::Robot& robot, const std::string& name,
                                         int body) {
  const model::ContactSurface& surface = robot.contact(name);
  HalfSittingFoot foot;
  foot.body.name = name;
  foot.body.link = surface.link;
  foot.body.frame = surface.frame;
  foot.body.points = surface.points;
  foot.body.planar = true;
  foot.body.friction = surface.friction;
  foot.placement.body = body;
  foot.placement.target = frame_pose_in_half_sitting(robot, surface.frame);
  foot.placement.friction = surface.friction;
  return foot;
}

}  // namespace mcpc::planner::test
