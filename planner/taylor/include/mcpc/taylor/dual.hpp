// Forward-mode derivative scalar over any scalar S: mcpc::planner::ad::Dual<S, K>.
//
// x = value + Σ_d tangent_d ε_d with ε_d ε_e = 0: K directional derivatives carried alongside the
// value. With S = Taylor<double, N> both the value and each tangent are polynomials in the
// interval's normalised time, so one pass of a templated model algorithm gives the Taylor
// coefficients of a quantity and of its pointwise partial derivatives with respect to K seeded
// inputs (rules: (ab)' = a'b + ab', (a/b)' = (a' − (a/b) b')/b, f(a)' = f'(a) a').
//
// Structure: a Dual whose tangents are known to be zero (it does not depend on any seeded input:
// a body outside the seeded joints' subtree, a model constant) is flagged inactive and its tangent
// arithmetic is skipped, so directions seeded on one limb cost little in the other limbs. The
// flag is exact bookkeeping of structural zeros, never a test on values.
//
// Layout: the tangents are stored coefficient-major, t[m][d] (coefficient m of the polynomial
// tangent in direction d), so every tangent operation is a loop over the K directions with a fixed
// trip count on contiguous doubles, which the compiler vectorises; a truncated product of a tangent
// with a value polynomial v is t'_k[·] = Σ_{i≤k} v_i t_{k−i}[·] (broadcast v_i, stream t).
//
// Fused forms (assign_product_sum, assign_product_difference, assign_linear_combination and the
// add_… variants, found by argument-dependent lookup from the model's spatial helpers) write
// a·b ± c·d (+ e·f) and Σ k_j x_j into their result in one pass over the tangents: copying a Dual
// copies all its tangents, so temporaries per product and per sum cost as much as the arithmetic.
#pragma once

#include <cassert>
#include <cmath>
#include <cstddef>
#include <cstring>
#include <type_traits>

#include <Eigen/Core>

#include "mcpc/model/spatial.hpp"
#include "mcpc/taylor/taylor.hpp"

