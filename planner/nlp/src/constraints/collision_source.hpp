// The collision interval source: per scenario collision pair active in a phase (PhaseSetup's
// collisions), its least signed distance over one interval, with the derivative with respect to
// the interval's parameters. Private to planner/nlp (docs/collisions.md, "The family").
//
// The shapes' poses over the interval are the kinematics source's Taylor polynomials of their
// frames (no forward kinematics per sample): a frame's 12 outputs (p, R row-major) have Bernstein
// control points ρ, i.e. the polynomial Σ_m ρ_m b_m(s) in normalised time s ∈ [0, 1], and a shape
// fixed to the frame at (R_f, p_f) is at R(s) = R_frame(s) R_f, p(s) = p_frame(s) + R_frame(s) p_f.
// Each member (pair of primitives) is minimised over s by interval_minimum (samples, then a
// golden-section search in every bracket [s_{i−1}, s_{i+1}] that could hold a lower value, so
// that the result is the global minimum wherever each bracket holds one well); the output is the
// least over the members, clipped at the output's ceiling  c = safety distance + margin +
// kCeilingGap:
//     d = min(c, min_members min_s distance).
// The clip makes pruning exact: a member whose swept bounding spheres stay at least c apart over
// the interval cannot bring d below c, so it is skipped (counted) and d is the same as if it had
// been searched. The swept sphere of a shape: centred on its origin at s = ½, of radius its
// farthest point from its origin plus V/2, V the speed bound of interval_collision.hpp (every
// point of the shape moves at most V per unit s, so at most V/2 from where it is at s = ½); for
// an obstacle (static) the exact distance from the robot shape's sphere centre to the box or plane
// minus that radius. Both are lower bounds of the member's distance at every s of the interval.
//
// Derivative: at the minimiser s* of the member that attains d, with its closest features held
// fixed (the envelope theorem, as interval_minimum documents): the pair is evaluated on a dual
// scalar with 24 directions, the entries of the two frames' poses at s*, and ∂d/∂ρ_{o,m} =
// ∂d/∂X_o(s*) · b_m(s*), chained through the kinematics' ∂ρ/∂(parameters). A clipped output has a
// zero derivative. The grid (collocation at knots) evaluates the distance at the knot only: column
// 0 of ρ at s = 0, column N at s = 1 (the final knot), no search.
//
// Margin per output, the largest over its members: the poses' truncation (a point x of a shape,
// |x| ≤ |p_f| + the shape's radius about its origin, moves by at most |δp| + ‖δR‖_F |x| when the
// frame's polynomial is off by δ; the distance is 1-Lipschitz in the points) plus the gap between
// samples, 1.5 · V / (2 · samples): the true minimum is ≥ the sampled minimum − V/(2·samples)
// (interval_collision.hpp) ≥ the found one − V/(2·samples), and the margin rounds accept a
// shortfall of a third of the margin, which 1.5 covers.
#pragma once

#include <algorithm>
#include <array>
#include <cmath>
#include <vector>

#include <Eigen/Core>

#include "constraint_family.hpp"
#include "mcpc/planner/interval_collision.hpp"
#include "mcpc/taylor/bernstein.hpp"
#include "mcpc/taylor/dual.hpp"

namespace mcpc::planner::detail {

// How far above the safety distance and margin an output is clipped, m (docs/collisions.md).
inline constexpr double kCeilingGap = 0.05;
// The golden-section searches' bracket length in normalised time: the value found is then within
// |f''| · 1e-10 / 8 of the well's bottom.
inline constexpr double kSearchTolerance = 1e-5;

struct CollisionCounts {
  long members = 0;    // member evaluations asked for (outputs × members, summed over intervals)
  long pruned = 0;     // of which skipped by the swept spheres: at least the ceiling apart
  long dominated = 0;  // skipped as not nearer than a member already evaluated (spheres, wells)
  long searched = 0;   // of which minimised
  long clipped = 0;    // outputs at their ceiling
};

template <int N>
class IntervalCollisions {
 public:
  static constexpr int M = N + 1;
  using DependenceMatrix = Eigen::Matrix<bool, Eigen::Dynamic, Eigen::Dynamic>;
  using Pose = PosePolynomial<double, N>;

  // outputs: the phase's collision outputs; kinematics_dependence: the kinematics source's
  // dependence (outputs × parameters) in the same phase.
  IntervalCollisions(std::vector<CollisionOutput> outputs,
                     const DependenceMatrix& kinematics_dependence, bool grid, bool pruning)
      : outputs_(std::move(outputs)), grid_(grid), pruning_(pruning) {
    search_.s_tolerance = kSearchTolerance;
    search_.every_bracket = true;
    const Eigen::Index params = kinematics_dependence.cols();
    dependence_ = DependenceMatrix::Constant(output_count(), params, false);
    for (int c = 0; c < output_count(); ++c)
      for (const CollisionMember& m : outputs_[static_cast<std::size_t>(c)].members)
        for (Eigen::Index p = 0; p < params; ++p)
          dependence_(c, p) = dependence_(c, p) || kinematics_dependence(m.frame_a, p) ||
                              (m.frame_b >= 0 && kinematics_dependence(m.frame_b, p));
    from_rho_ = taylor::bernstein_basis_matrix<N>().transpose();
    gradient_.setZero(params);
  }

