// The minimum distance of a pair of primitives over one time interval (paper, section 5.3), with
// the poses given as the interval's polynomials in normalised time s ∈ [0, 1] (no forward
// kinematics per sample): the collision family's interval source.
//
// The distance has no polynomial form, so its minimum is searched: f(s) = signed_distance at the
// poses X(s) is sampled at s_i = i / M (i = 0..M), every sampled local minimum (f_i no higher than
// its neighbours) seeds its own golden-section search on [s_{i−1}, s_{i+1}], and the lowest result
// wins. Seeding every well found by the samples is what keeps a second local minimum from being
// missed when the first well the search would enter is not the deepest.
//
// Between the samples nothing is proven by the search itself. If every point of both shapes moves
// at most V (m per unit of s) relative to the other, f is V-Lipschitz in s (the distance between
// two moving sets changes no faster than their points move), so min_s f ≥ min_i f(s_i) − V/(2M).
// `lower_bound` is that certificate, with V bounded from the polynomial coefficients:
//   |d/ds p(s)| ≤ Σ_k k |p_k|, |d/ds R(s) x| ≤ Σ_k k ‖R_k‖_F |x|, |x| ≤ the shape's radius about
// its origin (a plane's points that matter move with its frame; planes are static obstacles here).
// Constraining lower_bound ≥ d_safe instead of the minimum closes the gap (docs/collisions.md).
//
// The gradient at the minimiser holds the closest features fixed: evaluate the pair at the found
// s* with polynomial coefficients on a derivative scalar (distance_at with S = Dual); by the
// envelope theorem this is the derivative of the minimum itself wherever s* is a unique interior
// minimiser or sits at an end of the interval, and the features do not change.
#pragma once

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>

#include "mcpc/collision/distance.hpp"
#include "mcpc/taylor/golden_section.hpp"

namespace mcpc::planner {

using collision::Matrix3;
using collision::Placement;
using collision::Proximity;
using collision::Shape;
using collision::ShapeKind;
using collision::Vector3;

// A placement over the interval: R(s) = Σ_k R_k s^k, p(s) = Σ_k p_k s^k (k = 0..N).
template <typename S, int N>
struct PosePolynomial {
  std::array<Matrix3<S>, N + 1> R;
  std::array<Vector3<S>, N + 1> p;

