// Truncated Taylor polynomial scalar: mcpc::taylor::Taylor<T, N>.
//
// A Taylor<T, N> holds the coefficients c_0..c_N of a polynomial in one variable s (in mcpc, the
// normalised time of an interval, s in [0, 1], expanded at the interval start s = 0):
//
//     x(s) = c_0 + c_1 s + ... + c_N s^N + O(s^(N+1)).
//
// Arithmetic and elementary functions act on the whole series and drop every term of degree above
// N, so f(x(s)) computed with this type has exactly the first N+1 Taylor coefficients of the true
// composite function at s = 0 (up to rounding). That is the paper's eq. (5.2): each constraint over
// an interval becomes an order-N polynomial whose coefficients depend on the parameters.
//
// The type is a drop-in scalar for templated algorithms: hidden-friend arithmetic operators, free
// functions found by argument-dependent lookup (sin, cos, sqrt, atan2, ...; generic code writes
// `using std::sin; sin(x)`), and Eigen::NumTraits so it works in fixed and dynamic Eigen matrices,
// including products with plain `T` scalars and matrices of `T` mixed in.
//
// Comparisons. A polynomial has no total order; `==`/`!=` compare every coefficient. Branching code
// must say what it means: `value(x)` is the value at the expansion point, and `sign(x)` is the sign
// of x(s) for s -> 0+ (the first non-zero coefficient), which is what one-sided expansions over
// [0, 1] need (see abs()).
#pragma once

#include <array>
#include <cmath>
#include <concepts>
#include <cstddef>
#include <limits>
#include <ostream>
#include <type_traits>

#include <Eigen/Core>

namespace mcpc::taylor {

template <typename T, int N = 5>
class Taylor {
  static_assert(std::is_floating_point_v<T>, "Taylor<T, N>: T must be a floating-point type");
  static_assert(N >= 1 && N <= 16, "Taylor<T, N>: order N must be in [1, 16]");

 public:
  using value_type = T;
  static constexpr int order = N;
  static constexpr int size = N + 1;

  // The zero polynomial.
  constexpr Taylor() : c_{} {}
  // A constant polynomial; implicit so that generic code can write `Scalar x = 0;`, `x * 2.0`.
  template <typename U>
  requires std::is_arithmetic_v<U>
  constexpr Taylor(U constant) : c_{} {  // NOLINT(google-explicit-constructor)
    c_[0] = static_cast<T>(constant);
  }
  explicit constexpr Taylor(const std::array<T, N + 1>& coefficients) : c_(coefficients) {}

  // The polynomial `start + slope * s` (the independent variable, scaled and shifted).
  static constexpr Taylor variable(T start, T slope = T(1)) {
    Taylor x(start);
    x.c_[1] = slope;
    return x;
  }

  constexpr T& operator[](int k) { return c_[static_cast<std::size_t>(k)]; }
  constexpr const T& operator[](int k) const { return c_[static_cast<std::size_t>(k)]; }
  constexpr const std::array<T, N + 1>& coefficients() const { return c_; }
  constexpr std::array<T, N + 1>& coefficients() { return c_; }

  // Value of the truncated polynomial at s (Horner).
  constexpr T operator()(T s) const {
    T result = c_[N];
    for (int k = N - 1; k >= 0; --k) result = result * s + c_[static_cast<std::size_t>(k)];
    return result;
  }

  // --- compound assignment -------------------------------------------------------------------
  constexpr Taylor& operator+=(const Taylor& b) {
    for (int k = 0; k <= N; ++k) (*this)[k] += b[k];
    return *this;
  }
  constexpr Taylor& operator-=(const Taylor& b) {
    for (int k = 0; k <= N; ++k) (*this)[k] -= b[k];
    return *this;
  }
  constexpr Taylor& operator+=(T b) {
    c_[0] += b;
    return *this;
  }
  constexpr Taylor& operator-=(T b) {
    c_[0] -= b;
    return *this;
  }
  constexpr Taylor& operator*=(T b) {
    for (auto& ck : c_) ck *= b;
    return *this;
  }
  constexpr Taylor& operator/=(T b) {
    for (auto& ck : c_) ck /= b;
    return *this;
  }
  constexpr Taylor& operator*=(const Taylor& b) { return *this = *this * b; }
  constexpr Taylor& operator/=(const Taylor& b) { return *this = *this / b; }

