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
#pragma once

#include <cmath>
#include <cstddef>
#include <cstring>
#include <new>
#include <type_traits>

#include <Eigen/Core>

#include "mcpc/model/spatial.hpp"

namespace mcpc::planner::ad {

// Storage of K tangents that is left uninitialised on construction and copied only by its owner:
// most duals in a pass are inactive, and zeroing or copying K polynomial tangents for them would
// dominate the cost. A Dual reads its tangents only while active, after writing all of them.
template <typename S, int K>
class TangentStorage {
  static_assert(std::is_trivially_copyable_v<S> && std::is_trivially_destructible_v<S>,
                "tangents are copied as bytes");

 public:
  TangentStorage() {}  // NOLINT: deliberately uninitialised (objects are created implicitly)
  S& operator[](std::size_t d) { return std::launder(reinterpret_cast<S*>(bytes_))[d]; }
  const S& operator[](std::size_t d) const {
    return std::launder(reinterpret_cast<const S*>(bytes_))[d];
  }
  // Called only when `other` is active, i.e. fully written; GCC cannot see that invariant.
#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wmaybe-uninitialized"
  void copy_from(const TangentStorage& other) {
    std::memcpy(bytes_, other.bytes_, sizeof(bytes_));
  }
#pragma GCC diagnostic pop

 private:
  alignas(S) std::byte bytes_[static_cast<std::size_t>(K) * sizeof(S)];
};

template <typename S, int K>
class Dual {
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
    x.tangent_[static_cast<std::size_t>(d)] = S(1.0);
    return x;
  }

  const S& value() const { return value_; }
  S& value() { return value_; }
  bool active() const { return active_; }
  // The tangent in direction d (zero when inactive).
  S tangent(int d) const { return active_ ? tangent_[static_cast<std::size_t>(d)] : S(0.0); }
  S& tangent_ref(int d) { return tangent_[static_cast<std::size_t>(d)]; }
  // The stored tangent; meaningful only when active().
  const S& tangent_ref(int d) const { return tangent_[static_cast<std::size_t>(d)]; }
  // Makes the tangents explicit zeros so they can be written.
  void activate() {
    if (!active_) {
      for (int d = 0; d < K; ++d) tangent_[idx(d)] = S(0.0);
      active_ = true;
    }
  }

  Dual& operator+=(const Dual& b) {
    value_ += b.value_;
    if (b.active_) {
      if (active_) {
        for (int d = 0; d < K; ++d) tangent_[idx(d)] += b.tangent_[idx(d)];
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
      if (active_) {
        for (int d = 0; d < K; ++d) tangent_[idx(d)] -= b.tangent_[idx(d)];
      } else {
        for (int d = 0; d < K; ++d) tangent_[idx(d)] = -b.tangent_[idx(d)];
        active_ = true;
      }
    }
    return *this;
  }
  Dual& operator*=(const Dual& b) { return *this = *this * b; }
  Dual& operator/=(const Dual& b) { return *this = *this / b; }
  Dual& operator*=(double b) {
    value_ *= b;
    if (active_)
      for (int d = 0; d < K; ++d) tangent_[idx(d)] *= b;
    return *this;
  }

  friend Dual operator+(const Dual& a) { return a; }
  friend Dual operator-(const Dual& a) {
    Dual r;
    r.value_ = -a.value_;
    if (a.active_) {
      r.active_ = true;
      for (int d = 0; d < K; ++d) r.tangent_[idx(d)] = -a.tangent_[idx(d)];
    }
    return r;
  }
  friend Dual operator+(Dual a, const Dual& b) { return a += b; }
  friend Dual operator-(Dual a, const Dual& b) { return a -= b; }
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
  friend Dual operator*(Dual a, double b) { return a *= b; }
  friend Dual operator*(double a, Dual b) { return b *= a; }
  friend Dual operator/(Dual a, double b) { return a *= (1.0 / b); }

  friend Dual operator*(const Dual& a, const Dual& b) {
    Dual r;
    r.value_ = a.value_ * b.value_;
    if (a.active_ && b.active_) {
      r.active_ = true;
      for (int d = 0; d < K; ++d)
        r.tangent_[idx(d)] = a.tangent_[idx(d)] * b.value_ + a.value_ * b.tangent_[idx(d)];
    } else if (a.active_) {
      r.active_ = true;
      for (int d = 0; d < K; ++d) r.tangent_[idx(d)] = a.tangent_[idx(d)] * b.value_;
    } else if (b.active_) {
      r.active_ = true;
      for (int d = 0; d < K; ++d) r.tangent_[idx(d)] = a.value_ * b.tangent_[idx(d)];
    }
    return r;
  }
  friend Dual operator/(const Dual& a, const Dual& b) {
    Dual r;
    r.value_ = a.value_ / b.value_;
    if (!a.active_ && !b.active_) return r;
    r.active_ = true;
    // (a/b)' = (a' − r b') / b
    for (int d = 0; d < K; ++d) {
      S numerator = a.active_ ? a.tangent_[idx(d)] : S(0.0);
      if (b.active_) numerator -= r.value_ * b.tangent_[idx(d)];
      r.tangent_[idx(d)] = numerator / b.value_;
    }
    return r;
  }
  friend Dual operator/(double a, const Dual& b) { return Dual(a) / b; }

  // Chain rule for an elementary function with value f and derivative df at the value.
  friend Dual chain(const Dual& a, const S& f, const S& df) {
    Dual r;
    r.value_ = f;
    if (a.active_) {
      r.active_ = true;
      for (int d = 0; d < K; ++d) r.tangent_[idx(d)] = df * a.tangent_[idx(d)];
    }
    return r;
  }

 private:
  static constexpr std::size_t idx(int d) { return static_cast<std::size_t>(d); }
  S value_;
  TangentStorage<S, K> tangent_;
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
