// Exact integrals of squared polynomials, for the cost a∫ΣΓ² + b∫Σ(jerk)² (paper eq. 6.1).
//
// For p(s) = sum_i a_i s^i on normalised time s in [0, 1] and an interval of duration h seconds,
//     ∫_{t0}^{t0+h} p(s(t))^2 dt = h ∫_0^1 p(s)^2 ds = h a^T H a,   H_ij = 1 / (i + j + 1)
// (H is the Hilbert matrix). Derivatives: d/da = 2 h H a, d/dh = a^T H a.
#pragma once

#include <Eigen/Core>

#include "mcpc/taylor/taylor.hpp"

namespace mcpc::taylor {

// H of order N, built once.
template <int N>
const Eigen::Matrix<double, N + 1, N + 1>& hilbert_matrix() {
  static const Eigen::Matrix<double, N + 1, N + 1> h = [] {
    Eigen::Matrix<double, N + 1, N + 1> m;
    for (int i = 0; i <= N; ++i)
      for (int j = 0; j <= N; ++j) m(i, j) = 1.0 / static_cast<double>(i + j + 1);
    return m;
  }();
  return h;
}

// ∫_0^1 p(s)^2 ds, exactly (up to rounding): sum_k (p^2)_k / (k + 1) over the untruncated square.
template <int N>
double integral_of_square(const Taylor<double, N>& p) {
  double total = 0.0;
  for (int i = 0; i <= N; ++i) {
    double row = 0.0;
    for (int j = 0; j <= N; ++j) row += p[j] / static_cast<double>(i + j + 1);
    total += p[i] * row;
  }
  return total;
}

// Gradient of ∫_0^1 p(s)^2 ds with respect to the coefficients of p: 2 H a.
template <int N>
Eigen::Matrix<double, N + 1, 1> integral_of_square_gradient(const Taylor<double, N>& p) {
  const Eigen::Map<const Eigen::Matrix<double, N + 1, 1>> a(p.coefficients().data());
  return 2.0 * hilbert_matrix<N>() * a;
}

// ∫ over an interval of `duration_s` seconds, and its derivatives.
struct SquaredIntegral {
  double value = 0.0;       // h a^T H a
  double d_duration = 0.0;  // a^T H a
};

template <int N>
SquaredIntegral interval_integral_of_square(const Taylor<double, N>& p, double duration_s) {
  const double normalised = integral_of_square(p);
  return {duration_s * normalised, normalised};
}

}  // namespace mcpc::taylor