  // --- arithmetic (hidden friends: found by ADL, allow conversions of the other operand) -------
  friend constexpr Taylor operator+(const Taylor& a) { return a; }
  friend constexpr Taylor operator-(const Taylor& a) {
    Taylor r;
    for (int k = 0; k <= N; ++k) r[k] = -a[k];
    return r;
  }
  friend constexpr Taylor operator+(Taylor a, const Taylor& b) { return a += b; }
  friend constexpr Taylor operator-(Taylor a, const Taylor& b) { return a -= b; }
  friend constexpr Taylor operator+(Taylor a, T b) { return a += b; }
  friend constexpr Taylor operator+(T a, Taylor b) { return b += a; }
  friend constexpr Taylor operator-(Taylor a, T b) { return a -= b; }
  friend constexpr Taylor operator-(T a, const Taylor& b) {
    Taylor r = -b;
    r[0] += a;
    return r;
  }
  friend constexpr Taylor operator*(Taylor a, T b) { return a *= b; }
  friend constexpr Taylor operator*(T a, Taylor b) { return b *= a; }
  friend constexpr Taylor operator/(Taylor a, T b) { return a /= b; }

  // Cauchy product truncated at degree N: (ab)_k = sum_{i=0..k} a_i b_{k-i}.
  friend constexpr Taylor operator*(const Taylor& a, const Taylor& b) {
    Taylor r;
    for (int k = 0; k <= N; ++k) {
      T sum = a[0] * b[k];
      for (int i = 1; i <= k; ++i) sum += a[i] * b[k - i];
      r[k] = sum;
    }
    return r;
  }

  // Quotient q = a / b from q b = a: q_k = (a_k - sum_{i=1..k} b_i q_{k-i}) / b_0. Needs b_0 != 0.
  friend constexpr Taylor operator/(const Taylor& a, const Taylor& b) {
    Taylor q;
    const T inv_b0 = T(1) / b[0];
    for (int k = 0; k <= N; ++k) {
      T sum = a[k];
      for (int i = 1; i <= k; ++i) sum -= b[i] * q[k - i];
      q[k] = sum * inv_b0;
    }
    return q;
  }
  friend constexpr Taylor operator/(T a, const Taylor& b) { return Taylor(a) / b; }

  friend constexpr bool operator==(const Taylor& a, const Taylor& b) { return a.c_ == b.c_; }
  friend constexpr bool operator!=(const Taylor& a, const Taylor& b) { return !(a == b); }

  friend std::ostream& operator<<(std::ostream& os, const Taylor& a) {
    os << "[";
    for (int k = 0; k <= N; ++k) os << (k ? ", " : "") << a[k];
    return os << "]";
  }

