// Templated implementations of algorithms.hpp (included from there; do not include directly).
#pragma once

#include <algorithm>
#include <cassert>
#include <cmath>
#include <type_traits>

namespace mcpc::model {
namespace detail {

// Pose of body i in its parent at joint position q (see forward_kinematics).
// Rotation by θ about +x, +y or +z (index 0, 1, 2): only sin and cos, no products.
template <typename S>
inline Matrix3<S> principal_rotation(int index, const S& theta) {
  using std::cos;
  using std::sin;
  const S s = sin(theta);
  const S c = cos(theta);
  const S zero(0.0), one(1.0);
  Matrix3<S> R;
  switch (index) {
    case 0:
      R << one, zero, zero, zero, c, -s, zero, s, c;
      break;
    case 1:
      R << c, zero, s, zero, one, zero, -s, zero, c;
      break;
    default:
      R << c, -s, zero, s, c, zero, zero, zero, one;
      break;
  }
  return R;
}

template <typename S>
inline void joint_transform(const Body& body, const S& q, Matrix3<S>& liRi, Vector3<S>& liPi) {
  if (body.joint_type == JointType::revolute) {
    const Matrix3<S> rotation =
        body.axis_index >= 0 ? principal_rotation(body.axis_index, q) : axis_angle(body.axis, q);
    liRi = body.unrotated_joint ? rotation : times(body.parent_R_joint, rotation);
    liPi = constant<S>(body.parent_p_joint);
  } else {
    liRi = body.parent_R_joint.template cast<S>();
    liPi = constant<S>(body.parent_p_joint) + times(body.parent_R_joint, along(body.axis, q));
  }
}

// Joint fast paths. A revolute joint about a principal axis k without a fixed rotation has
// liRi = Rot(e_k, q): row and column k are e_k, so products with it touch only the 2×2 block of
// the other two axes a, b (4 scalar products for R·x instead of 9, 12 for A·R instead of 27). The
// joint axis of such a joint is e_k, so axis·s and x × (axis·s) need no products with zeros.
// For plain arithmetic scalars the dense fixed-index products are faster (no run-time indexing),
// so the fast paths apply only to polynomial and derivative scalars.
template <typename S>
inline constexpr bool sparse_joint_products = !std::is_arithmetic_v<S>;

template <typename S>
inline bool principal_joint(const Body& body) {
  return sparse_joint_products<S> && body.joint_type == JointType::revolute &&
         body.unrotated_joint && body.axis_index >= 0;
}

// The fast paths below each build one named result, and the dispatchers return either it or the
// general product as a prvalue, so no result is copied (a copy of a derivative scalar is a copy of
// all its tangents).
// liRi · x and liRiᵀ · x for a principal joint.
template <typename S>
inline Vector3<S> principal_rotate(const Body& body, const Matrix3<S>& R, const Vector3<S>& x) {
  const int k = body.axis_index, a = (k + 1) % 3, b = (k + 2) % 3;
  Vector3<S> r;
  r(k) = x(k);
  assign_product_sum(r(a), R(a, a), x(a), R(a, b), x(b));
  assign_product_sum(r(b), R(b, a), x(a), R(b, b), x(b));
  return r;
}
template <typename S>
inline Vector3<S> principal_rotate_transpose(const Body& body, const Matrix3<S>& R,
                                             const Vector3<S>& x) {
  const int k = body.axis_index, a = (k + 1) % 3, b = (k + 2) % 3;
  Vector3<S> r;
  r(k) = x(k);
  assign_product_sum(r(a), R(a, a), x(a), R(b, a), x(b));
  assign_product_sum(r(b), R(a, b), x(a), R(b, b), x(b));
  return r;
}
// liRi · x.
template <typename S>
inline Vector3<S> joint_rotate(const Body& body, const Matrix3<S>& R, const Vector3<S>& x) {
  return principal_joint<S>(body) ? principal_rotate(body, R, x) : times(R, x);
}
// liRiᵀ · x.
template <typename S>
inline Vector3<S> joint_rotate_transpose(const Body& body, const Matrix3<S>& R,
                                         const Vector3<S>& x) {
  return principal_joint<S>(body) ? principal_rotate_transpose(body, R, x) : transpose_times(R, x);
}

// A · liRi.
template <typename S>
inline Matrix3<S> times_principal_rotation(const Body& body, const Matrix3<S>& A,
                                           const Matrix3<S>& R) {
  const int k = body.axis_index, a = (k + 1) % 3, b = (k + 2) % 3;
  Matrix3<S> C;
  for (int i = 0; i < 3; ++i) {
    C(i, k) = A(i, k);
    assign_product_sum(C(i, a), A(i, a), R(a, a), A(i, b), R(b, a));
    assign_product_sum(C(i, b), A(i, a), R(a, b), A(i, b), R(b, b));
  }
  return C;
}
template <typename S>
inline Matrix3<S> times_joint_rotation(const Body& body, const Matrix3<S>& A, const Matrix3<S>& R) {
  return principal_joint<S>(body) ? times_principal_rotation(body, A, R) : times(A, R);
}

// axis · s.
template <typename S>
inline Vector3<S> along_principal_axis(const Body& body, const S& s) {
  Vector3<S> r(S(0.0), S(0.0), S(0.0));
  r(body.axis_index) = s;
  return r;
}
template <typename S>
inline Vector3<S> along_axis(const Body& body, const S& s) {
  return sparse_joint_products<S> && body.axis_index >= 0 ? along_principal_axis(body, s)
                                                          : along(body.axis, s);
}

// x × (axis · s).
template <typename S>
inline Vector3<S> cross_along_principal_axis(const Body& body, const Vector3<S>& x, const S& s) {
  const int k = body.axis_index, a = (k + 1) % 3, b = (k + 2) % 3;
  // x × e_k: component a is x_b, component b is −x_a (e_a × e_k = −e_b, e_b × e_k = e_a).
  Vector3<S> r;
  r(k) = S(0.0);
  r(a) = x(b) * s;
  r(b) = -(x(a) * s);
  return r;
}
template <typename S>
inline Vector3<S> cross_along_axis(const Body& body, const Vector3<S>& x, const S& s) {
  return sparse_joint_products<S> && body.axis_index >= 0 ? cross_along_principal_axis(body, x, s)
                                                          : cross<S>(x, along(body.axis, s));
}

// World direction of a joint axis, oRi · axis.
template <typename S>
inline Vector3<S> world_axis(const Body& body, const Matrix3<S>& oRi) {
  if (!sparse_joint_products<S> || body.axis_index < 0)
    return times_constant_vector(oRi, body.axis);
  return oRi.col(body.axis_index);
}

}  // namespace detail

template <typename S>
void forward_kinematics(const Model& model, DataTpl<S>& data, const BaseStateTpl<S>& base,
                        const ConstVectorRefArg<S>& q) {
  assert(q.size() == model.joint_count());
  data.oRi[0] = base.R;
  data.oPi[0] = base.p;
  const int body_count = static_cast<int>(model.bodies.size());
  for (int i = 1; i < body_count; ++i) {
    const Body& body = model.bodies[i];
    const int parent = body.parent;
    detail::joint_transform(body, q(i - 1), data.liRi[i], data.liPi[i]);
    data.oRi[i] = detail::times_joint_rotation(body, data.oRi[parent], data.liRi[i]);
    data.oPi[i] = data.oPi[parent] + times(data.oRi[parent], data.liPi[i]);
  }
}

template <typename S>
void frame_pose(const Model& model, const DataTpl<S>& data, int frame, Matrix3<S>& oRf,
                Vector3<S>& oPf) {
  const Frame& f = model.frames[frame];
  oRf = times_constant(data.oRi[f.body], f.body_R_frame);
  oPf = data.oPi[f.body] + times_constant_vector(data.oRi[f.body], f.body_p_frame);
}

template <typename S>
void frame_jacobian(const Model& model, const DataTpl<S>& data, int frame, MatrixX<S>& J) {
  assert(J.rows() == 6 && J.cols() == model.velocity_dimension());
  const Frame& f = model.frames[frame];
  const Vector3<S> p_frame =
      data.oPi[f.body] + times_constant_vector(data.oRi[f.body], f.body_p_frame);
  J.setZero();
  const int offset = model.floating_base ? 6 : 0;
  if (model.floating_base) {
    // ṗ_frame = v_base + ω_base × (p_frame − p_base)  ⇒  linear rows [I, −[r]×].
    const Vector3<S> r = p_frame - data.oPi[0];
    for (int k = 0; k < 3; ++k) {
      J(k, k) = S(1.0);
      J(3 + k, 3 + k) = S(1.0);
    }
    J(0, 4) = r(2);
    J(0, 5) = -r(1);
    J(1, 3) = -r(2);
    J(1, 5) = r(0);
    J(2, 3) = r(1);
    J(2, 4) = -r(0);
  }
  for (int i = f.body; i > 0; i = model.bodies[i].parent) {
    const Body& body = model.bodies[i];
    const Vector3<S> axis_world = detail::world_axis(body, data.oRi[i]);
    const int column = offset + i - 1;
    if (body.joint_type == JointType::revolute) {
      J.col(column).template head<3>() = cross<S>(axis_world, p_frame - data.oPi[i]);
      J.col(column).template tail<3>() = axis_world;
    } else {
      J.col(column).template head<3>() = axis_world;
    }
  }
}

template <typename S>
void subtract_wrench_torques(const Model& model, DataTpl<S>& data, int body,
                             const Vector3<S>& force, const Vector3<S>& moment) {
  const Vector3<S>& origin = data.oPi[static_cast<std::size_t>(body)];
  for (int b = body; b > 0; b = model.bodies[static_cast<std::size_t>(b)].parent) {
    const Body& joint_body = model.bodies[static_cast<std::size_t>(b)];
    const Vector3<S> axis = detail::world_axis(joint_body, data.oRi[static_cast<std::size_t>(b)]);
    const Vector3<S>* load = &force;
    Vector3<S> lever_moment;
    if (joint_body.joint_type == JointType::revolute) {
      lever_moment = moment;
      if (b != body)
        lever_moment += cross<S>(Vector3<S>(origin - data.oPi[static_cast<std::size_t>(b)]), force);
      load = &lever_moment;
    }
    data.tau(b - 1) -= axis(0) * (*load)(0) + axis(1) * (*load)(1) + axis(2) * (*load)(2);
  }
}

template <typename S>
const Vector3<S>& center_of_mass(const Model& model, DataTpl<S>& data) {
  Vector3<S> weighted = Vector3<S>::Zero();
  double mass = 0.0;
  for (std::size_t i = 0; i < model.bodies.size(); ++i) {
    const Inertia& inertia = model.bodies[i].inertia;
    const Vector3<S> com = data.oPi[i] + times(data.oRi[i], constant<S>(inertia.com));
    weighted += scaled(inertia.mass, com);
    mass += inertia.mass;
  }
  data.com_world = scaled(1.0 / mass, weighted);
  return data.com_world;
}

template <typename S>
void rnea(const Model& model, DataTpl<S>& data, const BaseStateTpl<S>& base,
          const ConstVectorRefArg<S>& q, const ConstVectorRefArg<S>& dq,
          const ConstVectorRefArg<S>& ddq,
          std::type_identity_t<std::span<const PointForceTpl<S>>> external) {
  assert(q.size() == model.joint_count() && dq.size() == q.size() && ddq.size() == q.size());
  // Base: gravity enters as an upward acceleration of the base, a₀ = a − g (Featherstone).
  // Spatial (not classical) acceleration in body coordinates: v̇ = Rᵀa − ω × v.
  data.oRi[0] = base.R;
  data.oPi[0] = base.p;
  const Vector3<S> minus_g = constant<S>(-model.gravity);
  if (model.floating_base) {
    const Vector3<S> w0 = transpose_times(base.R, base.w);
    const Vector3<S> v0 = transpose_times(base.R, base.v);
    // Halves written one at a time (Eigen's comma initialiser trips GCC 12's -Warray-bounds when
    // built for AVX2, and copies each block once more).
    data.v[0].template head<3>() = w0;
    data.v[0].template tail<3>() = v0;
    data.a[0].template head<3>() = transpose_times(base.R, base.dw);
    data.a[0].template tail<3>() =
        transpose_times(base.R, Vector3<S>(base.a + minus_g)) - cross<S>(w0, v0);
  } else {
    data.v[0].setZero();
    data.a[0].template head<3>().setZero();
    data.a[0].template tail<3>() = transpose_times(base.R, minus_g);
  }

  const int body_count = static_cast<int>(model.bodies.size());
  for (int i = 0; i < body_count; ++i) {
    const Body& body = model.bodies[i];
    Vector3<S> w, v, dw, dv;
    if (i == 0) {
      w = data.v[0].template head<3>();
      v = data.v[0].template tail<3>();
      dw = data.a[0].template head<3>();
      dv = data.a[0].template tail<3>();
    } else {
      const int parent = body.parent;
      const int j = i - 1;
      detail::joint_transform(body, q(j), data.liRi[i], data.liPi[i]);
      const Matrix3<S>& R = data.liRi[i];
      const Vector3<S>& p = data.liPi[i];
      data.oRi[i] = detail::times_joint_rotation(body, data.oRi[parent], R);
      // The offset of a revolute joint is the constant parent_p_joint (products with doubles).
      const bool constant_offset = body.joint_type == JointType::revolute;
      data.oPi[i] = data.oPi[parent] +
                    (constant_offset ? times_constant_vector(data.oRi[parent], body.parent_p_joint)
                                     : times(data.oRi[parent], p));

      // v = Rᵀ (v_parent + ω_parent × p), v̇ = Rᵀ (v̇_parent + ω̇_parent × p), the sums formed in
      // place.
      const Vector3<S> w_parent = data.v[parent].template head<3>();
      const Vector3<S> dw_parent = data.a[parent].template head<3>();
      Vector3<S> v_joint = data.v[parent].template tail<3>();
      Vector3<S> dv_joint = data.a[parent].template tail<3>();
      if (constant_offset) {
        add_cross_constant<S>(v_joint, w_parent, body.parent_p_joint);
        add_cross_constant<S>(dv_joint, dw_parent, body.parent_p_joint);
      } else {
        add_cross<S>(v_joint, w_parent, p);
        add_cross<S>(dv_joint, dw_parent, p);
      }
      w = detail::joint_rotate_transpose(body, R, w_parent);
      v = detail::joint_rotate_transpose(body, R, v_joint);
      dw = detail::joint_rotate_transpose(body, R, dw_parent);
      dv = detail::joint_rotate_transpose(body, R, dv_joint);
      // Joint velocity and acceleration along the axis s: ω += s q̇ (revolute) or v += s q̇
      // (prismatic), ω̇ or v̇ += s q̈ + ω × s q̇, and v̇ += v × s q̇ (revolute).
      const Vector3<S> s_ddq = detail::along_axis(body, ddq(j));
      if (body.joint_type == JointType::revolute) {
        w += detail::along_axis(body, dq(j));
        dw += s_ddq + detail::cross_along_axis(body, w, dq(j));
        dv += detail::cross_along_axis(body, v, dq(j));
      } else {
        v += detail::along_axis(body, dq(j));
        dv += s_ddq + detail::cross_along_axis(body, w, dq(j));
      }
      data.v[i].template head<3>() = w;
      data.v[i].template tail<3>() = v;
      data.a[i].template head<3>() = dw;
      data.a[i].template tail<3>() = dv;
    }
    // f = I a + v ×* I v, with the inertia about the body origin written through the centre of
    // mass c: linear momentum h = m (v + ω × c), angular momentum L = I_c ω + c × h.
    const Inertia& inertia = body.inertia;
    const double m = inertia.mass;
    const Eigen::Vector3d& c = inertia.com;
    // Each term is added in place (no temporary per product and per sum for derivative scalars),
    // in the order of the sums as written; f_lin and n are written into data.f[i] directly.
    Vector3<S> h = v;
    add_cross_constant<S>(h, w, c);
    for (int k = 0; k < 3; ++k) h(k) *= m;
    Vector3<S> L = times(inertia.inertia_com, w);
    add_constant_cross<S>(L, c, h);
    Vector3<S> m_a = dv;
    add_cross_constant<S>(m_a, dw, c);
    for (int k = 0; k < 3; ++k) m_a(k) *= m;
    auto f_lin = data.f[i].template tail<3>();
    f_lin = m_a;
    add_cross<S>(f_lin, w, h);
    auto n = data.f[i].template head<3>();
    n = times(inertia.inertia_com, dw);
    add_constant_cross<S>(n, c, m_a);
    add_cross<S>(n, w, L);
    add_cross<S>(n, v, h);
  }

  for (const PointForceTpl<S>& force : external) {
    const Frame& frame = model.frames[force.frame];
    const Vector3<S> f_body = transpose_times(data.oRi[frame.body], force.f_world);
    data.f[frame.body].template head<3>() -= constant_cross<S>(frame.body_p_frame, f_body);
    data.f[frame.body].template tail<3>() -= f_body;
  }

  for (int i = body_count - 1; i > 0; --i) {
    const Body& body = model.bodies[i];
    const int j = i - 1;
    const Vector3<S> n = data.f[i].template head<3>();
    const Vector3<S> f_lin = data.f[i].template tail<3>();
    const Vector3<S>& axis_source = body.joint_type == JointType::revolute ? n : f_lin;
    assign_linear_combination(data.tau(j), body.axis.x(), axis_source(0), body.axis.y(),
                              axis_source(1), body.axis.z(), axis_source(2));
    const Matrix3<S>& R = data.liRi[i];
    const Vector3<S> f_parent = detail::joint_rotate(body, R, f_lin);
    // n_parent += R n + p × f_parent.
    auto n_parent = data.f[body.parent].template head<3>();
    n_parent += detail::joint_rotate(body, R, n);
    if (body.joint_type == JointType::revolute)
      add_constant_cross<S>(n_parent, body.parent_p_joint, f_parent);
    else
      add_cross<S>(n_parent, data.liPi[i], f_parent);
    data.f[body.parent].template tail<3>() += f_parent;
  }
  data.base_moment_world = times(base.R, Vector3<S>(data.f[0].template head<3>()));
  data.base_force_world = times(base.R, Vector3<S>(data.f[0].template tail<3>()));
}

template <typename S>
bool distribute_contact_forces(std::type_identity_t<std::span<const ContactPointTpl<S>>> contacts,
                               const Vector3<S>& reference, const Vector3<S>& force,
                               const Vector3<S>& moment,
                               std::type_identity_t<std::span<Vector3<S>>> forces_local) {
  assert(forces_local.size() == contacts.size());
  // Ω = Σ Gᵢ Wᵢ⁻¹ Gᵢᵀ with Gᵢ = [Aᵢ; [rᵢ]× Aᵢ]; with Kᵢ = Aᵢ Wᵢ⁻¹ Aᵢᵀ the blocks are
  // [K, K[r]×ᵀ; [r]×K, [r]×K[r]×ᵀ]. Only the lower triangle is accumulated.
  S omega[6][6];
  for (auto& row : omega)
    for (auto& entry : row) entry = S(0.0);
  for (const ContactPointTpl<S>& contact : contacts) {
    const S tangential = contact.share * (1.0 / contact.alpha);
    const S normal = contact.share;
    const Matrix3<S>& A = contact.R_world;
    Matrix3<S> K;
    for (int r = 0; r < 3; ++r)
      for (int c = 0; c <= r; ++c) {
        K(r, c) =
            tangential * (A(r, 0) * A(c, 0) + A(r, 1) * A(c, 1)) + normal * (A(r, 2) * A(c, 2));
        K(c, r) = K(r, c);
      }
    const Vector3<S> r = contact.p_world - reference;
    // [r]× K and [r]× K [r]×ᵀ = −[r]× K [r]×.
    Matrix3<S> rK;
    for (int c = 0; c < 3; ++c) {
      const Vector3<S> column = cross<S>(r, Vector3<S>(K.col(c)));
      rK.col(c) = column;
    }
    Matrix3<S> rKr;
    for (int row = 0; row < 3; ++row) {
      const Vector3<S> rk_row(rK(row, 0), rK(row, 1), rK(row, 2));
      const Vector3<S> product = cross<S>(r, rk_row);  // (x [r]×ᵀ) = (r × xᵀ)ᵀ for a row x
      rKr.row(row) = product.transpose();
    }
    for (int a = 0; a < 3; ++a)
      for (int b = 0; b <= a; ++b) {
        omega[a][b] += K(a, b);
        omega[3 + a][3 + b] += rKr(a, b);
      }
    for (int a = 0; a < 3; ++a)
      for (int b = 0; b < 3; ++b) omega[3 + a][b] += rK(a, b);
  }

  // LDLᵀ of Ω without pivoting, then Ω λ = [force; moment].
  S L[6][6];
  S D[6];
  double scale = 0.0;
  for (int k = 0; k < 6; ++k) scale = std::max(scale, std::abs(value_of(omega[k][k])));
  for (int j = 0; j < 6; ++j) {
    S d = omega[j][j];
    for (int k = 0; k < j; ++k) d -= L[j][k] * L[j][k] * D[k];
    if (!(value_of(d) > 1e-12 * scale)) return false;
    D[j] = d;
    for (int i = j + 1; i < 6; ++i) {
      S s = omega[i][j];
      for (int k = 0; k < j; ++k) s -= L[i][k] * L[j][k] * D[k];
      L[i][j] = s / d;
    }
  }
  S lambda[6] = {force(0), force(1), force(2), moment(0), moment(1), moment(2)};
  for (int i = 0; i < 6; ++i)
    for (int k = 0; k < i; ++k) lambda[i] -= L[i][k] * lambda[k];
  for (int i = 0; i < 6; ++i) lambda[i] = lambda[i] / D[i];
  for (int i = 5; i >= 0; --i)
    for (int k = i + 1; k < 6; ++k) lambda[i] -= L[k][i] * lambda[k];

  // Fᵢ = Wᵢ⁻¹ Gᵢᵀ λ = Wᵢ⁻¹ Aᵢᵀ (λ_f + λ_m × rᵢ).
  const Vector3<S> lambda_f(lambda[0], lambda[1], lambda[2]);
  const Vector3<S> lambda_m(lambda[3], lambda[4], lambda[5]);
  for (std::size_t i = 0; i < contacts.size(); ++i) {
    const ContactPointTpl<S>& contact = contacts[i];
    const Vector3<S> r = contact.p_world - reference;
    const Vector3<S> g =
        transpose_times(contact.R_world, Vector3<S>(lambda_f + cross<S>(lambda_m, r)));
    forces_local[i] =
        Vector3<S>(g(0) * contact.share * (1.0 / contact.alpha),
                   g(1) * contact.share * (1.0 / contact.alpha), g(2) * contact.share);
  }
  return true;
}

}  // namespace mcpc::model
