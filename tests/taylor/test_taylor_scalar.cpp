// Taylor<double, N>: arithmetic and functions against known series, identities, finite
// differences in the expansion variable, and use inside Eigen matrices. Orders 3..8.
#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <random>

#include <Eigen/Dense>

#include "mcpc/taylor/taylor.hpp"

namespace mcpc::taylor {
namespace {

constexpr double kEps = std::numeric_limits<double>::epsilon();

template <typename T>
class TaylorOrder : public ::testing::Test {};
using Orders = ::testing::Types<Taylor<double, 3>, Taylor<double, 4>, Taylor<double, 5>,
                                Taylor<double, 6>, Taylor<double, 7>, Taylor<double, 8>>;
TYPED_TEST_SUITE(TaylorOrder, Orders);

double factorial(int k) {
  return k <= 1 ? 1.0 : k * factorial(k - 1);
}

// A random series with coefficients uniform in [-spread, spread].
template <typename P>
P random_series(std::mt19937_64& rng, double spread = 1.0) {
  std::uniform_real_distribution<double> u(-spread, spread);
  P p;
  for (int k = 0; k <= P::order; ++k) p[k] = u(rng);
  return p;
}

// Coefficient-wise comparison with a relative tolerance on the largest coefficient.
template <typename P>
void expect_series_near(const P& actual, const P& expected, double tolerance, const char* what,
                        std::uint64_t seed) {
  double scale = 1.0;
  for (int k = 0; k <= P::order; ++k) scale = std::fmax(scale, std::fabs(expected[k]));
  for (int k = 0; k <= P::order; ++k)
    EXPECT_NEAR(actual[k], expected[k], tolerance * scale)
        << what << ": coefficient " << k << ", seed " << seed << "\n  actual   " << actual
        << "\n  expected " << expected;
}

TYPED_TEST(TaylorOrder, KnownSeriesOfTheIndependentVariable) {
  using P = TypeParam;
  constexpr int n = P::order;
  const P s = P::variable(0.0);
  const P sin_s = sin(s), cos_s = cos(s), exp_s = exp(s), inv = 1.0 / (1.0 - s);
  const P sqrt_1s = sqrt(1.0 + s), log_1s = log(1.0 + s), atan_s = atan(s);
  double binomial_half = 1.0;  // C(1/2, k)
  for (int k = 0; k <= n; ++k) {
    const double sin_k = k % 2 == 1 ? ((k / 2) % 2 ? -1.0 : 1.0) / factorial(k) : 0.0;
    const double cos_k = k % 2 == 0 ? ((k / 2) % 2 ? -1.0 : 1.0) / factorial(k) : 0.0;
    EXPECT_NEAR(sin_s[k], sin_k, 4 * kEps) << k;
    EXPECT_NEAR(cos_s[k], cos_k, 4 * kEps) << k;
    EXPECT_NEAR(exp_s[k], 1.0 / factorial(k), 4 * kEps) << k;
    EXPECT_NEAR(inv[k], 1.0, 4 * kEps) << k;
    EXPECT_NEAR(sqrt_1s[k], binomial_half, 16 * kEps) << k;
    EXPECT_NEAR(log_1s[k], k == 0 ? 0.0 : ((k % 2) ? 1.0 : -1.0) / k, 16 * kEps) << k;
    EXPECT_NEAR(atan_s[k], k % 2 == 1 ? ((k / 2) % 2 ? -1.0 : 1.0) / k : 0.0, 16 * kEps) << k;
    binomial_half *= (0.5 - k) / (k + 1);
  }
}

// Identities that hold coefficient by coefficient for truncated series, on random inputs. Each
// coefficient is a sum of O(N^2) products of O(1) numbers, so rounding is a few hundred ε at most.
TYPED_TEST(TaylorOrder, IdentitiesOnRandomSeries) {
  using P = TypeParam;
  constexpr double tol = 1e-12;
  for (std::uint64_t seed = 1; seed <= 200; ++seed) {
    std::mt19937_64 rng(seed);
    const P a = random_series<P>(rng), b = random_series<P>(rng), c = random_series<P>(rng);
    P b_nonzero = b;
    b_nonzero[0] = 1.5 + std::fabs(b[0]);
    P positive = a;
    positive[0] = 2.0 + std::fabs(a[0]);

    expect_series_near(a * (b + c), a * b + a * c, tol, "distributivity", seed);
    expect_series_near((a * b) * c, a * (b * c), tol, "associativity", seed);
    expect_series_near((a / b_nonzero) * b_nonzero, a, tol, "division", seed);
    expect_series_near(square(a), a * a, tol, "square", seed);
    expect_series_near(square(sin(a)) + square(cos(a)), P(1.0), tol, "sin^2+cos^2", seed);
    expect_series_near(sin(a + b), sin(a) * cos(b) + cos(a) * sin(b), tol, "sin addition", seed);
    expect_series_near(square(sqrt(positive)), positive, tol, "sqrt", seed);
    expect_series_near(exp(log(positive)), positive, tol, "exp(log)", seed);
    expect_series_near(exp(a + b), exp(a) * exp(b), tol, "exp addition", seed);
    expect_series_near(pow(positive, 1.5), positive * sqrt(positive), tol, "pow", seed);
    expect_series_near(tan(a), sin(a) / cos(a), tol, "tan", seed);

    // atan2 inverts a polar parameterisation whatever the quadrant: theta stays near its value.
    P theta = random_series<P>(rng, 0.5);
    theta[0] = std::uniform_real_distribution<double>(-3.0, 3.0)(rng);
    const P radius = positive;
    expect_series_near(atan2(radius * sin(theta), radius * cos(theta)), theta, tol, "atan2", seed);
    P unit = random_series<P>(rng, 0.3);
    expect_series_near(sin(asin(unit)), unit, tol, "asin", seed);
    expect_series_near(cos(acos(unit)), unit, tol, "acos", seed);
  }
}

// The series of a composite model-like function: value at s = 0 exact, first derivative and the
// convergence of the remainder match the true function (finite differences in s).
TYPED_TEST(TaylorOrder, MatchesTrueFunctionAndFiniteDifferences) {
  using P = TypeParam;
  constexpr int n = P::order;
  // f(x, y) = sin(x) y / sqrt(1 + x^2) + atan2(y, 2 + cos x), with x, y cubic in s.
  auto f = [](const auto& x, const auto& y) {
    using std::atan2;
    using std::cos;
    using std::sin;
    using std::sqrt;
    return sin(x) * y / sqrt(1.0 + x * x) + atan2(y, 2.0 + cos(x));
  };
  for (std::uint64_t seed = 1; seed <= 50; ++seed) {
    std::mt19937_64 rng(seed);
    std::uniform_real_distribution<double> u(-1.0, 1.0);
    const double x_c[4] = {u(rng), u(rng), u(rng), u(rng)};
    const double y_c[4] = {u(rng), u(rng), u(rng), u(rng)};
    auto cubic = [](const double* c, double s) {
      return c[0] + s * (c[1] + s * (c[2] + s * c[3]));
    };
    P x, y;
    for (int k = 0; k < 4; ++k) {
      x[k] = x_c[k];
      y[k] = y_c[k];
    }
    const P series = f(x, y);
    auto truth = [&](double s) { return f(cubic(x_c, s), cubic(y_c, s)); };
    EXPECT_NEAR(series[0], truth(0.0), 4 * kEps * (1.0 + std::fabs(truth(0.0)))) << seed;
    // Central difference of the true function: error h^2/6 |f'''| + ε|f|/h; h = ε^(1/3).
    const double h = std::cbrt(kEps);
    const double fd = (truth(h) - truth(-h)) / (2 * h);
    EXPECT_NEAR(series[1], fd, 1e-9) << seed;
    // Remainder O(s^(N+1)): halving s divides the error by about 2^(N+1).
    const double s1 = 0.02, s2 = 0.01;
    const double e1 = std::fabs(series(s1) - truth(s1)), e2 = std::fabs(series(s2) - truth(s2));
    if (e1 > 1e-13) {  // above rounding
      const double ratio = e1 / std::fmax(e2, 1e-300);
      EXPECT_GT(ratio, std::pow(2.0, n + 1) * 0.6)
          << "seed " << seed << " e1 " << e1 << " e2 " << e2;
      EXPECT_LT(ratio, std::pow(2.0, n + 1) * 1.6)
          << "seed " << seed << " e1 " << e1 << " e2 " << e2;
    }
  }
}

TYPED_TEST(TaylorOrder, DerivativeIntegralAndQueries) {
  using P = TypeParam;
  std::mt19937_64 rng(7);
  const P a = random_series<P>(rng);
  const P round_trip = integral(derivative(a), a[0]);
  for (int k = 0; k < P::order; ++k) EXPECT_NEAR(round_trip[k], a[k], 4 * kEps);
  P leading_zero;
  leading_zero[2] = -3.0;
  EXPECT_EQ(sign(leading_zero), -1);
  EXPECT_EQ(abs(leading_zero)[2], 3.0);
  EXPECT_EQ(sign(P()), 0);
  EXPECT_EQ(value(a), a[0]);
  EXPECT_TRUE(isfinite(a));
  P bad = a;
  bad[P::order] = std::numeric_limits<double>::quiet_NaN();
  EXPECT_TRUE(isnan(bad));
  EXPECT_FALSE(isfinite(bad));
}

TEST(TaylorEigen, FixedAndDynamicMatricesMixWithDoubles) {
  using P = Taylor<double, 5>;
  std::mt19937_64 rng(11);
  // A rotation about z by theta(s) = 0.3 + s: R(s) R(s)^T = I for every coefficient.
  const P theta = P::variable(0.3, 1.0);
  Eigen::Matrix<P, 3, 3> rot;
  rot << cos(theta), -sin(theta), 0.0, sin(theta), cos(theta), 0.0, 0.0, 0.0, 1.0;
  const Eigen::Matrix<P, 3, 3> identity = rot * rot.transpose();
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j)
      for (int k = 0; k <= 5; ++k)
        EXPECT_NEAR(identity(i, j)[k], (i == j && k == 0) ? 1.0 : 0.0, 1e-15);

