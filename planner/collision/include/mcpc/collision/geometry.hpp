// The robot's collision primitives as closed-form shapes, and the robot's self-collision pairs.
// Configuration-time code (throws ModelError naming what is wrong); the distances themselves are
// in distance.hpp.
#pragma once

#include <Eigen/Core>
#include <string>
#include <vector>

#include "mcpc/collision/distance.hpp"
#include "mcpc/model/robot.hpp"

namespace mcpc::collision {

// One primitive fixed to a body: its shape and its pose in the body frame.
struct BodyShape {
  int body = 0;           // model body index
  std::string link_name;  // the URDF link it was declared on
  Shape shape;
  Eigen::Matrix3d body_R_shape = Eigen::Matrix3d::Identity();
  Eigen::Vector3d body_p_shape = Eigen::Vector3d::Zero();
};

// The model's collision primitives (model.shapes, in that order) as shapes with closed-form
// distances: spheres, capsules and boxes. A plain cylinder has none: ModelError naming its link.
std::vector<BodyShape> body_shapes(const model::Model& model);

// A pair of shapes (indices into body_shapes) and the distance they must keep.
struct ShapePair {
  int a = 0;
  int b = 0;
  double safety_distance = 0.0;
};

// The self-collision pairs: every two shapes on different bodies, except bodies joined by one joint
// (parent and child) and the link pairs of robot.self_collision_exclude, each with
// robot.self_collision_safety_distance.
std::vector<ShapePair> self_collision_pairs(const model::Robot& robot,
                                            const std::vector<BodyShape>& shapes);

// The world placement of a body shape from its body's world pose (oR, oP).
template <typename S>
Placement<S> place(const BodyShape& shape, const Matrix3<S>& oR, const Vector3<S>& oP) {
  Placement<S> out;
  const Matrix3<S> R_shape = shape.body_R_shape.template cast<S>();
  const Vector3<S> p_shape = shape.body_p_shape.template cast<S>();
  out.R = oR * R_shape;
  out.p = oP + oR * p_shape;
  return out;
}

}  // namespace mcpc::collision
