// Polynomial bounds on normalised time: monomial -> Bernstein control points, equality
// coefficients with kappa masks (paper section 5.2, eqs. 5.3-5.5, appendix B).
//
// On normalised time s in [0, 1] an order-n polynomial p(s) = sum_i a_i s^i has the Bernstein form
// p(s) = sum_k rho_k b_{k,n}(s), b_{k,n}(s) = C(n,k) s^k (1-s)^(n-k). The b_{k,n} are the order-n
// B-spline basis on the clamped knot vector [0^(n+1), 1^(n+1)], non-negative and summing to one, so
// p(s) lies in the convex hull of the rho_k: min rho <= p(s) <= max rho for every s in [0, 1].
//
// With B the (n+1)x(n+1) matrix whose row k holds the monomial coefficients of b_{k,n}, a = rho B,
// so rho = a B^-1 (eq. 5.4). B^-1 has the closed form (B^-1)_{ik} = C(k,i) / C(n,i) for i <= k and
// 0 above; it does not depend on the interval because time is normalised, and it is computed once
// per order. rho is linear in a, so d rho / d a = (B^-1)^T: derivatives of bounds with respect to
// parameters are those of the coefficients mapped by the same matrix.
#pragma once

#include <algorithm>
#include <cstdint>

#include <Eigen/Core>

#include "mcpc/taylor/taylor.hpp"

namespace mcpc::taylor {

template <int N>
using CoefficientVector = Eigen::Matrix<double, N + 1, 1>;
template <int N>
using BasisMatrix = Eigen::Matrix<double, N + 1, N + 1>;

namespace detail {
inline double binomial(int n, int k) {
  if (k < 0 || k > n) return 0.0;
  double result = 1.0;
  for (int i = 1; i <= k; ++i) result = result * static_cast<double>(n - k + i) / i;
  return result;
}
}  // namespace detail

// B of eq. (5.4) for order N: row k = monomial coefficients of b_{k,N}(s), i.e.
// B_{k,i} = C(N,k) C(N-k, i-k) (-1)^(i-k) for i >= k.
template <int N>
BasisMatrix<N> bernstein_basis_matrix() {
  BasisMatrix<N> basis = BasisMatrix<N>::Zero();
  for (int k = 0; k <= N; ++k)
    for (int i = k; i <= N; ++i)
      basis(k, i) =
          detail::binomial(N, k) * detail::binomial(N - k, i - k) * ((i - k) % 2 ? -1 : 1);
  return basis;
}

// B^-1 for order N, built once per order (thread-safe static initialisation).
template <int N>
const BasisMatrix<N>& monomial_to_bernstein() {
  static const BasisMatrix<N> inverse = [] {
    BasisMatrix<N> m = BasisMatrix<N>::Zero();
    for (int i = 0; i <= N; ++i)
      for (int k = i; k <= N; ++k) m(i, k) = detail::binomial(k, i) / detail::binomial(N, i);
    return m;
  }();
  return inverse;
}

// rho = a B^-1 for a coefficient row a (stored as a column vector here).
template <int N>
CoefficientVector<N> bernstein_control_points(const CoefficientVector<N>& a) {
  return monomial_to_bernstein<N>().transpose() * a;
}

template <int N>
CoefficientVector<N> bernstein_control_points(const Taylor<double, N>& p) {
  return bernstein_control_points<N>(
      Eigen::Map<const CoefficientVector<N>>(p.coefficients().data()));
}

// Enclosure [lower, upper] of p(s) over s in [0, 1] from its control points (eq. 5.3).
struct Range {
  double lower = 0.0;
  double upper = 0.0;
  bool contains(double v) const { return lower <= v && v <= upper; }
};

template <int N>
Range bernstein_range(const Taylor<double, N>& p) {
  const CoefficientVector<N> rho = bernstein_control_points<N>(p);
  return {rho.minCoeff(), rho.maxCoeff()};
}

// --- change of expansion point -------------------------------------------------------------------
//
// A series expanded at s = c (variable σ = s − c, e.g. the interval midpoint, whose remainder over
// [0, 1] is about 2^(N+1) times smaller than the start's) is brought back to monomials in s before
// the Bernstein conversion. shift_matrix<N>(d) maps the coefficients of p(x) to those of p(x + d):
// (S a)_m = Σ_{k≥m} C(k, m) d^(k−m) a_k. Exact: no truncation is involved.
template <int N>
BasisMatrix<N> shift_matrix(double d) {
  BasisMatrix<N> S = BasisMatrix<N>::Zero();
  for (int m = 0; m <= N; ++m) {
    double power = 1.0;
    for (int k = m; k <= N; ++k) {
      S(m, k) = detail::binomial(k, m) * power;
      power *= d;
    }
  }
  return S;
}

template <int N>
Taylor<double, N> shifted(const Taylor<double, N>& p, double d) {
  const CoefficientVector<N> a =
      shift_matrix<N>(d) * Eigen::Map<const CoefficientVector<N>>(p.coefficients().data());
  Taylor<double, N> r;
  for (int k = 0; k <= N; ++k) r[k] = a(k);
  return r;
}

// --- equalities (eq. 5.5, and the kappa masks of eq. 3.2) ----------------------------------------
//
// A continuous equality h(s) = target on an interval is imposed through its first N_e + 1 Taylor
// coefficients: a_0 = target and a_1..a_Ne = 0. A component with kappa = 0 (a partially defined
// contact: e.g. a hand anywhere on a table plane) keeps a free but constant value, so only
// a_1..a_Ne are constrained. Time is normalised, so a_k = (h^k / k!) d^k h / dt^k: zero either way.

// Number of residuals one component contributes.
inline int equality_residual_count(bool kappa, int equality_order) {
  return kappa ? equality_order + 1 : equality_order;
}

// Writes the residuals of one component into `out` (size equality_residual_count) and returns the
// number written. Requires equality_order <= N.
template <int N, typename Out>
int equality_residuals(const Taylor<double, N>& h, double target, bool kappa, int equality_order,
                       Out&& out) {
  int row = 0;
  if (kappa) out[row++] = h[0] - target;
  for (int k = 1; k <= equality_order; ++k) out[row++] = h[k];
  return row;
}

// Which Taylor coefficient each residual of one component is (its derivative with respect to
// that coefficient is 1, all others 0): the sparsity of the equality block, known from the mask.
inline int equality_residual_coefficient(bool kappa, int residual) {
  return kappa ? residual : residual + 1;
}

}  // namespace mcpc::taylor
