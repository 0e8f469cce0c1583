// Closed-form signed distances between collision primitives (sphere, capsule, box, plane), on any
// scalar S of the model code (double, Taylor, Dual): the optimiser's distances, where FCL's signed
// distance is unreliable (fcl #570, #493, #244) and cannot carry polynomial or dual scalars.
//
// Every function picks its closest features (segment parameters clamped or not, the box face or
// edge, the separating axis) from the plain values (value_of) and then evaluates the distance and
// witness points along those features in S. The derivative carried by S is therefore the
// derivative with the closest features held fixed: exact wherever the features do not change
// (away from ties), which is the gradient the collision constraint needs (paper, section 5.3).
//
// Conventions. A placement is world_R_shape, world_p_shape. Shapes in their own frame:
//   sphere   centre at the origin, radius r;
//   capsule  the points within r of the segment from (0, 0, −h) to (0, 0, h) (h = half_length);
//   box      |x_i| <= e_i (e = half_extents);
//   plane    the solid half-space z <= 0; its surface z = 0, outward normal +z.
// The result's distance is signed: > 0 the gap between the shapes, < 0 minus the penetration depth
// (sphere, capsule and box pairs exact, as the smallest translation along the returned normal
// that separates them; capsule–box: the depth of the capsule's deepest core point plus its radius,
// a lower bound on the translational depth that is continuous with the gap at contact).
// point_a and point_b are world witness points on a and b, normal the unit world vector from a
// towards b: distance = normal · (point_b − point_a), and moving b along +normal increases it.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <array>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <utility>

#include "mcpc/model/spatial.hpp"

namespace mcpc::collision {

using model::Matrix3;
using model::Vector3;

enum class ShapeKind { sphere, capsule, box, plane };

// Fixed structure of a primitive (doubles, in metres).
struct Shape {
  ShapeKind kind = ShapeKind::sphere;
  double radius = 0.0;                                     // sphere, capsule
  double half_length = 0.0;                                // capsule: half the core segment
  Eigen::Vector3d half_extents = Eigen::Vector3d::Zero();  // box

