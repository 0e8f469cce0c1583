// Exact integrals of squared polynomials (against an independent quadrature, and their gradient
// against finite differences) and the golden-section search with its a-posteriori check.
#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <random>

#include "mcpc/taylor/golden_section.hpp"
#include "mcpc/taylor/integrals.hpp"

namespace mcpc::taylor {
namespace {

// Composite Simpson with m panels: error (1/180) m^-4 max|f''''|.
template <typename F>
double simpson(F&& f, int panels) {
  const double step = 1.0 / panels;
  double sum = f(0.0) + f(1.0);
  for (int i = 1; i < panels; ++i) sum += (i % 2 ? 4.0 : 2.0) * f(i * step);
  return sum * step / 3.0;
}

TEST(Integrals, SquaredPolynomialMatchesQuadratureAndGradientMatchesFiniteDifferences) {
  using P = Taylor<double, 5>;
  for (std::uint64_t seed = 1; seed <= 100; ++seed) {
    std::mt19937_64 rng(seed);
    std::uniform_real_distribution<double> u(-1.0, 1.0);
    P p;
    for (int k = 0; k <= 5; ++k) p[k] = u(rng);
    const double exact = integral_of_square(p);
    // p^2 has degree 10 and |(p^2)''''| <= sum over coefficients ~ 10^4 here: 2000 panels give
    // an error below 1e-13 * 10^4 / 180 ~ 1e-11.
    const double quadrature = simpson([&](double s) { return p(s) * p(s); }, 2000);
    EXPECT_NEAR(exact, quadrature, 1e-10) << "seed " << seed;

    const Eigen::Matrix<double, 6, 1> gradient = integral_of_square_gradient(p);
    // The integral is quadratic: central differences are exact up to rounding ε|I|/h.
    const double h = 1e-6;
    for (int k = 0; k <= 5; ++k) {
      P plus = p, minus = p;
      plus[k] += h;
      minus[k] -= h;
      const double fd = (integral_of_square(plus) - integral_of_square(minus)) / (2 * h);
      EXPECT_NEAR(gradient(k), fd, 1e-8) << "seed " << seed << " k " << k;
    }
    const SquaredIntegral over = interval_integral_of_square(p, 0.25);
    EXPECT_DOUBLE_EQ(over.value, 0.25 * exact);
    EXPECT_DOUBLE_EQ(over.d_duration, exact);
  }
}

TEST(GoldenSection, FindsUnimodalMinimumToTolerance) {
  int calls = 0;
  auto f = [&](double t) {
    ++calls;
    return (t - 0.3141) * (t - 0.3141) + 2.0;
  };
  const GoldenSectionResult r = golden_section_minimum(f, 0.0, 1.0);
  EXPECT_NEAR(r.t, 0.3141, 1e-6);
  EXPECT_NEAR(r.value, 2.0, 1e-12);
  EXPECT_TRUE(r.verified);
  EXPECT_EQ(r.restarts, 0);
  EXPECT_EQ(r.evaluations, calls);
}

TEST(GoldenSection, MinimumOnTheBoundary) {
  const GoldenSectionResult r = golden_section_minimum([](double t) { return 3.0 - t; }, 0.0, 2.0);
  EXPECT_DOUBLE_EQ(r.t, 2.0);
  EXPECT_DOUBLE_EQ(r.value, 1.0);
  EXPECT_TRUE(r.verified);
}

TEST(GoldenSection, PosterioriCheckCatchesASecondWell) {
  // Two wells: a wide shallow one near 0.45 that golden section falls into, and a deeper one at
  // 0.9 that the check grid (spacing 1/16) sees.
  auto f = [](double t) {
    return -std::exp(-std::pow((t - 0.45) / 0.2, 2)) -
           1.5 * std::exp(-std::pow((t - 0.9) / 0.05, 2));
  };
  GoldenSectionOptions options;
  const GoldenSectionResult r = golden_section_minimum(f, 0.0, 1.0, options);
  EXPECT_GE(r.restarts, 1);
  EXPECT_TRUE(r.verified);
  EXPECT_NEAR(r.t, 0.9, 1e-3);
  EXPECT_LT(r.value, -1.5);
}

TEST(GoldenSection, WithoutRestartsTheResultIsStillNoWorseThanTheCheckSamples) {
  // Many wells, deepest near the right end: golden section lands in one of them, the check grid
  // finds a lower sample, and with no restart allowed the result is that sample, unverified.
  GoldenSectionOptions options;
  options.max_restarts = 0;
  auto f = [](double t) { return -t * t * std::sin(40.0 * t); };
  const GoldenSectionResult r = golden_section_minimum(f, 0.0, 1.0, options);
  EXPECT_EQ(r.restarts, 0);
  const double step = 1.0 / (options.check_samples - 1);
  for (int i = 0; i < options.check_samples; ++i)
    EXPECT_LE(r.value, f(i * step) + (r.verified ? options.value_tolerance : 0.0)) << i;
}

}  // namespace
}  // namespace mcpc::taylor
