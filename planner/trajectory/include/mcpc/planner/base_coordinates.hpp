// The floating base's 6 coordinates and what they mean: x, y, z of the base origin in the world,
// then roll, pitch, yaw with R = Rz(yaw) Ry(pitch) Rx(roll) (the URDF convention). Every
// trajectory coordinate vector is these 6 followed by the joints in model order.
#pragma once

#include <cmath>

#include "mcpc/model/data.hpp"
#include "mcpc/model/spatial.hpp"

namespace mcpc::planner {

inline constexpr int kBaseCoordinates = 6;

// Base state from its 6 coordinates and their first and second time derivatives. With the
// unit vectors a_z = e_z, a_y = Rz e_y, a_x = Rz Ry e_x (world coordinates):
//   ω  = ψ̇ a_z + θ̇ a_y + φ̇ a_x,
//   ω̇  = ψ̈ a_z + θ̈ a_y + φ̈ a_x + θ̇ ψ̇ (a_z × a_y) + φ̇ (ψ̇ a_z + θ̇ a_y) × a_x,
// v = (ẋ, ẏ, ż), a = (ẍ, ÿ, z̈). Only sin, cos, + − × of S.
template <typename S, typename Vec>
model::BaseStateTpl<S> base_state_from_coordinates(const Vec& x, const Vec& dx, const Vec& ddx);

// --- implementation ------------------------------------------------------------------------------

template <typename S, typename Vec>
model::BaseStateTpl<S> base_state_from_coordinates(const Vec& x, const Vec& dx, const Vec& ddx) {
  using model::cross;
  using std::cos;
  using std::sin;
  using V3 = model::Vector3<S>;
  const S cr = cos(x(3)), sr = sin(x(3));
  const S cp = cos(x(4)), sp = sin(x(4));
  const S cy = cos(x(5)), sy = sin(x(5));
  model::BaseStateTpl<S> base;
  model::rpy_rotation(cr, sr, cp, sp, cy, sy, base.R);
  const V3 a_z(S(0.0), S(0.0), S(1.0));
  const V3 a_y(-sy, cy, S(0.0));
  const V3 a_x(cy * cp, sy * cp, -sp);
  const S& d_roll = dx(3);
  const S& d_pitch = dx(4);
  const S& d_yaw = dx(5);
  for (int k = 0; k < 3; ++k) {
    base.p(k) = x(k);
    base.v(k) = dx(k);
    base.a(k) = ddx(k);
    base.w(k) = d_yaw * a_z(k) + d_pitch * a_y(k) + d_roll * a_x(k);
  }
  // d a_y/dt = ψ̇ a_z × a_y,  d a_x/dt = (ψ̇ a_z + θ̇ a_y) × a_x.
  const V3 z_cross_y = cross<S>(a_z, a_y);
  V3 partial_w;
  for (int k = 0; k < 3; ++k) partial_w(k) = d_yaw * a_z(k) + d_pitch * a_y(k);
  const V3 w_cross_x = cross<S>(partial_w, a_x);
  for (int k = 0; k < 3; ++k)
    base.dw(k) = ddx(5) * a_z(k) + ddx(4) * a_y(k) + ddx(3) * a_x(k) +
                 d_pitch * d_yaw * z_cross_y(k) + d_roll * w_cross_x(k);
  return base;
}

}  // namespace mcpc::planner