  static Shape sphere(double r) { return {ShapeKind::sphere, r, 0.0, Eigen::Vector3d::Zero()}; }
  static Shape capsule(double r, double length) {
    return {ShapeKind::capsule, r, 0.5 * length, Eigen::Vector3d::Zero()};
  }
  static Shape box(const Eigen::Vector3d& full_size) {
    return {ShapeKind::box, 0.0, 0.0, 0.5 * full_size};
  }
  static Shape plane() { return {ShapeKind::plane, 0.0, 0.0, Eigen::Vector3d::Zero()}; }
};

template <typename S>
struct Placement {
  Matrix3<S> R = Matrix3<S>::Identity();  // world_R_shape
  Vector3<S> p = Vector3<S>::Zero();      // world_p_shape
};

template <typename S>
struct Proximity {
  S distance = S(0.0);
  Vector3<S> point_a = Vector3<S>::Zero();
  Vector3<S> point_b = Vector3<S>::Zero();
  Vector3<S> normal = Vector3<S>(S(0.0), S(0.0), S(1.0));
};

// Signed distance, witness points and normal of the pair (a placed at A, b placed at B). Throws
// std::invalid_argument for plane–plane, which has no distance.
template <typename S>
Proximity<S> signed_distance(const Shape& a, const Placement<S>& A, const Shape& b,
                             const Placement<S>& B);

// ---------------------------------------------------------------------------------------------
// Implementation
// ---------------------------------------------------------------------------------------------
namespace detail {

template <typename S>
inline double val(const S& x) {
  using mcpc::model::value_of;
  return value_of(x);
}

template <typename S>
inline S dot3(const Vector3<S>& a, const Vector3<S>& b) {
  return a(0) * b(0) + a(1) * b(1) + a(2) * b(2);
}

template <typename S>
inline S norm3(const Vector3<S>& a) {
  using std::sqrt;
  return sqrt(dot3(a, a));
}

template <typename S>
inline Vector3<S> scaled(const Vector3<S>& a, const S& k) {
  return Vector3<S>(a(0) * k, a(1) * k, a(2) * k);
}

// Rᵀ (x − p): a world point in the shape frame; and back.
template <typename S>
inline Vector3<S> to_local(const Placement<S>& P, const Vector3<S>& x) {
  const Vector3<S> d = x - P.p;
  return Vector3<S>(P.R(0, 0) * d(0) + P.R(1, 0) * d(1) + P.R(2, 0) * d(2),
                    P.R(0, 1) * d(0) + P.R(1, 1) * d(1) + P.R(2, 1) * d(2),
                    P.R(0, 2) * d(0) + P.R(1, 2) * d(1) + P.R(2, 2) * d(2));
}
template <typename S>
inline Vector3<S> to_world_direction(const Placement<S>& P, const Vector3<S>& v) {
  return Vector3<S>(P.R(0, 0) * v(0) + P.R(0, 1) * v(1) + P.R(0, 2) * v(2),
                    P.R(1, 0) * v(0) + P.R(1, 1) * v(1) + P.R(1, 2) * v(2),
                    P.R(2, 0) * v(0) + P.R(2, 1) * v(1) + P.R(2, 2) * v(2));
}
template <typename S>
inline Vector3<S> to_world(const Placement<S>& P, const Vector3<S>& x) {
  return P.p + to_world_direction(P, x);
}

// The unit vector along d, or `fallback` when d is (numerically) zero: coincident witness points,
// where the normal is not defined and any unit vector is as good.
template <typename S>
inline Vector3<S> unit_or(const Vector3<S>& d, const Vector3<S>& fallback, S& length) {
  length = norm3(d);
  if (!(val(length) > 1e-12)) {
    length = S(0.0);
    return fallback;
  }
  const S inverse = S(1.0) / length;
  return scaled(d, inverse);
}

// The closest points of segments p0 + s (p1 − p0) and q0 + t (q1 − q0), s, t in [0, 1]
// (Ericson, Real-Time Collision Detection, 5.1.9). Clamped parameters become constants, so their
// derivatives are those of the features held fixed.
template <typename S>
inline std::pair<S, S> closest_parameters(const Vector3<S>& p0, const Vector3<S>& p1,
                                          const Vector3<S>& q0, const Vector3<S>& q1) {
  const Vector3<S> d1 = p1 - p0, d2 = q1 - q0, r = p0 - q0;
  const S a = dot3(d1, d1), e = dot3(d2, d2), f = dot3(d2, r);
  constexpr double tiny = 1e-18;
  const auto clamp01 = [](const S& x) {
    if (val(x) <= 0.0) return S(0.0);
    if (val(x) >= 1.0) return S(1.0);
    return x;
  };
  if (val(a) <= tiny && val(e) <= tiny) return {S(0.0), S(0.0)};
  if (val(a) <= tiny) return {S(0.0), clamp01(f / e)};
  const S c = dot3(d1, r);
  if (val(e) <= tiny) return {clamp01(-c / a), S(0.0)};
  const S b = dot3(d1, d2);
  const S denominator = a * e - b * b;
  // Parallel segments (denominator ~ 0): any s gives the same distance; s = 0 is a fixed choice.
  S s =
      val(denominator) > 1e-12 * val(a) * val(e) ? clamp01((b * f - c * e) / denominator) : S(0.0);
  S t = (b * s + f) / e;
  if (val(t) < 0.0) {
    t = S(0.0);
    s = clamp01(-c / a);
  } else if (val(t) > 1.0) {
    t = S(1.0);
    s = clamp01((b - c) / a);
  }
  return {s, t};
}

// A "swept sphere": the points within radius of the segment p0–p1 (p0 = p1 for a sphere).
template <typename S>
struct Core {
  Vector3<S> p0, p1;
  double radius = 0.0;
};

template <typename S>
inline Core<S> core_of(const Shape& shape, const Placement<S>& P) {
  if (shape.kind == ShapeKind::sphere) return {P.p, P.p, shape.radius};
  const Vector3<S> half(S(0.0), S(0.0), S(shape.half_length));
  return {to_world(P, Vector3<S>(-half)), to_world(P, half), shape.radius};
}

// Result for cores whose closest core points are ca (on a) and cb (on b).
template <typename S>
inline Proximity<S> from_core_points(const Vector3<S>& ca, const Vector3<S>& cb, double ra,
                                     double rb, const Vector3<S>& fallback_normal) {
  Proximity<S> out;
  S length;
  out.normal = unit_or(Vector3<S>(cb - ca), fallback_normal, length);
  out.distance = length - S(ra + rb);
  out.point_a = ca + scaled(out.normal, S(ra));
  out.point_b = cb - scaled(out.normal, S(rb));
  return out;
}

template <typename S>
inline Proximity<S> core_core(const Core<S>& a, const Core<S>& b) {
  const auto [s, t] = closest_parameters(a.p0, a.p1, b.p0, b.p1);
  const Vector3<S> ca = a.p0 + scaled(Vector3<S>(a.p1 - a.p0), s);
  const Vector3<S> cb = b.p0 + scaled(Vector3<S>(b.p1 - b.p0), t);
  return from_core_points(ca, cb, a.radius, b.radius, Vector3<S>(S(0.0), S(0.0), S(1.0)));
}

// Point x (box frame) against the box |x_i| <= e_i: the closest point of the box surface and the
// signed distance (negative inside, where the closest surface point is on the nearest face).
template <typename S>
struct BoxPoint {
  Vector3<S> surface;  // box frame
  Vector3<S> normal;   // box frame, out of the box towards x
  S distance;
};

template <typename S>
inline BoxPoint<S> box_point(const Eigen::Vector3d& e, const Vector3<S>& x) {
  BoxPoint<S> out;
  bool inside = true;
  for (int i = 0; i < 3; ++i) {
    if (val(x(i)) > e(i)) {
      out.surface(i) = S(e(i));
      inside = false;
    } else if (val(x(i)) < -e(i)) {
      out.surface(i) = S(-e(i));
      inside = false;
    } else {
      out.surface(i) = x(i);
    }
  }
  if (!inside) {
    S length;
    out.normal = unit_or(Vector3<S>(x - out.surface), Vector3<S>(S(0.0), S(0.0), S(1.0)), length);
    out.distance = length;
    return out;
  }
  // Inside: the face with the smallest depth e_i − |x_i|.
  int face = 0;
  double best = std::numeric_limits<double>::infinity();
  for (int i = 0; i < 3; ++i) {
    const double depth = e(i) - std::abs(val(x(i)));
    if (depth < best) {
      best = depth;
      face = i;
    }
  }
  const double sign = val(x(face)) >= 0.0 ? 1.0 : -1.0;
  out.surface = x;
  out.surface(face) = S(sign * e(face));
  out.normal = Vector3<S>::Zero();
  out.normal(face) = S(sign);
  out.distance = (sign > 0.0 ? x(face) : S(-1.0) * x(face)) - S(e(face));
  return out;
}

// The parameter interval [t0, t1] of the segment p0 + t (p1 − p0) inside the box (slab clipping),
// on values; false when the segment misses the box.
inline bool clip_to_box(const Eigen::Vector3d& e, const Eigen::Vector3d& p0,
                        const Eigen::Vector3d& p1, double& t0, double& t1) {
  t0 = 0.0;
  t1 = 1.0;
  const Eigen::Vector3d d = p1 - p0;
  for (int i = 0; i < 3; ++i) {
    if (std::abs(d(i)) < 1e-15) {
      if (std::abs(p0(i)) > e(i)) return false;
      continue;
    }
    double ta = (-e(i) - p0(i)) / d(i), tb = (e(i) - p0(i)) / d(i);
    if (ta > tb) std::swap(ta, tb);
    t0 = std::max(t0, ta);
    t1 = std::min(t1, tb);
    if (t0 > t1) return false;
  }
  return true;
}

template <typename S>
inline Eigen::Vector3d values(const Vector3<S>& x) {
  return {val(x(0)), val(x(1)), val(x(2))};
}

// The 12 edges of the box |x_i| <= e_i: edge k runs along axis k / 4, at the signs of the other
// two axes given by the bits of k % 4.
template <typename S>
inline std::pair<Vector3<S>, Vector3<S>> box_edge(const Eigen::Vector3d& e, int k) {
  const int axis = k / 4, u = (axis + 1) % 3, w = (axis + 2) % 3;
  Vector3<S> a, b;
  a(u) = b(u) = S((k & 1) ? e(u) : -e(u));
  a(w) = b(w) = S((k & 2) ? e(w) : -e(w));
  a(axis) = S(-e(axis));
  b(axis) = S(e(axis));
  return {a, b};
}

template <typename S>
inline Vector3<S> box_vertex(const Eigen::Vector3d& e, int k) {
  return Vector3<S>(S((k & 1) ? e(0) : -e(0)), S((k & 2) ? e(1) : -e(1)),
                    S((k & 4) ? e(2) : -e(2)));
}

// Core (segment or point, radius r) against a box, everything in the box frame; point_a on the
// core's shape, point_b on the box, normal from the core towards the box.
template <typename S>
inline Proximity<S> core_box_local(const Vector3<S>& p0, const Vector3<S>& p1, double radius,
                                   const Eigen::Vector3d& e) {
  const Eigen::Vector3d v0 = values(p0), v1 = values(p1);
  double t0, t1;
  if (clip_to_box(e, v0, v1, t0, t1)) {
    // The core enters the box: its deepest point maximises the concave depth
    // g(t) = min_i (e_i − |x_i(t)|) over [t0, t1], at an end or where two face depths cross.
    const Eigen::Vector3d d = v1 - v0;
    std::array<double, 32> candidates{};
    int count = 0;
    candidates[count++] = t0;
    candidates[count++] = t1;
    for (int i = 0; i < 6; ++i) {
      for (int j = i + 1; j < 6; ++j) {
        // face depth: e_a − s_a (v0_a + t d_a), s = ±1
        const int ai = i / 2, aj = j / 2;
        const double si = (i % 2) ? -1.0 : 1.0, sj = (j % 2) ? -1.0 : 1.0;
        const double slope = -si * d(ai) + sj * d(aj);
        if (std::abs(slope) < 1e-15) continue;
        const double t = ((e(ai) - si * v0(ai)) - (e(aj) - sj * v0(aj))) / slope;
        if (t > t0 && t < t1 && count < 32) candidates[count++] = t;
      }
    }
    double best_t = t0, best_depth = -std::numeric_limits<double>::infinity();
    for (int k = 0; k < count; ++k) {
      const Eigen::Vector3d x = v0 + candidates[k] * d;
      const double depth = (e - x.cwiseAbs()).minCoeff();
      if (depth > best_depth) {
        best_depth = depth;
        best_t = candidates[k];
      }
    }
    const Vector3<S> deepest = p0 + scaled(Vector3<S>(p1 - p0), S(best_t));
    const BoxPoint<S> bp = box_point(e, deepest);
    Proximity<S> out;
    out.normal = bp.normal;  // out of the box, i.e. the way the core leaves it; from b towards a
    out.normal = Vector3<S>(-out.normal);
    out.distance = bp.distance - S(radius);
    out.point_b = bp.surface;
    out.point_a = deepest + scaled(out.normal, S(radius));
    return out;
  }
  // Separate core: the closest pair is at a core end against the box, or between the core and one
  // of the box's edges (a face can be closest only where an end or an edge is as close).
  Proximity<S> best;
  double best_value = std::numeric_limits<double>::infinity();
  Vector3<S> core_point, box_surface;
  const auto consider_point = [&](const Vector3<S>& x) {
    const BoxPoint<S> bp = box_point(e, x);
    if (val(bp.distance) < best_value) {
      best_value = val(bp.distance);
      core_point = x;
      box_surface = bp.surface;
    }
  };
  consider_point(p0);
  consider_point(p1);
  for (int k = 0; k < 12; ++k) {
    const auto [a, b] = box_edge<S>(e, k);
    const auto [s, t] = closest_parameters(p0, p1, a, b);
    const Vector3<S> cp = p0 + scaled(Vector3<S>(p1 - p0), s);
    const Vector3<S> bpnt = a + scaled(Vector3<S>(b - a), t);
    const Vector3<S> gap = bpnt - cp;
    const double g = std::sqrt(val(dot3(gap, gap)));
    if (g < best_value - 1e-15) {
      best_value = g;
      core_point = cp;
      box_surface = bpnt;
    }
  }
  return from_core_points(core_point, box_surface, radius, 0.0,
                          Vector3<S>(S(0.0), S(0.0), S(-1.0)));
}

template <typename S>
inline Proximity<S> transform(const Placement<S>& P, const Proximity<S>& local) {
  Proximity<S> out;
  out.distance = local.distance;
  out.point_a = to_world(P, local.point_a);
  out.point_b = to_world(P, local.point_b);
  out.normal = to_world_direction(P, local.normal);
  return out;
}

template <typename S>
inline Proximity<S> core_box(const Core<S>& a, const Shape& box, const Placement<S>& B) {
  return transform(
      B, core_box_local(to_local(B, a.p0), to_local(B, a.p1), a.radius, box.half_extents));
}

template <typename S>
inline Proximity<S> swapped(Proximity<S> r) {
  std::swap(r.point_a, r.point_b);
  r.normal = Vector3<S>(-r.normal);
  return r;
}

// A box (A) against a box (B). Separate: the closest pair is a vertex against the other box or
// an edge against an edge. Overlapping: the separating-axis test's smallest overlap (face normals
// of either box and the edge cross products) is the exact penetration depth.
template <typename S>
inline Proximity<S> box_box(const Shape& a, const Placement<S>& A, const Shape& b,
                            const Placement<S>& B) {
  const Eigen::Vector3d ea = a.half_extents, eb = b.half_extents;
  // Separating-axis test on values first.
  Eigen::Matrix3d Ra, Rb;
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) {
      Ra(i, j) = val(A.R(i, j));
      Rb(i, j) = val(B.R(i, j));
    }
  const Eigen::Vector3d centre_gap = values(B.p) - values(A.p);
  double min_overlap = std::numeric_limits<double>::infinity();
  int best_axis = -1;
  const auto axis_of = [&](int k) -> Eigen::Vector3d {
    if (k < 3) return Ra.col(k);
    if (k < 6) return Rb.col(k - 3);
    return Ra.col((k - 6) / 3).cross(Rb.col((k - 6) % 3));
  };
  bool separated = false;
  for (int k = 0; k < 15; ++k) {
    Eigen::Vector3d L = axis_of(k);
    const double n = L.norm();
    if (n < 1e-9) continue;  // parallel edges: covered by the face axes
    L /= n;
    const double radius_a = (Ra.transpose() * L).cwiseAbs().dot(ea);
    const double radius_b = (Rb.transpose() * L).cwiseAbs().dot(eb);
    const double overlap = radius_a + radius_b - std::abs(L.dot(centre_gap));
    if (overlap < 0.0) {
      separated = true;
      break;
    }
    if (overlap < min_overlap) {
      min_overlap = overlap;
      best_axis = k;
    }
  }
  if (separated) {
    Proximity<S> best;
    double best_value = std::numeric_limits<double>::infinity();
    for (int k = 0; k < 8; ++k) {
      const Core<S> vertex{to_world(A, box_vertex<S>(ea, k)), to_world(A, box_vertex<S>(ea, k)),
                           0.0};
      const Proximity<S> r = core_box(vertex, b, B);
      if (val(r.distance) < best_value) {
        best_value = val(r.distance);
        best = r;
      }
      const Core<S> vertex_b{to_world(B, box_vertex<S>(eb, k)), to_world(B, box_vertex<S>(eb, k)),
                             0.0};
      const Proximity<S> rb = swapped(core_box(vertex_b, a, A));
      if (val(rb.distance) < best_value) {
        best_value = val(rb.distance);
        best = rb;
      }
    }
    for (int i = 0; i < 12; ++i) {
      const auto [a0, a1] = box_edge<S>(ea, i);
      const Core<S> edge_a{to_world(A, a0), to_world(A, a1), 0.0};
      for (int j = 0; j < 12; ++j) {
        const auto [b0, b1] = box_edge<S>(eb, j);
        const Core<S> edge_b{to_world(B, b0), to_world(B, b1), 0.0};
        const Proximity<S> r = core_core(edge_a, edge_b);
        if (val(r.distance) < best_value - 1e-15) {
          best_value = val(r.distance);
          best = r;
        }
      }
    }
    return best;
  }
  // Penetration along the axis of least overlap, evaluated in S: normal n from A towards B,
  // depth = r_A(n) + r_B(n) − n·(p_B − p_A), witness points the supports of B along −n and of A
  // along +n (one of them is a vertex inside the other box).
  Vector3<S> L;
  if (best_axis < 3) {
    L = A.R.col(best_axis);
  } else if (best_axis < 6) {
    L = B.R.col(best_axis - 3);
  } else {
    const Vector3<S> u = A.R.col((best_axis - 6) / 3), w = B.R.col((best_axis - 6) % 3);
    L = model::cross<S>(u, w);
    L = scaled(L, S(1.0) / norm3(L));
  }
  const Vector3<S> gap = B.p - A.p;
  if (val(dot3(L, gap)) < 0.0) L = Vector3<S>(-L);
  Vector3<S> support_a = A.p, support_b = B.p;
  S radius_a = S(0.0), radius_b = S(0.0);
  for (int i = 0; i < 3; ++i) {
    const Vector3<S> ai = A.R.col(i), bi = B.R.col(i);
    const S pa = dot3(L, ai), pb = dot3(L, bi);
    const double sa = val(pa) >= 0.0 ? 1.0 : -1.0, sb = val(pb) >= 0.0 ? 1.0 : -1.0;
    radius_a = radius_a + pa * S(sa * ea(i));
    radius_b = radius_b + pb * S(sb * eb(i));
    support_a = support_a + scaled(ai, S(sa * ea(i)));
    support_b = support_b - scaled(bi, S(sb * eb(i)));
  }
  Proximity<S> out;
  out.normal = L;
  out.distance = dot3(L, gap) - radius_a - radius_b;
  // Witnesses: B's deepest point, and its image on A's supporting plane along the normal.
  out.point_b = support_b;
  out.point_a = support_b - scaled(L, out.distance);
  (void)support_a;
  return out;
}

// A shape against the plane z = 0 of P (solid below): its lowest point.
template <typename S>
inline Proximity<S> shape_plane(const Shape& a, const Placement<S>& A, const Placement<S>& P) {
  const Vector3<S> n = P.R.col(2);
  Vector3<S> lowest;
  double radius = 0.0;
  if (a.kind == ShapeKind::box) {
    double best = std::numeric_limits<double>::infinity();
    for (int k = 0; k < 8; ++k) {
      const Vector3<S> v = to_world(A, box_vertex<S>(a.half_extents, k));
      const double h = val(dot3(n, Vector3<S>(v - P.p)));
      if (h < best) {
        best = h;
        lowest = v;
      }
    }
  } else {
    const Core<S> c = core_of(a, A);
    const double h0 = val(dot3(n, Vector3<S>(c.p0 - P.p)));
    const double h1 = val(dot3(n, Vector3<S>(c.p1 - P.p)));
    lowest = h0 <= h1 ? c.p0 : c.p1;
    radius = c.radius;
  }
  Proximity<S> out;
  const S height = dot3(n, Vector3<S>(lowest - P.p));
  out.distance = height - S(radius);
  out.normal = Vector3<S>(-n);  // from the shape down to the plane
  out.point_a = lowest - scaled(n, S(radius));
  out.point_b = lowest - scaled(n, height);
  return out;
}

inline bool is_core(ShapeKind k) {
  return k == ShapeKind::sphere || k == ShapeKind::capsule;
}

}  // namespace detail

template <typename S>
Proximity<S> signed_distance(const Shape& a, const Placement<S>& A, const Shape& b,
                             const Placement<S>& B) {
  using detail::is_core;
  if (a.kind == ShapeKind::plane && b.kind == ShapeKind::plane) {
    throw std::invalid_argument("signed_distance: two planes have no distance");
  }
  if (b.kind == ShapeKind::plane) return detail::shape_plane(a, A, B);
  if (a.kind == ShapeKind::plane) return detail::swapped(detail::shape_plane(b, B, A));
  if (is_core(a.kind) && is_core(b.kind)) {
    return detail::core_core(detail::core_of(a, A), detail::core_of(b, B));
  }
  if (is_core(a.kind)) return detail::core_box(detail::core_of(a, A), b, B);
  if (is_core(b.kind)) return detail::swapped(detail::core_box(detail::core_of(b, B), a, A));
  return detail::box_box(a, A, b, B);
}

}  // namespace mcpc::collision
