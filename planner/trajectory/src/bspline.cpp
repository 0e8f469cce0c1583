#include "mcpc/planner/bspline.hpp"

#include <algorithm>
#include <cassert>
#include <cmath>
#include <stdexcept>
#include <string>

#include <Eigen/LU>

#include "mcpc/model/polynomial.hpp"

namespace mcpc::planner {
namespace {

// Knots of one phase in interval units (h = 1): clamped uniform cubic with 9 control points.
constexpr std::array<double, 13> kKnots = {0, 0, 0, 0, 1, 2, 3, 4, 5, 6, 6, 6, 6};
constexpr int kDegree = 3;

// Cox–de Boor recursion carried out on polynomials in s restricted to the knot span
// [kKnots[a], kKnots[a+1]], x = kKnots[a] + s. Returns N_{j,3}(s) for j = a−3..a (row j − a + 3).
Eigen::Matrix4d basis_on_span(int a) {
  // N[j] holds the coefficients (in s, up to degree 3) of N_{j,p} for the current degree p.
  std::array<Eigen::Vector4d, 13> N;
  for (auto& n : N) n.setZero();
  N[static_cast<std::size_t>(a)](0) = 1.0;  // N_{a,0} = 1 on its span
  const double x0 = kKnots[static_cast<std::size_t>(a)];
  // Multiplies a polynomial by (c0 + c1 s), dropping degree > 3 (never reached here).
  auto times_linear = [](const Eigen::Vector4d& p, double c0, double c1) {
    Eigen::Vector4d r = c0 * p;
    for (int m = 0; m < 3; ++m) r(m + 1) += c1 * p(m);
    return r;
  };
  for (int p = 1; p <= kDegree; ++p) {
    std::array<Eigen::Vector4d, 13> next;
    for (auto& n : next) n.setZero();
    for (int j = a - p; j <= a; ++j) {
      const auto uj = static_cast<std::size_t>(j);
      Eigen::Vector4d value = Eigen::Vector4d::Zero();
      const double left = kKnots[uj + static_cast<std::size_t>(p)] - kKnots[uj];
      if (left > 0.0) value += times_linear(N[uj], (x0 - kKnots[uj]) / left, 1.0 / left);
      const double right = kKnots[uj + static_cast<std::size_t>(p) + 1] - kKnots[uj + 1];
      if (right > 0.0)
        value += times_linear(
            N[uj + 1], (kKnots[uj + static_cast<std::size_t>(p) + 1] - x0) / right, -1.0 / right);
      next[uj] = value;
    }
    N = next;
  }
  Eigen::Matrix4d basis;
  for (int k = 0; k < 4; ++k) basis.row(k) = N[static_cast<std::size_t>(a - 3 + k)].transpose();
  return basis;
}

Eigen::Vector3d value_and_derivatives(const Eigen::Vector4d& c, double s) {
  return {model::horner(c, 4, s), c(1) + s * (2 * c(2) + 3 * s * c(3)), 2 * c(2) + 6 * s * c(3)};
}

}  // namespace

const Eigen::Matrix4d& interval_basis(int interval) {
  static const std::array<Eigen::Matrix4d, kIntervalsPerPhase> bases = [] {
    std::array<Eigen::Matrix4d, kIntervalsPerPhase> b;
    for (int i = 0; i < kIntervalsPerPhase; ++i)
      b[static_cast<std::size_t>(i)] = basis_on_span(i + 3);
    return b;
  }();
  assert(interval >= 0 && interval < kIntervalsPerPhase);
  return bases[static_cast<std::size_t>(interval)];
}

const Eigen::Matrix4d& cubic_derivative() {
  static const Eigen::Matrix4d D = [] {
    Eigen::Matrix4d d = Eigen::Matrix4d::Zero();
    for (int m = 0; m < 3; ++m) d(m, m + 1) = m + 1;
    return d;
  }();
  return D;
}

Eigen::Matrix4d segment_basis(int interval, int derivative_order, double interval_s) {
  Eigen::Matrix4d basis = interval_basis(interval);
  for (int r = 0; r < derivative_order; ++r)
    basis = (basis * cubic_derivative().transpose() / interval_s).eval();
  return basis;
}

SegmentPolynomials segment(int interval, const Eigen::Vector4d& local, double interval_s) {
  SegmentPolynomials out;
  const Eigen::Matrix4d& D = cubic_derivative();
  out.q = interval_basis(interval).transpose() * local;
  out.dq = D * out.q / interval_s;
  out.ddq = D * out.dq / interval_s;
  out.jerk = D * out.ddq / interval_s;
  return out;
}

const Eigen::Matrix3d& phase_start_matrix() {
  static const Eigen::Matrix3d E = [] {
    Eigen::Matrix3d e;
    // Interval 0 at s = 0. N_03 vanishes there with its first two derivatives (knot multiplicity).
    for (int k = 0; k < 3; ++k)
      e.col(k) = value_and_derivatives(interval_basis(0).row(k).transpose(), 0.0);
    return e;
  }();
  return E;
}

const Eigen::Matrix3d& phase_end_matrix() {
  static const Eigen::Matrix3d F = [] {
    Eigen::Matrix3d f;
    // Interval 5 (local points p_5..p_8) at s = 1; p_5's basis vanishes there to second order.
    for (int k = 0; k < 3; ++k)
      f.col(k) = value_and_derivatives(interval_basis(5).row(k + 1).transpose(), 1.0);
    return f;
  }();
  return F;
}

ContinuityMap continuity_map(double T_prev_s, double T_next_s) {
  // Physical derivatives agree: q'_next / h' = q'_prev / h, q''_next / h'^2 = q''_prev / h^2,
  // so E p' = diag(1, ρ, ρ²) F p with ρ = h'/h = T_next / T_prev.
  const double rho = T_next_s / T_prev_s;
  const Eigen::Matrix3d E_inv = phase_start_matrix().inverse();
  const Eigen::Matrix3d& F = phase_end_matrix();
  ContinuityMap map;
  map.C = E_inv * Eigen::Vector3d(1.0, rho, rho * rho).asDiagonal() * F;
  // dρ/dT_next = 1/T_prev, dρ/dT_prev = −ρ/T_prev.
  const Eigen::Vector3d d_drho(0.0, 1.0, 2.0 * rho);
  map.dC_dT_next = E_inv * (d_drho / T_prev_s).asDiagonal() * F;
  map.dC_dT_prev = E_inv * (d_drho * (-rho / T_prev_s)).asDiagonal() * F;
  return map;
}

const std::array<double, kControlPointsPerPhase - 1>& velocity_weights() {
  static const std::array<double, kControlPointsPerPhase - 1> w = [] {
    std::array<double, kControlPointsPerPhase - 1> weights{};
    for (std::size_t j = 0; j < weights.size(); ++j)
      weights[j] = kDegree / (kKnots[j + 4] - kKnots[j + 1]);
    return weights;
  }();
  return w;
}

Eigen::Matrix<double, kControlPointsPerPhase - 1, 1> velocity_control_points(
    const Eigen::Matrix<double, kControlPointsPerPhase, 1>& p, double T_s) {
  const double h = T_s / kIntervalsPerPhase;
  Eigen::Matrix<double, kControlPointsPerPhase - 1, 1> r;
  for (int j = 0; j < kControlPointsPerPhase - 1; ++j)
    r(j) = velocity_weights()[static_cast<std::size_t>(j)] / h * (p(j + 1) - p(j));
  return r;
}

double velocity_constraint(const Eigen::Matrix<double, kControlPointsPerPhase, 1>& p, double T_s,
                           int j, double bound) {
  return velocity_weights()[static_cast<std::size_t>(j)] * (p(j + 1) - p(j)) -
         bound * T_s / kIntervalsPerPhase;
}

SplineTrajectory::SplineTrajectory(int coordinates, const std::vector<double>& durations_s,
                                   const std::vector<Eigen::MatrixXd>& free_control_points)
    : coordinates_(coordinates), durations_(durations_s) {
  if (durations_s.empty() || durations_s.size() != free_control_points.size())
    throw std::invalid_argument("SplineTrajectory: need one control-point block per phase (got " +
                                std::to_string(free_control_points.size()) + " blocks for " +
                                std::to_string(durations_s.size()) + " durations)");
  starts_.push_back(0.0);
  for (std::size_t k = 0; k < durations_s.size(); ++k) {
    if (!(durations_s[k] > 0.0))
      throw std::invalid_argument("SplineTrajectory: duration of phase " + std::to_string(k) +
                                  " must be positive");
    const Eigen::MatrixXd& block = free_control_points[k];
    const int expected = k == 0 ? kControlPointsPerPhase : kFreeControlPointsAfterFirstPhase;
    if (block.rows() != coordinates || block.cols() != expected)
      throw std::invalid_argument("SplineTrajectory: phase " + std::to_string(k) + " needs a " +
                                  std::to_string(coordinates) + "x" + std::to_string(expected) +
                                  " control-point block");
    Eigen::MatrixXd points(coordinates, kControlPointsPerPhase);
    if (k == 0) {
      points = block;
    } else {
      const Eigen::Matrix3d C = continuity_map(durations_s[k - 1], durations_s[k]).C;
      points.leftCols(kSharedControlPoints) = points_.back().rightCols(3) * C.transpose();
      points.rightCols(kFreeControlPointsAfterFirstPhase) = block;
    }
    points_.push_back(points);
    starts_.push_back(starts_.back() + durations_s[k]);
  }
}

ControlPointSources SplineTrajectory::control_point_sources(int phase, int index) const {
  ControlPointSources out;
  if (phase == 0 || index >= kSharedControlPoints) {
    out.sources[0] = {phase, index, 1.0, 0.0, 0.0};
    return out;
  }
  const ContinuityMap map = continuity_map(duration(phase - 1), duration(phase));
  out.count = kSharedControlPoints;
  for (int l = 0; l < kSharedControlPoints; ++l)
    out.sources[static_cast<std::size_t>(l)] = {phase - 1, kControlPointsPerPhase - 3 + l,
                                                map.C(index, l), map.dC_dT_prev(index, l),
                                                map.dC_dT_next(index, l)};
  return out;
}

void SplineTrajectory::evaluate(double t_s, Eigen::VectorXd& q, Eigen::VectorXd& dq,
                                Eigen::VectorXd& ddq) const {
  const double t = std::clamp(t_s, 0.0, total_duration());
  int phase = 0;
  while (phase + 1 < phase_count() && t >= start_time(phase + 1)) ++phase;
  const double h = interval_duration(phase);
  const double local = (t - start_time(phase)) / h;
  const int interval = std::clamp(static_cast<int>(std::floor(local)), 0, kIntervalsPerPhase - 1);
  const double s = local - interval;
  q.resize(coordinates_);
  dq.resize(coordinates_);
  ddq.resize(coordinates_);
  const Eigen::Matrix4d& basis = interval_basis(interval);
  for (int c = 0; c < coordinates_; ++c) {
    const Eigen::Vector4d coefficients =
        basis.transpose() *
        points_[static_cast<std::size_t>(phase)].row(c).segment<4>(interval).transpose();
    const Eigen::Vector3d v = value_and_derivatives(coefficients, s);
    q(c) = v(0);
    dq(c) = v(1) / h;
    ddq(c) = v(2) / (h * h);
  }
}

}  // namespace mcpc::planner