  int output_count() const { return static_cast<int>(outputs_.size()); }
  const DependenceMatrix& dependence() const { return dependence_; }
  const CollisionCounts& counts() const { return counts_; }
  void reset_counts() { counts_ = {}; }

  // ρ (outputs × M, every column the output's value; grid: see above) and, with `jacobian`,
  // ∂ρ/∂P (row c·M + m) from the kinematics' ρ and ∂ρ/∂P. margin: the outputs' current margins
  // (they set the ceilings).
  void evaluate(const Eigen::MatrixXd& kin_rho, const Eigen::MatrixXd* kin_jacobian,
                const Eigen::VectorXd& margin, Eigen::MatrixXd& rho, Eigen::MatrixXd* jacobian) {
    rho.resize(output_count(), M);
    if (jacobian)
      jacobian->setZero(static_cast<Eigen::Index>(output_count()) * M, gradient_.size());
    for (int c = 0; c < output_count(); ++c) {
      const CollisionOutput& out = outputs_[static_cast<std::size_t>(c)];
      const double ceiling =
          out.safety_distance + (margin.size() > c ? margin(c) : 0.0) + kCeilingGap;
      if (grid_) {
        for (const double s : {0.0, 1.0}) {
          const Best best = least(out, kin_rho, ceiling, s);
          const int first = s == 0.0 ? 0 : N, last = s == 0.0 ? N - 1 : N;
          for (int m = first; m <= last; ++m) rho(c, m) = best.distance;
          if (jacobian && best.member >= 0) {
            chain(out.members[static_cast<std::size_t>(best.member)], kin_rho, *kin_jacobian,
                  best.s);
            for (int m = first; m <= last; ++m) jacobian->row(c * M + m) = gradient_.transpose();
          }
        }
        continue;
      }
      const Best best = least(out, kin_rho, ceiling, -1.0);
      rho.row(c).setConstant(best.distance);
      if (!jacobian || best.member < 0) continue;
      chain(out.members[static_cast<std::size_t>(best.member)], kin_rho, *kin_jacobian, best.s);
      for (int m = 0; m < M; ++m) jacobian->row(c * M + m) = gradient_.transpose();
    }
  }

  // The outputs' margins (see above) from the kinematics' ρ and its margins at the same point.
  void truncation_margin(const Eigen::MatrixXd& kin_rho, const Eigen::VectorXd& kin_margin,
                         Eigen::VectorXd& margin) const {
    margin.setZero(output_count());
    for (int c = 0; c < output_count(); ++c)
      for (const CollisionMember& m : outputs_[static_cast<std::size_t>(c)].members) {
        const auto truncation = [&](int frame, const collision::Shape& shape,
                                    const Eigen::Vector3d& offset) {
          const double dp = kin_margin.segment<3>(frame).norm();
          const double dR = kin_margin.segment<9>(frame + 3).norm();
          return dp + dR * (offset.norm() + shape_radius(shape));
        };
        double value = truncation(m.frame_a, m.a, m.p_a);
        double speed = speed_bound(m.a, pose(kin_rho, m.frame_a, m.R_a, m.p_a));
        if (m.frame_b >= 0) {
          value += truncation(m.frame_b, m.b, m.p_b);
          speed += speed_bound(m.b, pose(kin_rho, m.frame_b, m.R_b, m.p_b));
        }
        if (!grid_) value += 1.5 * speed / (2.0 * search_.samples);
        margin(c) = std::max(margin(c), value);
      }
  }

 private:
  struct Best {
    double distance = 0.0;
    double s = 0.0;
    int member = -1;  // −1: clipped at the ceiling
  };

  // A shape's pose polynomial (s-coefficients) on frame `first` at (R_f, p_f) in it.
  Pose pose(const Eigen::MatrixXd& kin_rho, int first, const Eigen::Matrix3d& R_f,
            const Eigen::Vector3d& p_f) const {
    Pose frame;
    for (int e = 0; e < 12; ++e) {
      const Eigen::Matrix<double, M, 1> a = from_rho_ * kin_rho.row(first + e).transpose();
      for (int k = 0; k <= N; ++k) {
        if (e < 3)
          frame.p[static_cast<std::size_t>(k)](e) = a(k);
        else
          frame.R[static_cast<std::size_t>(k)]((e - 3) / 3, (e - 3) % 3) = a(k);
      }
    }
    Pose shape;
    for (std::size_t k = 0; k <= static_cast<std::size_t>(N); ++k) {
      shape.R[k] = frame.R[k] * R_f;
      shape.p[k] = frame.p[k] + frame.R[k] * p_f;
    }
    return shape;
  }
  static Pose fixed(const Eigen::Matrix3d& R, const Eigen::Vector3d& p) {
    Pose out;
    out.R[0] = R;
    out.p[0] = p;
    return out;
  }