namespace mcpc::planner::ad {

// A scalar seen as its M contiguous coefficients: a double is a polynomial of degree 0, a
// Taylor<double, N> has N + 1 coefficients (products truncated at degree N).
template <typename S>
struct Coefficients;
template <>
struct Coefficients<double> {
  static constexpr int size = 1;
  static const double* data(const double& x) { return &x; }
  static double* data(double& x) { return &x; }
};
template <int N>
struct Coefficients<taylor::Taylor<double, N>> {
  static constexpr int size = N + 1;
  static const double* data(const taylor::Taylor<double, N>& x) { return x.coefficients().data(); }
  static double* data(taylor::Taylor<double, N>& x) { return x.coefficients().data(); }
};

namespace kernel {

// r = v · t (truncated product per direction); r and t do not alias.
template <int M, int K>
inline void times_value(const double* v, const double* __restrict t, double* __restrict r) {
  for (int k = 0; k < M; ++k) {
    double* __restrict rk = r + k * K;
    const double* __restrict tk = t + k * K;
    const double v0 = v[0];
    for (int d = 0; d < K; ++d) rk[d] = v0 * tk[d];
    for (int i = 1; i <= k; ++i) {
      const double vi = v[i];
      const double* __restrict ti = t + (k - i) * K;
      for (int d = 0; d < K; ++d) rk[d] += vi * ti[d];
    }
  }
}

// r = v · t + w · u (the product rule); no aliasing with r.
template <int M, int K>
inline void times_value_sum(const double* v, const double* __restrict t, const double* w,
                            const double* __restrict u, double* __restrict r) {
  for (int k = 0; k < M; ++k) {
    double* __restrict rk = r + k * K;
    const double v0 = v[0], w0 = w[0];
    const double* __restrict tk = t + k * K;
    const double* __restrict uk = u + k * K;
    for (int d = 0; d < K; ++d) rk[d] = v0 * tk[d] + w0 * uk[d];
    for (int i = 1; i <= k; ++i) {
      const double vi = v[i], wi = w[i];
      const double* __restrict ti = t + (k - i) * K;
      const double* __restrict ui = u + (k - i) * K;
      for (int d = 0; d < K; ++d) rk[d] += vi * ti[d] + wi * ui[d];
    }
  }
}

// r = Σ_j v_j · t_j (truncated products per direction) over J value/tangent pairs, or r += … when
// Add; r aliases no t_j.
template <int M, int K, int J, bool Add>
inline void times_values(const double* const* v, const double* const* t, double* __restrict r) {
  // The K sums of one coefficient are accumulated in a local array the compiler keeps in vector
  // registers, and stored once.
  for (int k = 0; k < M; ++k) {
    double* __restrict rk = r + k * K;
    double sum[K];
    for (int d = 0; d < K; ++d) sum[d] = Add ? rk[d] : 0.0;
    for (int j = 0; j < J; ++j) {
      const double* __restrict tj = t[j];
      for (int i = 0; i <= k; ++i) {
        const double vi = v[j][i];
        const double* __restrict ti = tj + (k - i) * K;
        for (int d = 0; d < K; ++d) sum[d] += vi * ti[d];
      }
    }
    for (int d = 0; d < K; ++d) rk[d] = sum[d];
  }
}

// r = Σ_j c_j t_j (constant factors) over J tangents, or r += … when Add; r aliases no t_j.
template <int L, int J, bool Add>
inline void scaled_sum(const double* c, const double* const* t, double* __restrict r) {
  const double* __restrict t0 = t[0];
  if (Add)
    for (int e = 0; e < L; ++e) r[e] += c[0] * t0[e];
  else
    for (int e = 0; e < L; ++e) r[e] = c[0] * t0[e];
  for (int j = 1; j < J; ++j) {
    const double cj = c[j];
    const double* __restrict tj = t[j];
    for (int e = 0; e < L; ++e) r[e] += cj * tj[e];
  }
}

// In place, per direction: q ← q / b (truncated series division, q_k = (q_k − Σ_{i≥1} b_i
// q_{k−i}) / b_0, in increasing k so that q_{k−i} is already the quotient).
template <int M, int K>
inline void divide_in_place(double* __restrict q, const double* b) {
  const double inv_b0 = 1.0 / b[0];
  for (int k = 0; k < M; ++k) {
    double* __restrict qk = q + k * K;
    for (int i = 1; i <= k; ++i) {
      const double bi = b[i];
      const double* __restrict qi = q + (k - i) * K;
      for (int d = 0; d < K; ++d) qk[d] -= bi * qi[d];
    }
    for (int d = 0; d < K; ++d) qk[d] *= inv_b0;
  }
}

}  // namespace kernel

// Storage of K tangents that is left uninitialised on construction and copied only by its owner:
// most duals in a pass are inactive, and zeroing or copying K polynomial tangents for them would
// dominate the cost. A Dual reads its tangents only while active, after writing all of them.
template <int M, int K>
class TangentStorage {
 public:
  static constexpr int count = M * K;
  TangentStorage() {}  // NOLINT: deliberately uninitialised
  double* data() { return values_; }
  const double* data() const { return values_; }
  // Called only when `other` is active, i.e. fully written; GCC cannot see that invariant.
#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wmaybe-uninitialized"
  void copy_from(const TangentStorage& other) {
    std::memcpy(values_, other.values_, sizeof(values_));
  }
#pragma GCC diagnostic pop

 private:
  alignas(64) double values_[count];
};

template <typename S, int K>
class Dual {
  using C = Coefficients<S>;
  static constexpr int M = C::size;
  static constexpr int L = M * K;  // doubles of tangent storage

 public:
  using value_type = S;
  static constexpr int directions = K;

  Dual() : value_(0.0), active_(false) {}
  Dual(const Dual& other) : value_(other.value_), active_(other.active_) {
    if (active_) tangent_.copy_from(other.tangent_);
  }
  Dual& operator=(const Dual& other) {
    value_ = other.value_;
    active_ = other.active_;
    if (active_) tangent_.copy_from(other.tangent_);
    return *this;
  }
  // Constants: a plain double or a value of the underlying scalar. Implicit, as for S itself.
  Dual(double constant)
      : value_(constant), active_(false) {}  // NOLINT(google-explicit-constructor)
  template <typename U>
  requires(std::is_same_v<U, S> && !std::is_same_v<S, double>) Dual(const U& constant)
      : value_(constant), active_(false) {}  // NOLINT