 private:
  std::array<T, N + 1> c_;
};

// --- queries -------------------------------------------------------------------------------------

// Value at the expansion point s = 0.
template <typename T, int N>
constexpr T value(const Taylor<T, N>& x) {
  return x[0];
}
// The same under the name the model's algorithms look up by ADL for their few value decisions.
template <typename T, int N>
constexpr T value_of(const Taylor<T, N>& x) {
  return x[0];
}
// Plain scalars, so generic code can call value() on either.
template <typename T>
requires std::is_floating_point_v<T>
constexpr T value(T x) {
  return x;
}

// Sign of x(s) as s -> 0+: the sign of the first non-zero coefficient (0 for the zero polynomial).
template <typename T, int N>
constexpr int sign(const Taylor<T, N>& x) {
  for (int k = 0; k <= N; ++k) {
    if (x[k] > T(0)) return 1;
    if (x[k] < T(0)) return -1;
  }
  return 0;
}

// d/ds of the series. The top coefficient of the result is 0 (it would need c_{N+1}).
template <typename T, int N>
constexpr Taylor<T, N> derivative(const Taylor<T, N>& x) {
  Taylor<T, N> r;
  for (int k = 0; k < N; ++k) r[k] = static_cast<T>(k + 1) * x[k + 1];
  return r;
}

// Antiderivative with constant term `constant`; the term of degree N+1 is dropped.
template <typename T, int N>
constexpr Taylor<T, N> integral(const Taylor<T, N>& x, T constant = T(0)) {
  Taylor<T, N> r(constant);
  for (int k = 1; k <= N; ++k) r[k] = x[k - 1] / static_cast<T>(k);
  return r;
}

// The same series at another truncation order (higher orders pad with zeros).
template <int M, typename T, int N>
constexpr Taylor<T, M> truncate(const Taylor<T, N>& x) {
  Taylor<T, M> r;
  for (int k = 0; k <= (M < N ? M : N); ++k) r[k] = x[k];
  return r;
}

// --- elementary functions (free, found by ADL) ---------------------------------------------------

template <typename T, int N>
constexpr Taylor<T, N> square(const Taylor<T, N>& a) {
  // (a^2)_k = sum_{i+j=k} a_i a_j, using the symmetry i <-> j.
  Taylor<T, N> r;
  for (int k = 0; k <= N; ++k) {
    T sum = T(0);
    for (int i = 0; 2 * i < k; ++i) sum += a[i] * a[k - i];
    sum *= T(2);
    if (k % 2 == 0) sum += a[k / 2] * a[k / 2];
    r[k] = sum;
  }
  return r;
}

// Both sin and cos of a, from s' = c a', c' = -s a':
//   k s_k = sum_{j=1..k} j a_j c_{k-j},   k c_k = -sum_{j=1..k} j a_j s_{k-j}.
template <typename T, int N>
constexpr void sincos(const Taylor<T, N>& a, Taylor<T, N>& s, Taylor<T, N>& c) {
  using std::cos;
  using std::sin;
  s[0] = sin(a[0]);
  c[0] = cos(a[0]);
  std::array<T, N + 1> ja{};  // j a_j
  for (int j = 1; j <= N; ++j) ja[static_cast<std::size_t>(j)] = static_cast<T>(j) * a[j];
  for (int k = 1; k <= N; ++k) {
    T sum_s = T(0);
    T sum_c = T(0);
    for (int j = 1; j <= k; ++j) {
      sum_s += ja[static_cast<std::size_t>(j)] * c[k - j];
      sum_c += ja[static_cast<std::size_t>(j)] * s[k - j];
    }
    const T inv_k = T(1) / static_cast<T>(k);
    s[k] = sum_s * inv_k;
    c[k] = -sum_c * inv_k;
  }
}

template <typename T, int N>
constexpr Taylor<T, N> sin(const Taylor<T, N>& a) {
  Taylor<T, N> s, c;
  sincos(a, s, c);
  return s;
}

template <typename T, int N>
constexpr Taylor<T, N> cos(const Taylor<T, N>& a) {
  Taylor<T, N> s, c;
  sincos(a, s, c);
  return c;
}

template <typename T, int N>
constexpr Taylor<T, N> tan(const Taylor<T, N>& a) {
  Taylor<T, N> s, c;
  sincos(a, s, c);
  return s / c;
}

// e' = e a':  k e_k = sum_{j=1..k} j a_j e_{k-j}.
template <typename T, int N>
constexpr Taylor<T, N> exp(const Taylor<T, N>& a) {
  using std::exp;
  Taylor<T, N> e;
  e[0] = exp(a[0]);
  for (int k = 1; k <= N; ++k) {
    T sum = T(0);
    for (int j = 1; j <= k; ++j) sum += static_cast<T>(j) * a[j] * e[k - j];
    e[k] = sum / static_cast<T>(k);
  }
  return e;
}

// a l' = a':  l_k = (a_k - (1/k) sum_{j=1..k-1} j l_j a_{k-j}) / a_0.  Needs a_0 > 0.
template <typename T, int N>
constexpr Taylor<T, N> log(const Taylor<T, N>& a) {
  using std::log;
  Taylor<T, N> l;
  l[0] = log(a[0]);
  const T inv_a0 = T(1) / a[0];
  for (int k = 1; k <= N; ++k) {
    T sum = T(0);
    for (int j = 1; j < k; ++j) sum += static_cast<T>(j) * l[j] * a[k - j];
    l[k] = (a[k] - sum / static_cast<T>(k)) * inv_a0;
  }
  return l;
}

// r^2 = a:  r_k = (a_k - sum_{i=1..k-1} r_i r_{k-i}) / (2 r_0).  Needs a_0 > 0 (sqrt is not
// analytic at 0, so a series with a_0 = 0 has no Taylor expansion).
template <typename T, int N>
constexpr Taylor<T, N> sqrt(const Taylor<T, N>& a) {
  using std::sqrt;
  Taylor<T, N> r;
  r[0] = sqrt(a[0]);
  const T inv_2r0 = T(1) / (T(2) * r[0]);
  for (int k = 1; k <= N; ++k) {
    T sum = a[k];
    for (int i = 1; i < k; ++i) sum -= r[i] * r[k - i];
    r[k] = sum * inv_2r0;
  }
  return r;
}

// x^p for real p, from x y' = p y x':
//   y_k = (1 / (k x_0)) sum_{j=1..k} (p j - (k - j)) x_j y_{k-j}.  Needs x_0 > 0.
template <typename T, int N>
constexpr Taylor<T, N> pow(const Taylor<T, N>& x, T p) {
  using std::pow;
  Taylor<T, N> y;
  y[0] = pow(x[0], p);
  const T inv_x0 = T(1) / x[0];
  for (int k = 1; k <= N; ++k) {
    T sum = T(0);
    for (int j = 1; j <= k; ++j)
      sum += (p * static_cast<T>(j) - static_cast<T>(k - j)) * x[j] * y[k - j];
    y[k] = sum * inv_x0 / static_cast<T>(k);
  }
  return y;
}

// atan2(y, x): theta_0 = atan2(y_0, x_0) and theta' = (x y' - y x') / (x^2 + y^2). The derivative
// series is needed only up to degree N-1, which the truncated products give exactly.
template <typename T, int N>
constexpr Taylor<T, N> atan2(const Taylor<T, N>& y, const Taylor<T, N>& x) {
  using std::atan2;
  const Taylor<T, N> rate = (x * derivative(y) - y * derivative(x)) / (square(x) + square(y));
  return integral(rate, atan2(y[0], x[0]));
}

template <typename T, int N>
constexpr Taylor<T, N> atan(const Taylor<T, N>& a) {
  using std::atan;
  return integral(derivative(a) / (T(1) + square(a)), atan(a[0]));
}

// asin(a): theta' = a' / sqrt(1 - a^2). Needs |a_0| < 1.
template <typename T, int N>
constexpr Taylor<T, N> asin(const Taylor<T, N>& a) {
  using std::asin;
  return integral(derivative(a) / sqrt(T(1) - square(a)), asin(a[0]));
}

template <typename T, int N>
constexpr Taylor<T, N> acos(const Taylor<T, N>& a) {
  using std::acos;
  return integral(-derivative(a) / sqrt(T(1) - square(a)), acos(a[0]));
}

// |x(s)| for s in a right neighbourhood of 0: x or -x by sign(x) (see sign()). This is the exact
// series whenever x has no root inside the interval, which the caller must know.
template <typename T, int N>
constexpr Taylor<T, N> abs(const Taylor<T, N>& a) {
  return sign(a) < 0 ? -a : a;
}

template <typename T, int N>
constexpr Taylor<T, N> abs2(const Taylor<T, N>& a) {
  return square(a);
}

template <typename T, int N>
bool isfinite(const Taylor<T, N>& a) {
  for (int k = 0; k <= N; ++k)
    if (!std::isfinite(a[k])) return false;
  return true;
}

template <typename T, int N>
bool isnan(const Taylor<T, N>& a) {
  for (int k = 0; k <= N; ++k)
    if (std::isnan(a[k])) return true;
  return false;
}

template <typename T, int N>
bool isinf(const Taylor<T, N>& a) {
  return !isfinite(a) && !isnan(a);
}

// Identity customisation points Eigen looks up for real scalars.
template <typename T, int N>
constexpr const Taylor<T, N>& conj(const Taylor<T, N>& a) {
  return a;
}
template <typename T, int N>
constexpr const Taylor<T, N>& real(const Taylor<T, N>& a) {
  return a;
}
template <typename T, int N>
constexpr Taylor<T, N> imag(const Taylor<T, N>&) {
  return Taylor<T, N>();
}

}  // namespace mcpc::taylor

