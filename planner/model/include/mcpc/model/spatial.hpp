// Small scalar-generic helpers of spatial algebra. Scalar-dependent functions (sin, cos, sqrt) are
// called unqualified after `using std::…`, so a polynomial or derivative scalar type with its own
// overloads found by argument-dependent lookup works without a copy of any algorithm.
#pragma once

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

// a × b, written out so that it needs nothing but + − × of the scalar.
template <typename S, typename A, typename B>
inline Vector3<S> cross(const A& a, const B& b) {
  return Vector3<S>(a(1) * b(2) - a(2) * b(1), a(2) * b(0) - a(0) * b(2),
                    a(0) * b(1) - a(1) * b(0));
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
template <typename TA, typename S>
inline Vector3<S> times(const Matrix3<TA>& A, const Vector3<S>& x) {
  return Vector3<S>(A(0, 0) * x(0) + A(0, 1) * x(1) + A(0, 2) * x(2),
                    A(1, 0) * x(0) + A(1, 1) * x(1) + A(1, 2) * x(2),
                    A(2, 0) * x(0) + A(2, 1) * x(1) + A(2, 2) * x(2));
}
template <typename S>
inline Vector3<S> transpose_times(const Matrix3<S>& A, const Vector3<S>& x) {
  return Vector3<S>(A(0, 0) * x(0) + A(1, 0) * x(1) + A(2, 0) * x(2),
                    A(0, 1) * x(0) + A(1, 1) * x(1) + A(2, 1) * x(2),
                    A(0, 2) * x(0) + A(1, 2) * x(1) + A(2, 2) * x(2));
}
template <typename TA, typename S>
inline Matrix3<S> times(const Matrix3<TA>& A, const Matrix3<S>& B) {
  Matrix3<S> C;
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) C(i, j) = A(i, 0) * B(0, j) + A(i, 1) * B(1, j) + A(i, 2) * B(2, j);
  return C;
}
// A·B with scalar-S A and constant double B.
template <typename S>
inline Matrix3<S> times_constant(const Matrix3<S>& A, const Eigen::Matrix3d& B) {
  Matrix3<S> C;
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) C(i, j) = A(i, 0) * B(0, j) + A(i, 1) * B(1, j) + A(i, 2) * B(2, j);
  return C;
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
  return Vector3<S>(a(1) * k(2) - a(2) * k(1), a(2) * k(0) - a(0) * k(2),
                    a(0) * k(1) - a(1) * k(0));
}
template <typename S, typename B>
inline Vector3<S> constant_cross(const Eigen::Vector3d& k, const B& b) {
  return Vector3<S>(k(1) * b(2) - k(2) * b(1), k(2) * b(0) - k(0) * b(2),
                    k(0) * b(1) - k(1) * b(0));
}
// A·k for a scalar-S matrix A and a constant double vector k.
template <typename S>
inline Vector3<S> times_constant_vector(const Matrix3<S>& A, const Eigen::Vector3d& k) {
  return Vector3<S>(A(0, 0) * k(0) + A(0, 1) * k(1) + A(0, 2) * k(2),
                    A(1, 0) * k(0) + A(1, 1) * k(1) + A(1, 2) * k(2),
                    A(2, 0) * k(0) + A(2, 1) * k(1) + A(2, 2) * k(2));
}

// Constant double vector lifted to S.
template <typename S>
inline Vector3<S> constant(const Eigen::Vector3d& k) {
  return Vector3<S>(S(k.x()), S(k.y()), S(k.z()));
}

}  // namespace mcpc::model
