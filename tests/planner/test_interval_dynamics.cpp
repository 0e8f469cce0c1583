// Whole-body dynamics on Taylor scalars through the templated model: the polynomial matches the
// double model at the interval start to machine precision, its time derivative matches finite
// differences, contact forces balance the base, and the base-coordinate kinematics is right.
#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <cmath>
#include <limits>
#include <random>

#include "mcpc/model/robot.hpp"
#include "mcpc/planner/interval_dynamics.hpp"
#include "mcpc/taylor/taylor.hpp"
#include "planner_test_support.hpp"

namespace mcpc::planner {
namespace {

constexpr double kEps = std::numeric_limits<double>::epsilon();
using T5 = taylor::Taylor<double, 5>;

TEST(BaseCoordinates, OrientationAndAngularMotionMatchRotationMatrixDerivatives) {
  for (std::uint64_t seed = 1; seed <= 50; ++seed) {
    std::mt19937_64 rng(seed);
    std::uniform_real_distribution<double> u(-1.2, 1.2);
    // Coordinates as cubics in time t: c(t) = c0 + c1 t + c2 t² + c3 t³.
    Eigen::Matrix<double, 6, 4> c;
    for (int i = 0; i < 6; ++i)
      for (int k = 0; k < 4; ++k) c(i, k) = u(rng);
    auto at = [&](double t, int order) {
      Eigen::Matrix<double, 6, 1> v;
      for (int i = 0; i < 6; ++i) {
        const double c0 = c(i, 0), c1 = c(i, 1), c2 = c(i, 2), c3 = c(i, 3);
        v(i) = order == 0   ? c0 + t * (c1 + t * (c2 + t * c3))
               : order == 1 ? c1 + t * (2 * c2 + 3 * t * c3)
                            : 2 * c2 + 6 * t * c3;
      }
      return v;
    };
    const double t0 = 0.3;
    const auto base = base_state_from_coordinates<double>(at(t0, 0), at(t0, 1), at(t0, 2));
    const Eigen::Matrix<double, 6, 1> x = at(t0, 0);
    // R = Rz(yaw) Ry(pitch) Rx(roll), composed independently of model::rpy_rotation.
    const Eigen::Matrix3d R = (Eigen::AngleAxisd(x(5), Eigen::Vector3d::UnitZ()) *
                               Eigen::AngleAxisd(x(4), Eigen::Vector3d::UnitY()) *
                               Eigen::AngleAxisd(x(3), Eigen::Vector3d::UnitX()))
                                  .toRotationMatrix();
    EXPECT_LT((base.R - R).norm(), 1e-14) << seed;
    // Ṙ Rᵀ = [ω]× and dω/dt by central differences, δ = ε^(1/3): error ~ ε^(2/3) · O(1).
    const double d = std::cbrt(kEps);
    const auto plus =
        base_state_from_coordinates<double>(at(t0 + d, 0), at(t0 + d, 1), at(t0 + d, 2));
    const auto minus =
        base_state_from_coordinates<double>(at(t0 - d, 0), at(t0 - d, 1), at(t0 - d, 2));
    const Eigen::Matrix3d W = (plus.R - minus.R) / (2 * d) * base.R.transpose();
    const Eigen::Vector3d w_fd(W(2, 1), W(0, 2), W(1, 0));
    EXPECT_LT((w_fd - base.w).norm(), 1e-8 * (1 + base.w.norm())) << seed;
    EXPECT_LT(((plus.w - minus.w) / (2 * d) - base.dw).norm(), 1e-8 * (1 + base.dw.norm())) << seed;
    EXPECT_LT(((plus.v - minus.v) / (2 * d) - base.a).norm(), 1e-8 * (1 + base.a.norm())) << seed;
  }
}

TEST(IntervalDynamics, TaylorPolynomialMatchesDoubleModelAtStartAndInTime) {
  const test::Hrp2Fixture& hrp2 = test::hrp2();
  IntervalDynamicsTpl<double> dyn_double(hrp2.robot.model, hrp2.feet);
  IntervalDynamicsTpl<T5> dyn_taylor(hrp2.robot.model, hrp2.feet);
  const int nc = dyn_double.coordinate_count();
  for (std::uint64_t seed = 1; seed <= 20; ++seed) {
    const test::RandomInterval interval = test::random_interval(hrp2, seed, 1.2);
    auto [x, dx, ddx] = interval.taylor<5>();
    const std::vector<T5> beta_t(interval.beta.begin(), interval.beta.end());
    ASSERT_TRUE(dyn_taylor.evaluate(x, dx, ddx, beta_t)) << seed;
    auto sample = [&](double s, Eigen::VectorXd& out) {
      Eigen::VectorXd xs(nc), dxs(nc), ddxs(nc);
      interval.sample(s, xs, dxs, ddxs);
      std::vector<double> beta(interval.beta.size());
      for (std::size_t i = 0; i < beta.size(); ++i) beta[i] = interval.beta[i](s);
      const bool ok = dyn_double.evaluate(xs, dxs, ddxs, beta);
      out.resize(dyn_double.output_count());
      for (int k = 0; k < dyn_double.output_count(); ++k) out(k) = dyn_double.output(k);
      return ok;
    };
    Eigen::VectorXd at0, plus, minus;
    ASSERT_TRUE(sample(0.0, at0));
    const double d = std::cbrt(kEps);
    ASSERT_TRUE(sample(d, plus));
    ASSERT_TRUE(sample(-d, minus));
    const double scale = 1.0 + at0.cwiseAbs().maxCoeff();
    for (int k = 0; k < dyn_double.output_count(); ++k) {
      const T5& p = dyn_taylor.output(k);
      // Same operations on the constant terms: equal to a few ε times the largest magnitudes.
      EXPECT_NEAR(p[0], at0(k), 1e-13 * scale) << "seed " << seed << " output " << k;
      // d/ds: central difference, error ~ ε^(2/3) relative to the output scale.
      EXPECT_NEAR(p[1], (plus(k) - minus(k)) / (2 * d), 1e-7 * scale)
          << "seed " << seed << " output " << k;
    }
    // The distributed forces balance the base: residual wrench zero in every coefficient, up to
    // the rounding of Ω's LDLᵀ: κ(Ω) ε relative, with κ up to ~1e6 (α = 1000 times the spread of
    // squared lever arms), hence 1e-9 of the wrench scale.
    model::Vector3<T5> residual_force, residual_moment;
    dyn_taylor.residual_base_wrench(residual_force, residual_moment);
    for (int i = 0; i < 3; ++i)
      for (int m = 0; m <= 5; ++m) {
        EXPECT_NEAR(residual_force(i)[m], 0.0, 1e-9 * scale) << seed;
        EXPECT_NEAR(residual_moment(i)[m], 0.0, 1e-9 * scale) << seed;
      }

    // The torques Γ = τ₀ − Σ Jᵀf equal the model's own RNEA with the contact forces applied (an
    // independent path), which then also leaves no base wrench.
    model::DataTpl<T5> data(hrp2.robot.model);
    const model::BaseStateTpl<T5> base = base_state_from_coordinates<T5>(x, dx, ddx);
    const int n = hrp2.robot.model.joint_count();
    model::rnea(hrp2.robot.model, data, base, model::VectorX<T5>(x.tail(n)),
                model::VectorX<T5>(dx.tail(n)), model::VectorX<T5>(ddx.tail(n)),
                dyn_taylor.contact_forces_world());
    for (int j = 0; j < n; ++j)
      for (int m = 0; m <= 5; ++m)
        EXPECT_NEAR(data.tau(j)[m], dyn_taylor.torques()(j)[m], 1e-10 * scale)
            << "seed " << seed << " joint " << j << " coefficient " << m;
    for (int i = 0; i < 3; ++i)
      for (int m = 0; m <= 5; ++m) {
        EXPECT_NEAR(data.base_force_world(i)[m], 0.0, 1e-9 * scale) << seed;
        EXPECT_NEAR(data.base_moment_world(i)[m], 0.0, 1e-9 * scale) << seed;
      }
  }
}

}  // namespace
}  // namespace mcpc::planner