namespace Eigen {

template <typename T, int N>
struct NumTraits<mcpc::taylor::Taylor<T, N>> : NumTraits<T> {
  using Real = mcpc::taylor::Taylor<T, N>;
  using NonInteger = mcpc::taylor::Taylor<T, N>;
  using Nested = mcpc::taylor::Taylor<T, N>;
  using Literal = mcpc::taylor::Taylor<T, N>;
  enum {
    IsComplex = 0,
    IsInteger = 0,
    IsSigned = 1,
    RequireInitialization = 1,
    ReadCost = N + 1,
    AddCost = N + 1,
    // The truncated Cauchy product: (N+1)(N+2)/2 multiply-adds.
    MulCost = (N + 1) * (N + 2) / 2
  };
  static inline Real epsilon() { return Real(NumTraits<T>::epsilon()); }
  static inline Real dummy_precision() { return Real(NumTraits<T>::dummy_precision()); }
  static inline Real highest() { return Real(NumTraits<T>::highest()); }
  static inline Real lowest() { return Real(NumTraits<T>::lowest()); }
  static inline int digits10() { return NumTraits<T>::digits10(); }
};

// Products and sums of Taylor matrices with plain-T scalars and matrices.
template <typename T, int N, typename BinaryOp>
struct ScalarBinaryOpTraits<mcpc::taylor::Taylor<T, N>, T, BinaryOp> {
  using ReturnType = mcpc::taylor::Taylor<T, N>;
};
template <typename T, int N, typename BinaryOp>
struct ScalarBinaryOpTraits<T, mcpc::taylor::Taylor<T, N>, BinaryOp> {
  using ReturnType = mcpc::taylor::Taylor<T, N>;
};

}  // namespace Eigen