  // A lower bound of the member's distance over the whole interval (the swept spheres).
  static double swept_lower_bound(const CollisionMember& m, const Pose& A, const Pose& B) {
    const Placement<double> a = A.at(0.5);
    const double ra = shape_radius(m.a) + 0.5 * speed_bound(m.a, A);
    if (m.frame_b >= 0) {
      const Placement<double> b = B.at(0.5);
      const double rb = shape_radius(m.b) + 0.5 * speed_bound(m.b, B);
      return (b.p - a.p).norm() - ra - rb;
    }
    const Eigen::Vector3d local = m.R_b.transpose() * (a.p - m.p_b);
    if (m.b.kind == collision::ShapeKind::plane) return local.z() - ra;
    if (m.b.kind == collision::ShapeKind::box) {
      const Eigen::Vector3d outside =
          (local.cwiseAbs() - m.b.half_extents).cwiseMax(Eigen::Vector3d::Zero());
      return outside.norm() - ra;
    }
    const double rb = shape_radius(m.b);
    return local.norm() - ra - rb;
  }

  // The least distance over the members (s < 0: over the interval; else at that s), clipped.
  Best least(const CollisionOutput& out, const Eigen::MatrixXd& kin_rho, double ceiling,
             double at) {
    Best best;
    best.distance = ceiling;
    for (std::size_t i = 0; i < out.members.size(); ++i) {
      const CollisionMember& m = out.members[i];
      ++counts_.members;
      const Pose A = pose(kin_rho, m.frame_a, m.R_a, m.p_a);
      const Pose B = m.frame_b >= 0 ? pose(kin_rho, m.frame_b, m.R_b, m.p_b) : fixed(m.R_b, m.p_b);
      if (at < 0.0 && pruning_) {
        const double lower = swept_lower_bound(m, A, B);
        if (lower >= ceiling) {
          ++counts_.pruned;
          continue;
        }
        if (lower >= best.distance) {
          ++counts_.dominated;
          continue;
        }
      }
      ++counts_.searched;
      double distance = 0.0, s = at;
      if (at < 0.0) {
        IntervalMinimumOptions search = search_;
        if (pruning_) search.stop_above = best.distance;
        const IntervalMinimum r = interval_minimum(m.a, A, m.b, B, search);
        distance = r.distance;
        s = r.s;
      } else {
        distance = collision::signed_distance(m.a, A.at(at), m.b, B.at(at)).distance;
      }
      if (distance < best.distance) {
        best.distance = distance;
        best.s = s;
        best.member = static_cast<int>(i);
      }
    }
    counts_.clipped += best.member < 0;
    return best;
  }

  // gradient_ = ∂(member's distance at s)/∂P, the closest features held fixed.
  void chain(const CollisionMember& m, const Eigen::MatrixXd& kin_rho,
             const Eigen::MatrixXd& kin_jacobian, double s) {
    using D = ad::Dual<double, 24>;
    // b_m(s): the Bernstein basis at s (a frame entry at s is Σ_m ρ_m b_m(s)).
    Eigen::Matrix<double, M, 1> basis;
    for (int k = 0; k <= N; ++k)
      basis(k) = taylor::detail::binomial(N, k) * std::pow(s, k) * std::pow(1.0 - s, N - k);
    const auto placed = [&](int first, int direction, const Eigen::Matrix3d& R_f,
                            const Eigen::Vector3d& p_f) {
      Matrix3<D> R;
      Vector3<D> p;
      for (int e = 0; e < 12; ++e) {
        const D x = D::seeded(kin_rho.row(first + e).dot(basis.transpose()), direction + e);
        if (e < 3)
          p(e) = x;
        else
          R((e - 3) / 3, (e - 3) % 3) = x;
      }
      Placement<D> out;
      out.R = R * R_f.cast<D>();
      out.p = p + R * p_f.cast<D>();
      return out;
    };
    Placement<D> B;
    if (m.frame_b >= 0) {
      B = placed(m.frame_b, 12, m.R_b, m.p_b);
    } else {
      B.R = m.R_b.cast<D>();
      B.p = m.p_b.cast<D>();
    }
    const Placement<D> A = placed(m.frame_a, 0, m.R_a, m.p_a);
    const D d = collision::signed_distance(m.a, A, m.b, B).distance;
    gradient_.setZero();
    const auto add = [&](int first, int direction) {
      for (int e = 0; e < 12; ++e) {
        const double g = d.tangent(direction + e);
        if (g == 0.0) continue;
        for (int k = 0; k <= N; ++k)
          gradient_.noalias() += (g * basis(k)) * kin_jacobian.row((first + e) * M + k).transpose();
      }
    };
    add(m.frame_a, 0);
    if (m.frame_b >= 0) add(m.frame_b, 12);
  }

  std::vector<CollisionOutput> outputs_;
  bool grid_;
  bool pruning_;
  DependenceMatrix dependence_;
  Eigen::Matrix<double, M, M> from_rho_;
  Eigen::VectorXd gradient_;  // over the parameters
  IntervalMinimumOptions search_;
  CollisionCounts counts_;
};

}  // namespace mcpc::planner::detail