  // An input with unit tangent in direction `d`.
  static Dual seeded(const S& value, int d) {
    Dual x(value);
    x.activate();
    x.tangent_.data()[d] = 1.0;  // coefficient 0 of direction d
    return x;
  }

  const S& value() const { return value_; }
  S& value() { return value_; }
  bool active() const { return active_; }
  // The tangent in direction d (zero when inactive).
  S tangent(int d) const {
    S r(0.0);
    if (active_) {
      double* out = C::data(r);
      for (int m = 0; m < M; ++m) out[m] = tangent_.data()[m * K + d];
    }
    return r;
  }
  // Coefficient m of the stored tangent in direction d; meaningful only when active().
  double tangent_coefficient(int m, int d) const { return tangent_.data()[m * K + d]; }
  // Sets the tangent in direction d (activating the dual, other directions zero if it was
  // inactive): for quantities whose derivatives are known in closed form.
  void set_tangent(int d, const S& t) {
    activate();
    const double* in = C::data(t);
    for (int m = 0; m < M; ++m) tangent_.data()[m * K + d] = in[m];
  }
  // Makes the tangents explicit zeros so they can be written.
  void activate() {
    if (!active_) {
      double* t = tangent_.data();
      for (int e = 0; e < L; ++e) t[e] = 0.0;
      active_ = true;
    }
  }

  Dual& operator+=(const Dual& b) {
    value_ += b.value_;
    if (b.active_) {
      if (active_) {
        double* __restrict t = tangent_.data();
        const double* __restrict u = b.tangent_.data();
        for (int e = 0; e < L; ++e) t[e] += u[e];
      } else {
        tangent_.copy_from(b.tangent_);
        active_ = true;
      }
    }
    return *this;
  }
  Dual& operator-=(const Dual& b) {
    value_ -= b.value_;
    if (b.active_) {
      double* __restrict t = tangent_.data();
      const double* __restrict u = b.tangent_.data();
      if (active_) {
        for (int e = 0; e < L; ++e) t[e] -= u[e];
      } else {
        for (int e = 0; e < L; ++e) t[e] = -u[e];
        active_ = true;
      }
    }
    return *this;
  }
  Dual& operator*=(const Dual& b) { return *this = *this * b; }
  Dual& operator/=(const Dual& b) { return *this = *this / b; }
  Dual& operator*=(double b) {
    value_ *= b;
    if (active_) {
      double* t = tangent_.data();
      for (int e = 0; e < L; ++e) t[e] *= b;
    }
    return *this;
  }

  friend Dual operator+(const Dual& a) { return a; }
  friend Dual operator-(const Dual& a) {
    Dual r;
    r.value_ = -a.value_;
    if (a.active_) {
      r.active_ = true;
      double* __restrict t = r.tangent_.data();
      const double* __restrict u = a.tangent_.data();
      for (int e = 0; e < L; ++e) t[e] = -u[e];
    }
    return r;
  }
  // Binary operations write their result once (no copy of an operand followed by an update).
  friend Dual operator+(const Dual& a, const Dual& b) {
    if (!a.active_) return add_to_inactive(a.value_, b, 1.0);
    if (!b.active_) return add_to_inactive(b.value_, a, 1.0);
    Dual r;
    r.value_ = a.value_ + b.value_;
    r.active_ = true;
    double* __restrict t = r.tangent_.data();
    const double* __restrict u = a.tangent_.data();
    const double* __restrict w = b.tangent_.data();
    for (int e = 0; e < L; ++e) t[e] = u[e] + w[e];
    return r;
  }
  friend Dual operator-(const Dual& a, const Dual& b) {
    if (!a.active_) return add_to_inactive(a.value_, b, -1.0);
    if (!b.active_) {
      Dual r(a);
      r.value_ -= b.value_;
      return r;
    }
    Dual r;
    r.value_ = a.value_ - b.value_;
    r.active_ = true;
    double* __restrict t = r.tangent_.data();
    const double* __restrict u = a.tangent_.data();
    const double* __restrict w = b.tangent_.data();
    for (int e = 0; e < L; ++e) t[e] = u[e] - w[e];
    return r;
  }
  friend Dual operator+(Dual a, double b) {
    a.value_ += b;
    return a;
  }
  friend Dual operator+(double a, Dual b) {
    b.value_ += a;
    return b;
  }
  friend Dual operator-(Dual a, double b) {
    a.value_ -= b;
    return a;
  }
  friend Dual operator-(double a, const Dual& b) {
    Dual r = -b;
    r.value_ += a;
    return r;
  }
  friend Dual operator*(const Dual& a, double b) {
    Dual r;
    r.value_ = a.value_ * b;
    if (a.active_) {
      r.active_ = true;
      double* __restrict t = r.tangent_.data();
      const double* __restrict u = a.tangent_.data();
      for (int e = 0; e < L; ++e) t[e] = u[e] * b;
    }
    return r;
  }
  friend Dual operator*(double a, const Dual& b) { return b * a; }
  friend Dual operator/(const Dual& a, double b) { return a * (1.0 / b); }