  PosePolynomial() {
    for (int k = 0; k <= N; ++k) {
      R[static_cast<std::size_t>(k)] = Matrix3<S>::Zero();
      p[static_cast<std::size_t>(k)] = Vector3<S>::Zero();
    }
  }
  // Horner's rule, entry by entry.
  Placement<S> at(double s) const {
    Placement<S> out;
    out.R = R[N];
    out.p = p[N];
    for (int k = N - 1; k >= 0; --k) {
      for (int i = 0; i < 3; ++i) {
        out.p(i) = out.p(i) * s + p[static_cast<std::size_t>(k)](i);
        for (int j = 0; j < 3; ++j)
          out.R(i, j) = out.R(i, j) * s + R[static_cast<std::size_t>(k)](i, j);
      }
    }
    return out;
  }
};

// The farthest point of a shape from its origin (a plane: 0, it is treated as static).
inline double shape_radius(const Shape& s) {
  switch (s.kind) {
    case ShapeKind::sphere:
      return s.radius;
    case ShapeKind::capsule:
      return s.half_length + s.radius;
    case ShapeKind::box:
      return s.half_extents.norm();
    case ShapeKind::plane:
      return 0.0;
  }
  return 0.0;
}

// V: a bound on the speed (m per unit s) of any point of the shape over s ∈ [0, 1].
template <int N>
double speed_bound(const Shape& shape, const PosePolynomial<double, N>& X) {
  double v = 0.0;
  const double radius = shape_radius(shape);
  for (int k = 1; k <= N; ++k) {
    v += k * (X.p[static_cast<std::size_t>(k)].norm() +
              X.R[static_cast<std::size_t>(k)].norm() * radius);
  }
  return v;
}

struct IntervalMinimumOptions {
  int samples = 8;            // M: the grid s_i = i / M seeding the searches
  double s_tolerance = 1e-7;  // golden-section bracket length
  int max_evaluations = 100;  // per search
  // Wells that cannot reach below this are not searched: a well seeded at sample i lies within
  // [s_{i−1}, s_{i+1}], where the distance is at least f_i − V/M (V-Lipschitz, f_{i±1} ≥ f_i), so
  // a well with f_i − V/M ≥ stop_above is skipped (the collision source passes the least distance
  // it has so far: what it keeps, the least over members, is the same either way). When no well
  // is searched, the result is the lowest sample.
  double stop_above = std::numeric_limits<double>::infinity();
  // Search every bracket [s_{i−1}, s_{i+1}] (clamped to [0, 1]), not only those around a sampled
  // local minimum: the brackets cover [0, 1], so wherever each holds one well the global minimum is
  // found whatever the samples, and the result is continuous in the poses (a well appearing between
  // samples no longer makes it jump). A bracket whose lowest sample f_lo has f_lo − V/(2M) ≥ the
  // least distance found so far (or stop_above) is skipped: nothing in it is lower.
  bool every_bracket = false;
};

struct IntervalMinimum {
  double s = 0.0;                // the minimiser found
  double distance = 0.0;         // f(s)
  double sampled_minimum = 0.0;  // min_i f(s_i)
  double lower_bound = 0.0;      // min_i f(s_i) − V / (2M): ≤ f everywhere on [0, 1]
  int searches = 0;              // wells searched
  int skipped = 0;               // wells not searched (stop_above)
  int evaluations = 0;           // calls of signed_distance
};

template <typename S, int N>
Proximity<S> distance_at(const Shape& a, const PosePolynomial<S, N>& A, const Shape& b,
                         const PosePolynomial<S, N>& B, double s) {
  return collision::signed_distance(a, A.at(s), b, B.at(s));
}

template <int N>
IntervalMinimum interval_minimum(const Shape& a, const PosePolynomial<double, N>& A, const Shape& b,
                                 const PosePolynomial<double, N>& B,
                                 const IntervalMinimumOptions& options = {}) {
  IntervalMinimum out;
  const int M = std::max(1, options.samples);
  const auto f = [&](double s) {
    ++out.evaluations;
    return distance_at(a, A, b, B, s).distance;
  };
  constexpr int kMaxSamples = 64;
  std::array<double, kMaxSamples + 1> values{};
  const int m = std::min(M, kMaxSamples);
  for (int i = 0; i <= m; ++i) values[static_cast<std::size_t>(i)] = f(static_cast<double>(i) / m);
  out.sampled_minimum = *std::min_element(values.begin(), values.begin() + m + 1);
  out.s = 0.0;
  out.distance = std::numeric_limits<double>::infinity();
  taylor::GoldenSectionOptions golden;
  golden.t_tolerance = options.s_tolerance;
  golden.max_evaluations = options.max_evaluations;
  golden.check_samples = 3;  // the bracket's ends and middle
  golden.max_restarts = 0;
  const double v = speed_bound(a, A) + speed_bound(b, B);
  out.lower_bound = out.sampled_minimum - v / (2.0 * m);
  for (int i = 0; i <= m; ++i) {
    const double fi = values[static_cast<std::size_t>(i)];
    const bool left_ok = i == 0 || fi <= values[static_cast<std::size_t>(i - 1)];
    const bool right_ok = i == m || fi <= values[static_cast<std::size_t>(i + 1)];
    if (options.every_bracket) {
      // The brackets of the seeded search's (the ends' half brackets included), so that its
      // result is never lower than this one's.
      const double lowest = std::min({values[static_cast<std::size_t>(std::max(0, i - 1))], fi,
                                      values[static_cast<std::size_t>(std::min(m, i + 1))]});
      if (lowest - v / (2.0 * m) >= std::min(options.stop_above, out.distance)) {
        ++out.skipped;
        continue;
      }
    } else if (!left_ok || !right_ok) {
      continue;
    } else if (fi - v / m >= options.stop_above) {
      ++out.skipped;
      if (fi < out.distance) {
        out.distance = fi;
        out.s = static_cast<double>(i) / m;
      }
      continue;
    }
    const double lo = static_cast<double>(std::max(0, i - 1)) / m;
    const double hi = static_cast<double>(std::min(m, i + 1)) / m;
    int evaluations = 0;
    const auto counted = [&](double s) {
      ++evaluations;
      return distance_at(a, A, b, B, s).distance;
    };
    const taylor::GoldenSectionResult r = taylor::golden_section_minimum(counted, lo, hi, golden);
    out.evaluations += evaluations;
    ++out.searches;
    if (r.value < out.distance) {
      out.distance = r.value;
      out.s = r.t;
    }
  }
  // Every bracket: the lowest sample when no search went lower (or none was needed).
  if (options.every_bracket && !(out.distance <= out.sampled_minimum)) {
    out.distance = out.sampled_minimum;
    out.s = static_cast<double>(std::min_element(values.begin(), values.begin() + m + 1) -
                                values.begin()) /
            m;
  }
  return out;
}

}  // namespace mcpc::planner
