// Implementation of rnea_derivatives.hpp (included from there).
#pragma once

#include <cassert>

#include "mcpc/model/algorithms.hpp"

namespace mcpc::model {
namespace derivatives_detail {

template <typename S>
inline S dot(const Vector3<S>& a, const Vector3<S>& b) {
  return a(0) * b(0) + a(1) * b(1) + a(2) * b(2);
}
// Symmetric 3 × 3 times a vector.
template <typename S>
inline Vector3<S> sym_times(const Matrix3<S>& A, const Vector3<S>& x) {
  Vector3<S> r;
  for (int i = 0; i < 3; ++i) r(i) = A(i, 0) * x(0) + A(i, 1) * x(1) + A(i, 2) * x(2);
  return r;
}

}  // namespace derivatives_detail

template <typename S>
RneaDerivativesTpl<S>::RneaDerivativesTpl(const Model& model)
    : nv(6 + model.joint_count()),
      dtau(MatrixX<S>::Zero(model.joint_count(), 3 * nv)),
      dwrench(MatrixX<S>::Zero(6, 3 * nv)),
      tau(VectorX<S>::Zero(model.joint_count())),
      base_force(Vector3<S>::Zero()),
      base_moment(Vector3<S>::Zero()),
      joints(static_cast<std::size_t>(nv)) {
  for (int k = 0; k < 6; ++k) {
    joints[static_cast<std::size_t>(k)].parent = k - 1;
    joints[static_cast<std::size_t>(k)].body = k == 5 ? 0 : -1;
  }
  for (int j = 0; j < model.joint_count(); ++j) {
    Joint& joint = joints[static_cast<std::size_t>(6 + j)];
    const int parent_body = model.bodies[static_cast<std::size_t>(j + 1)].parent;
    joint.parent = parent_body == 0 ? 5 : 6 + parent_body - 1;
    joint.body = j + 1;
    joint.column = 6 + j;
  }
}

template <typename S>
void rnea_derivatives(const Model& model, const DataTpl<S>& kinematics,
                      const BaseJointsTpl<S>& base, const Vector3<S>& base_origin,
                      const ConstVectorRefArg<S>& dq, const ConstVectorRefArg<S>& ddq,
                      RneaDerivativesTpl<S>& out) {
  using derivatives_detail::dot;
  using derivatives_detail::sym_times;
  using V3 = Vector3<S>;
  using Joint = typename RneaDerivativesTpl<S>::Joint;
  assert(model.floating_base);
  const int n = model.joint_count();
  const int count = 6 + n;
  const int nv = out.nv;
  const V3 zero = V3::Zero();
  const V3 minus_g = constant<S>(-model.gravity);

  // Forward sweep: subspaces, motion, u, α, body inertias and forces.
  for (int k = 0; k < count; ++k) {
    Joint& jt = out.joints[static_cast<std::size_t>(k)];
    S qd, qdd;
    if (k < 6) {
      jt.sa = base.angular[static_cast<std::size_t>(k)];
      jt.sl = base.linear[static_cast<std::size_t>(k)];
      qd = base.dq[static_cast<std::size_t>(k)];
      qdd = base.ddq[static_cast<std::size_t>(k)];
      jt.column = base.coordinate[static_cast<std::size_t>(k)];
    } else {
      const int i = k - 5;
      const Body& body = model.bodies[static_cast<std::size_t>(i)];
      const V3 axis = detail::world_axis(body, kinematics.oRi[static_cast<std::size_t>(i)]);
      if (body.joint_type == JointType::revolute) {
        jt.sa = axis;
        jt.sl = cross<S>(kinematics.oPi[static_cast<std::size_t>(i)], axis);
      } else {
        jt.sa = zero;
        jt.sl = axis;
      }
      qd = dq(k - 6);
      qdd = ddq(k - 6);
    }
    const bool root = jt.parent < 0;
    const Joint* parent = root ? nullptr : &out.joints[static_cast<std::size_t>(jt.parent)];
    const V3& pva = root ? zero : parent->va;
    const V3& pvl = root ? zero : parent->vl;
    const V3& paa = root ? zero : parent->aa;
    const V3& pal = root ? minus_g : parent->al;
    // u = S × v_λ, α = S × a_λ − u × v_λ.
    jt.ua = cross<S>(jt.sa, pva);
    jt.ul = cross<S>(jt.sa, pvl) + cross<S>(jt.sl, pva);
    jt.alpha_a = cross<S>(jt.sa, paa) - cross<S>(jt.ua, pva);
    jt.alpha_l =
        cross<S>(jt.sa, pal) + cross<S>(jt.sl, paa) - cross<S>(jt.ua, pvl) - cross<S>(jt.ul, pva);
    for (int r = 0; r < 3; ++r) {
      jt.va(r) = pva(r) + jt.sa(r) * qd;
      jt.vl(r) = pvl(r) + jt.sl(r) * qd;
      jt.aa(r) = paa(r) + jt.sa(r) * qdd - jt.ua(r) * qd;
      jt.al(r) = pal(r) + jt.sl(r) * qdd - jt.ul(r) * qd;
    }
    jt.mass = 0.0;
    jt.h = zero;
    jt.Ha = zero;
    jt.Hl = zero;
    jt.Fa = zero;
    jt.Fl = zero;
    jt.Ibar.setZero();
    jt.B.setZero();
    if (jt.body < 0) continue;
    const Inertia& inertia = model.bodies[static_cast<std::size_t>(jt.body)].inertia;
    const Matrix3<S>& R = kinematics.oRi[static_cast<std::size_t>(jt.body)];
    const double m = inertia.mass;
    const V3 c =
        kinematics.oPi[static_cast<std::size_t>(jt.body)] + times_constant_vector(R, inertia.com);
    const Matrix3<S> RI = times_constant(R, inertia.inertia_com);
    jt.mass = m;
    for (int r = 0; r < 3; ++r) jt.h(r) = c(r) * m;
    const S hc = dot(jt.h, c);
    for (int r = 0; r < 3; ++r)
      for (int s = 0; s <= r; ++s) {
        // Ī = R I_c Rᵀ + m (|c|² 1 − c cᵀ).
        S entry = RI(r, 0) * R(s, 0) + RI(r, 1) * R(s, 1) + RI(r, 2) * R(s, 2) - jt.h(r) * c(s);
        if (r == s) entry += hc;
        jt.Ibar(r, s) = entry;
        jt.Ibar(s, r) = entry;
      }
    const V3& w = jt.va;
    const V3& v = jt.vl;
    // H = I v, f = I a + v ×* I v.
    jt.Ha = sym_times(jt.Ibar, w) + cross<S>(jt.h, v);
    jt.Hl = cross<S>(w, jt.h);
    for (int r = 0; r < 3; ++r) jt.Hl(r) += v(r) * m;
    jt.Fa =
        sym_times(jt.Ibar, jt.aa) + cross<S>(jt.h, jt.al) + cross<S>(w, jt.Ha) + cross<S>(v, jt.Hl);
    jt.Fl = cross<S>(jt.aa, jt.h) + cross<S>(w, jt.Hl);
    for (int r = 0; r < 3; ++r) jt.Fl(r) += jt.al(r) * m;
    // B = [ω]× Ī − Ī [ω]× − h vᵀ − v hᵀ + 2 (v·h) 1, with [ω]× Ī = X and −Ī [ω]× = Xᵀ.
    Matrix3<S> X;
    for (int s = 0; s < 3; ++s) X.col(s) = cross<S>(w, V3(jt.Ibar.col(s)));
    const S vh2 = dot(v, jt.h) * 2.0;
    for (int r = 0; r < 3; ++r)
      for (int s = 0; s <= r; ++s) {
        S entry = X(r, s) + X(s, r) - jt.h(r) * v(s) - v(r) * jt.h(s);
        if (r == s) entry += vh2;
        jt.B(r, s) = entry;
        jt.B(s, r) = entry;
      }
  }

  // Backward sweep: composites of the subtrees.
  for (int k = count - 1; k > 0; --k) {
    const Joint& jt = out.joints[static_cast<std::size_t>(k)];
    Joint& parent = out.joints[static_cast<std::size_t>(jt.parent)];
    parent.mass += jt.mass;
    parent.h += jt.h;
    parent.Ha += jt.Ha;
    parent.Hl += jt.Hl;
    parent.Fa += jt.Fa;
    parent.Fl += jt.Fl;
    parent.Ibar += jt.Ibar;
    parent.B += jt.B;
  }

  // Per joint: Y S, (Cᵀ S)_ω, γ, ν; τ.
  for (int k = 0; k < count; ++k) {
    Joint& jt = out.joints[static_cast<std::size_t>(k)];
    const double m = jt.mass;
    auto Y = [&](const V3& a, const V3& l, V3& ya, V3& yl) {
      ya = sym_times(jt.Ibar, a) + cross<S>(jt.h, l);
      yl = cross<S>(a, jt.h);
      for (int r = 0; r < 3; ++r) yl(r) += l(r) * m;
    };
    Y(jt.sa, jt.sl, jt.Pa, jt.Pl);
    jt.Qa = sym_times(jt.B, jt.sa) + cross<S>(jt.Ha, jt.sa) + scaled(2.0, cross<S>(jt.Hl, jt.sl));
    V3 ya, yl;
    // γ = S ×* F − Y α − C u, C m = (B m_ω − H_ω × m_ω; −2 H_lin × m_ω).
    Y(jt.alpha_a, jt.alpha_l, ya, yl);
    jt.ga = cross<S>(jt.sa, jt.Fa) + cross<S>(jt.sl, jt.Fl) - ya - sym_times(jt.B, jt.ua) +
            cross<S>(jt.Ha, jt.ua);
    jt.gl = cross<S>(jt.sa, jt.Fl) - yl + scaled(2.0, cross<S>(jt.Hl, jt.ua));
    // ν = C S − 2 Y u.
    Y(jt.ua, jt.ul, ya, yl);
    jt.na = sym_times(jt.B, jt.sa) - cross<S>(jt.Ha, jt.sa) - scaled(2.0, ya);
    jt.nl = scaled(2.0, V3(cross<S>(jt.sa, jt.Hl) - yl));
    if (k >= 6) out.tau(k - 6) = dot(jt.sa, jt.Fa) + dot(jt.sl, jt.Fl);
  }

  // Pairs: ∂τ_i with respect to the coordinates of i's ancestors (and i), then of its descendants.
  out.dtau.setZero();
  for (int k = 6; k < count; ++k) {
    const Joint& ji = out.joints[static_cast<std::size_t>(k)];
    const int row = k - 6;
    for (int a = k; a >= 0; a = out.joints[static_cast<std::size_t>(a)].parent) {
      const Joint& ja = out.joints[static_cast<std::size_t>(a)];
      const S pu = dot(ji.Pa, ja.ua) + dot(ji.Pl, ja.ul);
      out.dtau(row, ja.column) =
          -(dot(ji.Pa, ja.alpha_a) + dot(ji.Pl, ja.alpha_l)) - dot(ji.Qa, ja.ua);
      out.dtau(row, nv + ja.column) = dot(ji.Qa, ja.sa) - pu * 2.0;
      out.dtau(row, 2 * nv + ja.column) = dot(ji.Pa, ja.sa) + dot(ji.Pl, ja.sl);
    }
    for (int a = ji.parent; a >= 6; a = out.joints[static_cast<std::size_t>(a)].parent) {
      const Joint& ja = out.joints[static_cast<std::size_t>(a)];
      const int up = a - 6;
      out.dtau(up, ji.column) = dot(ja.sa, ji.ga) + dot(ja.sl, ji.gl);
      out.dtau(up, nv + ji.column) = dot(ja.sa, ji.na) + dot(ja.sl, ji.nl);
      out.dtau(up, 2 * nv + ji.column) = dot(ja.sa, ji.Pa) + dot(ja.sl, ji.Pl);
    }
  }

  // Base wrench: F_0 about the base origin p.
  const Joint& total = out.joints[0];
  out.base_force = total.Fl;
  out.base_moment = total.Fa - cross<S>(base_origin, total.Fl);
  out.dwrench.setZero();
  for (int k = 0; k < count; ++k) {
    const Joint& jt = out.joints[static_cast<std::size_t>(k)];
    const V3* blocks[3][2] = {{&jt.ga, &jt.gl}, {&jt.na, &jt.nl}, {&jt.Pa, &jt.Pl}};
    for (int kind = 0; kind < 3; ++kind) {
      const V3& da = *blocks[kind][0];
      const V3& dl = *blocks[kind][1];
      V3 moment = da - cross<S>(base_origin, dl);
      if (kind == 0 && k < 6 && base.translation[static_cast<std::size_t>(k)])
        moment -= cross<S>(jt.sl, total.Fl);
      const int column = kind * nv + jt.column;
      for (int r = 0; r < 3; ++r) {
        out.dwrench(r, column) = dl(r);
        out.dwrench(3 + r, column) = moment(r);
      }
    }
  }
}

}  // namespace mcpc::model