  friend Dual operator*(const Dual& a, const Dual& b) {
    Dual r;
    r.value_ = a.value_ * b.value_;
    if (a.active_ && b.active_) {
      r.active_ = true;
      kernel::times_value_sum<M, K>(C::data(b.value_), a.tangent_.data(), C::data(a.value_),
                                    b.tangent_.data(), r.tangent_.data());
    } else if (a.active_) {
      r.active_ = true;
      kernel::times_value<M, K>(C::data(b.value_), a.tangent_.data(), r.tangent_.data());
    } else if (b.active_) {
      r.active_ = true;
      kernel::times_value<M, K>(C::data(a.value_), b.tangent_.data(), r.tangent_.data());
    }
    return r;
  }
  friend Dual operator/(const Dual& a, const Dual& b) {
    Dual r;
    r.value_ = a.value_ / b.value_;
    if (!a.active_ && !b.active_) return r;
    r.active_ = true;
    // (a/b)' = (a' − r b') / b
    double* __restrict t = r.tangent_.data();
    if (b.active_) {
      const S minus_r = -r.value_;
      if (a.active_) {
        // t = a' − r b': the product rule kernel with v = 1.
        S one(1.0);
        kernel::times_value_sum<M, K>(C::data(one), a.tangent_.data(), C::data(minus_r),
                                      b.tangent_.data(), t);
      } else {
        kernel::times_value<M, K>(C::data(minus_r), b.tangent_.data(), t);
      }
    } else {
      const double* __restrict u = a.tangent_.data();
      for (int e = 0; e < L; ++e) t[e] = u[e];
    }
    kernel::divide_in_place<M, K>(t, C::data(b.value_));
    return r;
  }
  friend Dual operator/(double a, const Dual& b) { return Dual(a) / b; }

