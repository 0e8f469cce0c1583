// Small scalar-generic helpers of spatial algebra. Scalar-dependent functions (sin, cos, sqrt) are
// called unqualified after `using std::…`, so a polynomial or derivative scalar type with its own
// overloads found by argument-dependent lookup works without a copy of any algorithm.
#pragma once

#include <algorithm>
#include <cmath>
#include <type_traits>

#include <Eigen/Core>

namespace mcpc::model {

template <typename S>
using Vector3 = Eigen::Matrix<S, 3, 1>;
template <typename S>
using Vector6 = Eigen::Matrix<S, 6, 1>;
template <typename S>
using Matrix3 = Eigen::Matrix<S, 3, 3>;
template <typename S>
using VectorX = Eigen::Matrix<S, Eigen::Dynamic, 1>;
template <typename S>
using MatrixX = Eigen::Matrix<S, Eigen::Dynamic, Eigen::Dynamic>;

// r = a·b + c·d (+ e·f), r = a·b − c·d and r = Σ k_j x_j (constant double k_j): the building blocks
// of the helpers below. These generic forms are the plain expressions; a derivative scalar provides
// overloads (found by argument-dependent lookup) that evaluate them in one pass into r, without a
// temporary per product and per sum. r is never one of the operands. For plain arithmetic scalars
// the helpers keep the expression form, which the compiler vectorises (the double RNEA measured
// slower through the element-wise form).
template <typename S, typename A, typename B, typename C, typename D>
inline void assign_product_sum(S& r, const A& a, const B& b, const C& c, const D& d) {
  r = a * b + c * d;
}
template <typename S, typename A, typename B, typename C, typename D, typename E, typename F>
inline void assign_product_sum(S& r, const A& a, const B& b, const C& c, const D& d, const E& e,
                               const F& f) {
  r = a * b + c * d + e * f;
}
template <typename S, typename A, typename B, typename C, typename D>
inline void assign_product_difference(S& r, const A& a, const B& b, const C& c, const D& d) {
  r = a * b - c * d;
}
template <typename S, typename A, typename B>
inline void assign_linear_combination(S& r, double ka, const A& a, double kb, const B& b) {
  r = ka * a + kb * b;
}
template <typename S, typename A, typename B, typename C>
inline void assign_linear_combination(S& r, double ka, const A& a, double kb, const B& b, double kc,
                                      const C& c) {
  r = ka * a + kb * b + kc * c;
}

// r += a·b + c·d, r += a·b − c·d, r += ka·a + kb·b.
template <typename S, typename A, typename B, typename C, typename D>
inline void add_product_sum(S& r, const A& a, const B& b, const C& c, const D& d) {
  r += a * b + c * d;
}
template <typename S, typename A, typename B, typename C, typename D>
inline void add_product_difference(S& r, const A& a, const B& b, const C& c, const D& d) {
  r += a * b - c * d;
}
template <typename S, typename A, typename B>
inline void add_linear_combination(S& r, double ka, const A& a, double kb, const B& b) {
  r += ka * a + kb * b;
}

// a × b, written out so that it needs nothing but + − × of the scalar.
template <typename S, typename A, typename B>
inline Vector3<S> cross(const A& a, const B& b) {
  Vector3<S> r;
  if constexpr (std::is_arithmetic_v<S>) {
    r = Vector3<S>(a(1) * b(2) - a(2) * b(1), a(2) * b(0) - a(0) * b(2), a(0) * b(1) - a(1) * b(0));
  } else {
    assign_product_difference(r(0), a(1), b(2), a(2), b(1));
    assign_product_difference(r(1), a(2), b(0), a(0), b(2));
    assign_product_difference(r(2), a(0), b(1), a(1), b(0));
  }
  return r;
}

// r += a × b for a 3-vector r of scalar S (a Vector3 or a segment of a spatial vector).
template <typename S, typename R, typename A, typename B>
inline void add_cross(R& r, const A& a, const B& b) {
  if constexpr (std::is_arithmetic_v<S>) {
    r += cross<S>(a, b);
  } else {
    add_product_difference(r(0), a(1), b(2), a(2), b(1));
    add_product_difference(r(1), a(2), b(0), a(0), b(2));
    add_product_difference(r(2), a(0), b(1), a(1), b(0));
  }
}

// Rotation by angle θ about the unit axis k: R = I + sin θ [k]× + (1 − cos θ) [k]×² (Rodrigues).
template <typename S>
inline Matrix3<S> axis_angle(const Eigen::Vector3d& k, const S& theta) {
  using std::cos;
  using std::sin;
  const S s = sin(theta);
  const S c = cos(theta);
  const S t = S(1.0) - c;
  Matrix3<S> R;
  R(0, 0) = c + t * (k.x() * k.x());
  R(1, 1) = c + t * (k.y() * k.y());
  R(2, 2) = c + t * (k.z() * k.z());
  R(0, 1) = t * (k.x() * k.y()) - s * k.z();
  R(1, 0) = t * (k.x() * k.y()) + s * k.z();
  R(0, 2) = t * (k.x() * k.z()) + s * k.y();
  R(2, 0) = t * (k.x() * k.z()) - s * k.y();
  R(1, 2) = t * (k.y() * k.z()) - s * k.x();
  R(2, 1) = t * (k.y() * k.z()) + s * k.x();
  return R;
}

// Roll, pitch, yaw (the URDF convention): R = Rz(yaw) Ry(pitch) Rx(roll), from the cosines and
// sines of the three angles (callers on polynomial scalars reuse them for the angular velocity).
template <typename S>
inline void rpy_rotation(const S& cr, const S& sr, const S& cp, const S& sp, const S& cy,
                         const S& sy, Matrix3<S>& R) {
  R(0, 0) = cy * cp;
  R(0, 1) = cy * sp * sr - sy * cr;
  R(0, 2) = cy * sp * cr + sy * sr;
  R(1, 0) = sy * cp;
  R(1, 1) = sy * sp * sr + cy * cr;
  R(1, 2) = sy * sp * cr - cy * sr;
  R(2, 0) = -sp;
  R(2, 1) = cp * sr;
  R(2, 2) = cp * cr;
}

// The same from the angles (rad).
inline Eigen::Matrix3d rpy_to_matrix(double roll, double pitch, double yaw) {
  Eigen::Matrix3d R;
  rpy_rotation(std::cos(roll), std::sin(roll), std::cos(pitch), std::sin(pitch), std::cos(yaw),
               std::sin(yaw), R);
  return R;
}

// The inverse: (roll, pitch, yaw) of R = Rz(yaw) Ry(pitch) Rx(roll), with pitch in [−π/2, π/2]
// (rad). Singular at pitch = ±π/2, where only roll ± yaw is defined. R(2, 0) = −sin(pitch) is
// clamped to [−1, 1] so that rounding in a product of rotations cannot give NaN.
inline Eigen::Vector3d rpy_from_matrix(const Eigen::Matrix3d& R) {
  return {std::atan2(R(2, 1), R(2, 2)), -std::asin(std::clamp(R(2, 0), -1.0, 1.0)),
          std::atan2(R(1, 0), R(0, 0))};
}

// Constant double data lifted to the scalar type S (a no-op for S = double).
template <typename S, typename Derived>
inline auto lift(const Eigen::MatrixBase<Derived>& m) {
  return m.template cast<S>();
}

}  // namespace mcpc::model

