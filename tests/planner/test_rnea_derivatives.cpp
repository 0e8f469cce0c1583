// model::rnea_derivatives (closed-form ∂τ/∂(q, q̇, q̈) and the base wrench's, Carpentier & Mansard)
// on HRP-2 with the planner's roll-pitch-yaw base, against forward-mode duals through model::rnea
// (the reference the interval Jacobian used before): on doubles and on Taylor polynomials.
#include <gtest/gtest.h>

#include <cmath>

#include "mcpc/model/algorithms.hpp"
#include "mcpc/model/rnea_derivatives.hpp"
#include "mcpc/planner/interval_jacobian.hpp"
#include "mcpc/taylor/dual.hpp"
#include "planner_test_support.hpp"

namespace mcpc::planner {
namespace {

constexpr int kDirections = 36;

// Largest |coefficient| of a scalar (double or Taylor).
double magnitude(double x) {
  return std::abs(x);
}
template <int N>
double magnitude(const taylor::Taylor<double, N>& x) {
  double r = 0.0;
  for (int m = 0; m <= N; ++m) r = std::max(r, std::abs(x[m]));
  return r;
}

// Coordinates, rates and accelerations of a random interval at its midpoint (S = double) or as
// order-5 series (S = Taylor).
template <typename S>
void check(std::uint64_t seed) {
  const test::Hrp2Fixture& hrp2 = test::hrp2();
  const model::Model& m = hrp2.robot.model;
  const test::RandomInterval interval = test::random_interval(hrp2, seed, 0.9);
  const int nc = static_cast<int>(hrp2.half_sitting.size());
  const int n = m.joint_count();
  model::VectorX<S> x(nc), dx(nc), ddx(nc);
  if constexpr (std::is_same_v<S, double>) {
    Eigen::VectorXd xd(nc), dxd(nc), ddxd(nc);
    interval.sample(0.4, xd, dxd, ddxd);
    x = xd;
    dx = dxd;
    ddx = ddxd;
  } else {
    auto [xt, dxt, ddxt] = interval.template taylor<5>();
    x = xt;
    dx = dxt;
    ddx = ddxt;
  }
  // Analytic.
  model::DataTpl<S> data(m);
  const model::BaseStateTpl<S> base = base_state_from_coordinates<S>(x, dx, ddx);
  model::rnea(m, data, base, x.tail(n), dx.tail(n), ddx.tail(n));
  model::RneaDerivativesTpl<S> d(m);
  const model::BaseJointsTpl<S> joints = base_joints_from_coordinates<S>(x, dx, ddx);
  model::rnea_derivatives(m, data, joints, base.p, dx.tail(n), ddx.tail(n), d);
  double scale = 0.0;
  for (int j = 0; j < n; ++j) scale = std::max(scale, magnitude(data.tau(j)));
  for (int k = 0; k < 3; ++k)
    scale = std::max(
        {scale, magnitude(data.base_force_world(k)), magnitude(data.base_moment_world(k))});
  for (int j = 0; j < n; ++j) EXPECT_LT(magnitude(S(d.tau(j) - data.tau(j))), 1e-10 * scale);
  for (int k = 0; k < 3; ++k) {
    EXPECT_LT(magnitude(S(d.base_force(k) - data.base_force_world(k))), 1e-10 * scale);
    EXPECT_LT(magnitude(S(d.base_moment(k) - data.base_moment_world(k))), 1e-10 * scale);
  }
  // Forward-mode reference: one pass per kind of input (36 directions each; coordinate c → slot c).
  using D = ad::Dual<S, kDirections>;
  model::DataTpl<D> dual_data(m);
  double worst = 0.0, largest = 0.0;
  for (int kind = 0; kind < 3; ++kind) {
    model::VectorX<D> xd(nc), dxd(nc), ddxd(nc);
    for (int c = 0; c < nc; ++c) {
      xd(c) = kind == 0 ? D::seeded(x(c), c) : D(x(c));
      dxd(c) = kind == 1 ? D::seeded(dx(c), c) : D(dx(c));
      ddxd(c) = kind == 2 ? D::seeded(ddx(c), c) : D(ddx(c));
    }
    const model::BaseStateTpl<D> dual_base = base_state_from_coordinates<D>(xd, dxd, ddxd);
    model::rnea(m, dual_data, dual_base, xd.tail(n), dxd.tail(n), ddxd.tail(n));
    for (int c = 0; c < nc; ++c) {
      const int column = kind * nc + c;
      for (int j = 0; j < n; ++j) {
        const S expected = dual_data.tau(j).tangent(c);
        largest = std::max(largest, magnitude(expected));
        worst = std::max(worst, magnitude(S(d.dtau(j, column) - expected)));
      }
      for (int r = 0; r < 3; ++r) {
        const S force = dual_data.base_force_world(r).tangent(c);
        const S moment = dual_data.base_moment_world(r).tangent(c);
        largest = std::max({largest, magnitude(force), magnitude(moment)});
        worst = std::max(worst, magnitude(S(d.dwrench(r, column) - force)));
        worst = std::max(worst, magnitude(S(d.dwrench(3 + r, column) - moment)));
        EXPECT_LT(magnitude(S(d.dwrench(r, column) - force)), 1e-9 * (1.0 + largest))
            << "force " << r << " column " << column;
        EXPECT_LT(magnitude(S(d.dwrench(3 + r, column) - moment)), 1e-9 * (1.0 + largest))
            << "moment " << r << " column " << column;
      }
    }
  }
  // Both are exact up to rounding (about 1e-15 relative per operation, some thousand operations).
  EXPECT_LT(worst, 1e-9 * largest) << "largest " << largest;
  std::printf("seed %llu: largest derivative %.3g, worst difference %.3g\n",
              static_cast<unsigned long long>(seed), largest, worst);
}

TEST(RneaDerivatives, MatchForwardModeDualsOnDoubles) {
  for (std::uint64_t seed : {1u, 2u, 3u}) check<double>(seed);
}

TEST(RneaDerivatives, MatchForwardModeDualsOnTaylorPolynomials) {
  for (std::uint64_t seed : {4u, 5u}) check<taylor::Taylor<double, 5>>(seed);
}

}  // namespace
}  // namespace mcpc::planner