  // Fused forms of the model's building blocks (cross products, rotations, constant matrices):
  // r = a·b + c·d (+ e·f), r = a·b − c·d and r = Σ_j k_j x_j with constant k_j, written into r in
  // one pass over the tangents instead of through a temporary per product and per sum. The value is
  // computed with the same operations in the same order as the plain expression. r must not be
  // one of the operands.
  friend void assign_product_sum(Dual& r, const Dual& a, const Dual& b, const Dual& c,
                                 const Dual& d) {
    assert(&r != &a && &r != &b && &r != &c && &r != &d);
    r.value_ = a.value_ * b.value_ + c.value_ * d.value_;
    const Dual* x[4] = {&a, &b, &c, &d};
    const S* paired[4] = {&b.value_, &a.value_, &d.value_, &c.value_};
    fused_products<4, false>(r, x, paired);
  }
  friend void assign_product_sum(Dual& r, const Dual& a, const Dual& b, const Dual& c,
                                 const Dual& d, const Dual& e, const Dual& f) {
    assert(&r != &a && &r != &b && &r != &c && &r != &d && &r != &e && &r != &f);
    r.value_ = a.value_ * b.value_ + c.value_ * d.value_ + e.value_ * f.value_;
    const Dual* x[6] = {&a, &b, &c, &d, &e, &f};
    const S* paired[6] = {&b.value_, &a.value_, &d.value_, &c.value_, &f.value_, &e.value_};
    fused_products<6, false>(r, x, paired);
  }
  friend void assign_product_difference(Dual& r, const Dual& a, const Dual& b, const Dual& c,
                                        const Dual& d) {
    assert(&r != &a && &r != &b && &r != &c && &r != &d);
    r.value_ = a.value_ * b.value_ - c.value_ * d.value_;
    const S minus_c = -c.value_, minus_d = -d.value_;
    const Dual* x[4] = {&a, &b, &c, &d};
    const S* paired[4] = {&b.value_, &a.value_, &minus_d, &minus_c};
    fused_products<4, false>(r, x, paired);
  }
  friend void assign_linear_combination(Dual& r, double ka, const Dual& a, double kb,
                                        const Dual& b) {
    assert(&r != &a && &r != &b);
    r.value_ = ka * a.value_ + kb * b.value_;
    const double k[2] = {ka, kb};
    const Dual* x[2] = {&a, &b};
    fused_scaled_sum<2, false>(r, k, x);
  }
  friend void assign_linear_combination(Dual& r, double ka, const Dual& a, double kb, const Dual& b,
                                        double kc, const Dual& c) {
    assert(&r != &a && &r != &b && &r != &c);
    r.value_ = ka * a.value_ + kb * b.value_ + kc * c.value_;
    const double k[3] = {ka, kb, kc};
    const Dual* x[3] = {&a, &b, &c};
    fused_scaled_sum<3, false>(r, k, x);
  }

  // r += a·b + c·d, r += a·b − c·d, r += ka·a + kb·b: the same added in place (the value as
  // r + (…), the plain expression's order).
  friend void add_product_sum(Dual& r, const Dual& a, const Dual& b, const Dual& c, const Dual& d) {
    assert(&r != &a && &r != &b && &r != &c && &r != &d);
    r.value_ += a.value_ * b.value_ + c.value_ * d.value_;
    const Dual* x[4] = {&a, &b, &c, &d};
    const S* paired[4] = {&b.value_, &a.value_, &d.value_, &c.value_};
    fused_products<4, true>(r, x, paired);
  }
  friend void add_product_difference(Dual& r, const Dual& a, const Dual& b, const Dual& c,
                                     const Dual& d) {
    assert(&r != &a && &r != &b && &r != &c && &r != &d);
    r.value_ += a.value_ * b.value_ - c.value_ * d.value_;
    const S minus_c = -c.value_, minus_d = -d.value_;
    const Dual* x[4] = {&a, &b, &c, &d};
    const S* paired[4] = {&b.value_, &a.value_, &minus_d, &minus_c};
    fused_products<4, true>(r, x, paired);
  }
  friend void add_linear_combination(Dual& r, double ka, const Dual& a, double kb, const Dual& b) {
    assert(&r != &a && &r != &b);
    r.value_ += ka * a.value_ + kb * b.value_;
    const double k[2] = {ka, kb};
    const Dual* x[2] = {&a, &b};
    fused_scaled_sum<2, true>(r, k, x);
  }

  // Chain rule for an elementary function with value f and derivative df at the value.
  friend Dual chain(const Dual& a, const S& f, const S& df) {
    Dual r;
    r.value_ = f;
    if (a.active_) {
      r.active_ = true;
      kernel::times_value<M, K>(C::data(df), a.tangent_.data(), r.tangent_.data());
    }
    return r;
  }

 private:
  // c + sign · b for an inactive left operand with value c.
  static Dual add_to_inactive(const S& c, const Dual& b, double sign) {
    Dual r;
    r.value_ = sign > 0.0 ? c + b.value_ : c - b.value_;
    if (b.active_) {
      r.active_ = true;
      double* __restrict t = r.tangent_.data();
      const double* __restrict u = b.tangent_.data();
      if (sign > 0.0)
        for (int e = 0; e < L; ++e) t[e] = u[e];
      else
        for (int e = 0; e < L; ++e) t[e] = -u[e];
    }
    return r;
  }

