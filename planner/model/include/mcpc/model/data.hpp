// Per-thread workspace of the model algorithms, allocated once from a Model; the algorithms write
// into it and allocate nothing. Spatial quantities of body i are in body-i coordinates at the body
// origin, angular part first (Featherstone): v[i] = (ω, v), a[i] = (ω̇, v̇) (spatial acceleration),
// f[i] = (n, f). World poses are oRi[i], oPi[i] (orientation and origin of body i in the world).
#pragma once

#include <vector>

#include "mcpc/model/model.hpp"
#include "mcpc/model/spatial.hpp"

namespace mcpc::model {

// Pose and motion of the base, in world coordinates: orientation R (world from base), origin p,
// velocity v and acceleration a of the origin, angular velocity ω and its derivative ω̇.
template <typename S>
struct BaseStateTpl {
  Matrix3<S> R = Matrix3<S>::Identity();
  Vector3<S> p = Vector3<S>::Zero();
  Vector3<S> v = Vector3<S>::Zero();
  Vector3<S> w = Vector3<S>::Zero();
  Vector3<S> a = Vector3<S>::Zero();
  Vector3<S> dw = Vector3<S>::Zero();
};

// A force applied to the robot at the origin of a frame, in world coordinates.
template <typename S>
struct PointForceTpl {
  int frame = 0;
  Vector3<S> f_world = Vector3<S>::Zero();
};

template <typename S>
struct DataTpl {
  explicit DataTpl(const Model& model);

  std::vector<Matrix3<S>> liRi;  // orientation of body i in its parent
  std::vector<Vector3<S>> liPi;  // origin of body i in its parent
  std::vector<Matrix3<S>> oRi;   // orientation of body i in the world
  std::vector<Vector3<S>> oPi;   // origin of body i in the world
  std::vector<Vector6<S>> v;     // spatial velocity, body coordinates
  std::vector<Vector6<S>> a;     // spatial acceleration (gravity included), body coordinates
  std::vector<Vector6<S>> f;     // net spatial force transmitted by joint i, body coordinates
  VectorX<S> tau;                // joint generalised forces, one per actuated joint
  Vector3<S> base_force_world;   // force the base needs (zero when contacts balance it)
  Vector3<S> base_moment_world;  // moment about the base origin the base needs
  Vector3<S> com_world;          // centre of mass (center_of_mass)
};

using Data = DataTpl<double>;
using BaseState = BaseStateTpl<double>;
using PointForce = PointForceTpl<double>;

template <typename S>
DataTpl<S>::DataTpl(const Model& model)
    : liRi(model.bodies.size(), Matrix3<S>::Identity()),
      liPi(model.bodies.size(), Vector3<S>::Zero()),
      oRi(model.bodies.size(), Matrix3<S>::Identity()),
      oPi(model.bodies.size(), Vector3<S>::Zero()),
      v(model.bodies.size(), Vector6<S>::Zero()),
      a(model.bodies.size(), Vector6<S>::Zero()),
      f(model.bodies.size(), Vector6<S>::Zero()),
      tau(VectorX<S>::Zero(model.joint_count())),
      base_force_world(Vector3<S>::Zero()),
      base_moment_world(Vector3<S>::Zero()),
      com_world(Vector3<S>::Zero()) {}

}  // namespace mcpc::model
