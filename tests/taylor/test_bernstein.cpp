// Monomial -> Bernstein control points: B B^-1 = I, endpoint interpolation, the enclosure holds on
// 10^4 samples per random polynomial, and the equality residuals with kappa masks.
#include <gtest/gtest.h>

#include <random>

#include "mcpc/taylor/bernstein.hpp"

namespace mcpc::taylor {
namespace {

template <typename T>
class BernsteinOrder : public ::testing::Test {};
using Orders = ::testing::Types<Taylor<double, 3>, Taylor<double, 4>, Taylor<double, 5>,
                                Taylor<double, 6>, Taylor<double, 7>, Taylor<double, 8>>;
TYPED_TEST_SUITE(BernsteinOrder, Orders);

TYPED_TEST(BernsteinOrder, ClosedFormInverseInvertsTheBasisMatrix) {
  constexpr int n = TypeParam::order;
  const BasisMatrix<n> product = bernstein_basis_matrix<n>() * monomial_to_bernstein<n>();
  // Entries are binomials up to C(8,4) = 70 summed over <= 9 terms: rounding below 1e-13.
  EXPECT_TRUE(product.isApprox(BasisMatrix<n>::Identity(), 1e-13)) << product;
  // The basis is a partition of unity: the rows of B sum to the monomial 1.
  const Eigen::Matrix<double, 1, n + 1> column_sums = bernstein_basis_matrix<n>().colwise().sum();
  EXPECT_NEAR(column_sums(0), 1.0, 1e-15);
  for (int i = 1; i <= n; ++i) EXPECT_NEAR(column_sums(i), 0.0, 1e-12);
}

TYPED_TEST(BernsteinOrder, BasisPolynomialHasUnitControlPoint) {
  using P = TypeParam;
  constexpr int n = P::order;
  const BasisMatrix<n> basis = bernstein_basis_matrix<n>();
  for (int k = 0; k <= n; ++k) {
    P b;
    for (int i = 0; i <= n; ++i) b[i] = basis(k, i);
    const CoefficientVector<n> rho = bernstein_control_points<n>(b);
    for (int j = 0; j <= n; ++j) EXPECT_NEAR(rho(j), j == k ? 1.0 : 0.0, 1e-12) << k << " " << j;
  }
}

TYPED_TEST(BernsteinOrder, ControlPointsEncloseTheRandomPolynomial) {
  using P = TypeParam;
  constexpr int n = P::order;
  constexpr int kSamples = 10000;
  for (std::uint64_t seed = 1; seed <= 100; ++seed) {
    std::mt19937_64 rng(seed);
    std::uniform_real_distribution<double> u(-10.0, 10.0);
    P p;
    for (int k = 0; k <= n; ++k) p[k] = u(rng);
    const CoefficientVector<n> rho = bernstein_control_points<n>(p);
    // Interpolation at the ends: rho_0 = p(0), rho_n = p(1).
    EXPECT_DOUBLE_EQ(rho(0), p[0]) << "seed " << seed;
    EXPECT_NEAR(rho(n), p(1.0), 1e-12 * (1 + rho.cwiseAbs().maxCoeff())) << "seed " << seed;
    const Range range = bernstein_range(p);
    // Rounding of rho and of Horner's p(s): each a few ε times the coefficient magnitudes.
    const double slack = 1e-13 * n * 10.0;
    for (int i = 0; i < kSamples; ++i) {
      const double s = static_cast<double>(i) / (kSamples - 1);
      const double v = p(s);
      ASSERT_GE(v, range.lower - slack) << "seed " << seed << " s " << s << " p " << p;
      ASSERT_LE(v, range.upper + slack) << "seed " << seed << " s " << s << " p " << p;
    }
  }
}

TYPED_TEST(BernsteinOrder, ShiftMovesTheExpansionPointExactly) {
  using P = TypeParam;
  std::mt19937_64 rng(9);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  P p;
  for (int k = 0; k <= P::order; ++k) p[k] = u(rng);
  const P q = shifted(p, 0.5);      // q(x) = p(x + 1/2)
  const P back = shifted(q, -0.5);  // p again
  for (int i = 0; i <= 20; ++i) {
    const double x = -1.0 + 0.1 * i;
    EXPECT_NEAR(q(x), p(x + 0.5), 1e-13);
  }
  for (int k = 0; k <= P::order; ++k) EXPECT_NEAR(back[k], p[k], 1e-13);
}

TEST(Equality, KappaMaskChoosesTheResiduals) {
  Taylor<double, 5> h;
  for (int k = 0; k <= 5; ++k) h[k] = 10.0 + k;
  double out[3] = {};
  ASSERT_EQ(equality_residual_count(true, 2), 3);
  ASSERT_EQ(equality_residuals(h, 4.0, true, 2, out), 3);
  EXPECT_EQ(out[0], 6.0);
  EXPECT_EQ(out[1], 11.0);
  EXPECT_EQ(out[2], 12.0);
  EXPECT_EQ(equality_residual_coefficient(true, 0), 0);
  ASSERT_EQ(equality_residual_count(false, 2), 2);
  ASSERT_EQ(equality_residuals(h, 4.0, false, 2, out), 2);
  EXPECT_EQ(out[0], 11.0);
  EXPECT_EQ(out[1], 12.0);
  EXPECT_EQ(equality_residual_coefficient(false, 0), 1);
}

}  // namespace
}  // namespace mcpc::taylor