namespace mcpc::model {

// The plain value of a scalar (the constant term of a polynomial scalar, the value of a dual
// number), for the few decisions that need one, such as detecting a singular system. A scalar
// type provides its own `value_of` in its namespace, found by argument-dependent lookup.
inline double value_of(double x) {
  return x;
}

// A·x, Aᵀ·x and A·B for 3×3 blocks. A may hold constant doubles (TA = double) while x or B hold
// scalar S: the products are then double × S, cheaper than lifting A to S for polynomial scalars.
// r_i = Σ_j A_ij x_j for a constant or scalar-S row.
template <typename TA, typename S, typename X0, typename X1, typename X2>
inline void assign_row_times(S& r, const TA& a0, const X0& x0, const TA& a1, const X1& x1,
                             const TA& a2, const X2& x2) {
  if constexpr (std::is_arithmetic_v<TA>)
    assign_linear_combination(r, a0, x0, a1, x1, a2, x2);
  else
    assign_product_sum(r, a0, x0, a1, x1, a2, x2);
}
template <typename TA, typename S>
inline Vector3<S> times(const Matrix3<TA>& A, const Vector3<S>& x) {
  Vector3<S> r;
  if constexpr (std::is_arithmetic_v<S>) {
    r = Vector3<S>(A(0, 0) * x(0) + A(0, 1) * x(1) + A(0, 2) * x(2),
                   A(1, 0) * x(0) + A(1, 1) * x(1) + A(1, 2) * x(2),
                   A(2, 0) * x(0) + A(2, 1) * x(1) + A(2, 2) * x(2));
  } else {
    for (int i = 0; i < 3; ++i) assign_row_times(r(i), A(i, 0), x(0), A(i, 1), x(1), A(i, 2), x(2));
  }
  return r;
}
template <typename S>
inline Vector3<S> transpose_times(const Matrix3<S>& A, const Vector3<S>& x) {
  Vector3<S> r;
  if constexpr (std::is_arithmetic_v<S>) {
    r = Vector3<S>(A(0, 0) * x(0) + A(1, 0) * x(1) + A(2, 0) * x(2),
                   A(0, 1) * x(0) + A(1, 1) * x(1) + A(2, 1) * x(2),
                   A(0, 2) * x(0) + A(1, 2) * x(1) + A(2, 2) * x(2));
  } else {
    for (int i = 0; i < 3; ++i) assign_row_times(r(i), A(0, i), x(0), A(1, i), x(1), A(2, i), x(2));
  }
  return r;
}
template <typename TA, typename S>
inline Matrix3<S> times(const Matrix3<TA>& A, const Matrix3<S>& B) {
  Matrix3<S> C;
  if constexpr (std::is_arithmetic_v<S>) {
    for (int i = 0; i < 3; ++i)
      for (int j = 0; j < 3; ++j)
        C(i, j) = A(i, 0) * B(0, j) + A(i, 1) * B(1, j) + A(i, 2) * B(2, j);
  } else {
    for (int i = 0; i < 3; ++i)
      for (int j = 0; j < 3; ++j)
        assign_row_times(C(i, j), A(i, 0), B(0, j), A(i, 1), B(1, j), A(i, 2), B(2, j));
  }
  return C;
}
// A·B with scalar-S A and constant double B.
template <typename S>
inline Matrix3<S> times_constant(const Matrix3<S>& A, const Eigen::Matrix3d& B) {
  if constexpr (std::is_arithmetic_v<S>) {
    return times(A, B);
  } else {
    Matrix3<S> C;
    for (int i = 0; i < 3; ++i)
      for (int j = 0; j < 3; ++j)
        assign_linear_combination(C(i, j), B(0, j), A(i, 0), B(1, j), A(i, 1), B(2, j), A(i, 2));
    return C;
  }
}

// Constant double vector (a joint axis) times a scalar-S factor.
template <typename S>
inline Vector3<S> along(const Eigen::Vector3d& k, const S& s) {
  return Vector3<S>(k.x() * s, k.y() * s, k.z() * s);
}

// Constant double factor times a scalar-S vector.
template <typename S>
inline Vector3<S> scaled(double s, const Vector3<S>& x) {
  return Vector3<S>(s * x(0), s * x(1), s * x(2));
}

// a × k and k × a for a constant double vector k: only S × double products (a polynomial or
// derivative scalar multiplied by a double costs a fraction of a product of two scalars).
template <typename S, typename A>
inline Vector3<S> cross_constant(const A& a, const Eigen::Vector3d& k) {
  Vector3<S> r;
  if constexpr (std::is_arithmetic_v<S>) {
    r = Vector3<S>(a(1) * k(2) - a(2) * k(1), a(2) * k(0) - a(0) * k(2), a(0) * k(1) - a(1) * k(0));
  } else {
    assign_linear_combination(r(0), k(2), a(1), -k(1), a(2));
    assign_linear_combination(r(1), k(0), a(2), -k(2), a(0));
    assign_linear_combination(r(2), k(1), a(0), -k(0), a(1));
  }
  return r;
}
// k × b = b × (−k).
template <typename S, typename B>
inline Vector3<S> constant_cross(const Eigen::Vector3d& k, const B& b) {
  return cross_constant<S>(b, Eigen::Vector3d(-k));
}
// r += a × k and r += k × b for a constant double vector k.
template <typename S, typename R, typename A>
inline void add_cross_constant(R& r, const A& a, const Eigen::Vector3d& k) {
  if constexpr (std::is_arithmetic_v<S>) {
    r += cross_constant<S>(a, k);
  } else {
    add_linear_combination(r(0), k(2), a(1), -k(1), a(2));
    add_linear_combination(r(1), k(0), a(2), -k(2), a(0));
    add_linear_combination(r(2), k(1), a(0), -k(0), a(1));
  }
}
template <typename S, typename R, typename B>
inline void add_constant_cross(R& r, const Eigen::Vector3d& k, const B& b) {
  add_cross_constant<S>(r, b, Eigen::Vector3d(-k));
}
// A·k for a scalar-S matrix A and a constant double vector k.
template <typename S>
inline Vector3<S> times_constant_vector(const Matrix3<S>& A, const Eigen::Vector3d& k) {
  if constexpr (std::is_arithmetic_v<S>) {
    return times(A, k);
  } else {
    Vector3<S> r;
    for (int i = 0; i < 3; ++i)
      assign_linear_combination(r(i), k(0), A(i, 0), k(1), A(i, 1), k(2), A(i, 2));
    return r;
  }
}

// Constant double vector lifted to S.
template <typename S>
inline Vector3<S> constant(const Eigen::Vector3d& k) {
  return Vector3<S>(S(k.x()), S(k.y()), S(k.z()));
}

}  // namespace mcpc::model