  // Tangent of Σ_j x_j y_j from the pairs (x_j, value paired with x_j's tangent): the value of
  // the other factor of the product, negated for a subtracted product. With Add, added to r's.
  template <int J, bool Add>
  static void fused_products(Dual& r, const Dual* const* x, const S* const* paired) {
    const double* v[J];
    const double* t[J];
    int active = 0;
    for (int j = 0; j < J; ++j)
      if (x[j]->active_) {
        v[active] = C::data(*paired[j]);
        t[active++] = x[j]->tangent_.data();
      }
    if (active == 0) {
      if (!Add) r.active_ = false;
      return;
    }
    if (Add && r.active_)
      dispatch_products<J, true>(active, v, t, r.tangent_.data());
    else
      dispatch_products<J, false>(active, v, t, r.tangent_.data());
    r.active_ = true;
  }
  template <int J, bool Add>
  static void dispatch_products(int active, const double* const* v, const double* const* t,
                                double* out) {
    if (active == 1) kernel::times_values<M, K, 1, Add>(v, t, out);
    if (active == 2) kernel::times_values<M, K, 2, Add>(v, t, out);
    if (active == 3) kernel::times_values<M, K, 3, Add>(v, t, out);
    if (active == 4) kernel::times_values<M, K, 4, Add>(v, t, out);
    if constexpr (J > 4) {
      if (active == 5) kernel::times_values<M, K, 5, Add>(v, t, out);
      if (active == 6) kernel::times_values<M, K, 6, Add>(v, t, out);
    }
  }
  // Tangent of Σ_j k_j x_j over the active x_j; with Add, added to r's.
  template <int J, bool Add>
  static void fused_scaled_sum(Dual& r, const double* k, const Dual* const* x) {
    double factors[J];
    const double* t[J];
    int active = 0;
    for (int j = 0; j < J; ++j)
      if (x[j]->active_) {
        factors[active] = k[j];
        t[active++] = x[j]->tangent_.data();
      }
    if (active == 0) {
      if (!Add) r.active_ = false;
      return;
    }
    if (Add && r.active_)
      dispatch_scaled<J, true>(active, factors, t, r.tangent_.data());
    else
      dispatch_scaled<J, false>(active, factors, t, r.tangent_.data());
    r.active_ = true;
  }
  template <int J, bool Add>
  static void dispatch_scaled(int active, const double* factors, const double* const* t,
                              double* out) {
    if (active == 1) kernel::scaled_sum<L, 1, Add>(factors, t, out);
    if (active == 2) kernel::scaled_sum<L, 2, Add>(factors, t, out);
    if constexpr (J >= 3)
      if (active == 3) kernel::scaled_sum<L, 3, Add>(factors, t, out);
  }

  S value_;
  TangentStorage<M, K> tangent_;
  bool active_;
};
// The value at the expansion point, for the model's value decisions (found by ADL).
template <typename S, int K>
double value_of(const Dual<S, K>& x) {
  using mcpc::model::value_of;
  return value_of(x.value());
}

template <typename S, int K>
Dual<S, K> sin(const Dual<S, K>& a) {
  using std::cos;
  using std::sin;
  return chain(a, sin(a.value()), cos(a.value()));
}
template <typename S, int K>
Dual<S, K> cos(const Dual<S, K>& a) {
  using std::cos;
  using std::sin;
  return chain(a, cos(a.value()), -sin(a.value()));
}
template <typename S, int K>
Dual<S, K> sqrt(const Dual<S, K>& a) {
  using std::sqrt;
  const S r = sqrt(a.value());
  return chain(a, r, S(0.5) / r);
}

}  // namespace mcpc::planner::ad

namespace Eigen {
template <typename S, int K>
struct NumTraits<mcpc::planner::ad::Dual<S, K>> : NumTraits<double> {
  using Real = mcpc::planner::ad::Dual<S, K>;
  using NonInteger = Real;
  using Nested = Real;
  using Literal = Real;
  enum {
    IsComplex = 0,
    IsInteger = 0,
    IsSigned = 1,
    RequireInitialization = 1,
    ReadCost = (K + 1) * NumTraits<S>::ReadCost,
    AddCost = (K + 1) * NumTraits<S>::AddCost,
    MulCost = (2 * K + 1) * NumTraits<S>::MulCost
  };
};
}  // namespace Eigen