  // Mixed products: Taylor matrix times double matrix, double scalar, cast, norm, cross, dot.
  const Eigen::Matrix3d constant = Eigen::Matrix3d::Random();
  const Eigen::Matrix<P, 3, 3> mixed = rot * constant.cast<P>();
  const Eigen::Matrix<P, 3, 1> v = mixed.col(0) * 2.0;
  const P norm = v.norm();
  EXPECT_NEAR(norm[0], 2.0 * constant.col(0).norm(), 1e-14);  // rotations keep norms
  for (int k = 1; k <= 5; ++k) EXPECT_NEAR(norm[k], 0.0, 1e-14);
  const Eigen::Matrix<P, 3, 1> w = v.cross(rot.col(2));
  EXPECT_NEAR(w.dot(v)[0], 0.0, 1e-14);

  Eigen::Matrix<P, Eigen::Dynamic, Eigen::Dynamic> dyn(4, 3);
  for (int i = 0; i < 4; ++i)
    for (int j = 0; j < 3; ++j) dyn(i, j) = P::variable(i - j, 0.5 * i);
  const Eigen::Matrix<P, Eigen::Dynamic, Eigen::Dynamic> gram = dyn.transpose() * dyn;
  EXPECT_EQ(gram.rows(), 3);
  // Gram diagonal (0,0): sum_i (i + 0.5 i s)^2 = 14 (1 + s/2)^2.
  EXPECT_NEAR(gram(0, 0)[0], 14.0, 1e-14);
  EXPECT_NEAR(gram(0, 0)[1], 14.0, 1e-14);
  EXPECT_NEAR(gram(0, 0)[2], 3.5, 1e-14);
  const Eigen::Matrix<P, 3, 1> zero = Eigen::Matrix<P, 3, 1>::Zero();
  EXPECT_EQ(zero(1), P(0.0));
  (void)rng;
}

TEST(TaylorEigen, GenericCodeFindsFunctionsByAdl) {
  using P = Taylor<double, 4>;
  auto generic = [](const auto& x) {
    using std::cos;
    using std::sin;
    using std::sqrt;
    return sin(x) * cos(x) + sqrt(x * x + 1.0);
  };
  const double x0 = 0.7;
  const P series = generic(P::variable(x0));
  EXPECT_DOUBLE_EQ(series[0], generic(x0));
  const double h = std::cbrt(kEps);
  EXPECT_NEAR(series[1], (generic(x0 + h) - generic(x0 - h)) / (2 * h), 1e-9);
}

}  // namespace
}  // namespace mcpc::taylor
