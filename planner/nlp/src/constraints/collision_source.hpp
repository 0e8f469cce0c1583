// The collision interval source: per collision output (one pair of primitives, a member, of a
// scenario collision pair active in a phase: PhaseSetup's collisions), its signed distance at the
// interval's N + 1 sample instants s_m = m / N, with the derivative with respect to the interval's
// parameters. Private to planner/nlp (docs/collisions.md, "The family").
//
// The shapes' poses over the interval are the kinematics source's Taylor polynomials of their
// frames (no forward kinematics per sample): a frame's 12 outputs (p, R row-major) have Bernstein
// control points ρ, i.e. the polynomial Σ_k ρ_k b_k(s) in normalised time s ∈ [0, 1], and a shape
// fixed to the frame at (R_f, p_f) is at R(s) = R_frame(s) R_f, p(s) = p_frame(s) + R_frame(s) p_f.
//
// Column m of the output's ρ is φ(d(s_m)), d the least over the output's members (the family
// gives each output one member) and φ a C¹ saturation:
//     φ(d) = d                               d ≤ c,
//     φ(d) = d − (d − c)² / (2w)            c ≤ d ≤ c + w,
//     φ(d) = c + w / 2                       d ≥ c + w,
// c = safety distance + margin + kLinearGap, w = kSaturationWidth. φ is non-decreasing and the
// identity up to c, above the row's bound (safety distance + margin), so "φ(d) ≥ bound" holds
// exactly where "d ≥ bound" does; its slope falls to 0 over w instead of at once. Why C¹ and not
// the former hard clip min(bound + margin + 5 cm, d): a clipped row had a zero gradient, so
// IPOPT's linear model did not see the pair at all; on the four-pair weight shift the accepted
// iterates had the swing foot's rows at the clip while the trial points of the same steps put the
// foot into the other one (docs/collisions.md, "Saturation and pruning"). The saturation keeps
// pruning exact: a member whose swept bounding spheres stay at least c + w apart has d ≥ c + w at
// every s, where φ is constant, so it is skipped (counted).
// The swept sphere of a shape: centred on its origin at s = ½, of radius its farthest point from
// its origin plus V/2, V the speed bound of interval_collision.hpp (every point of the shape moves
// at most V per unit s, so at most V/2 from where it is at s = ½); for an obstacle (static) the
// exact distance from the robot shape's sphere centre to the box or plane minus that radius.
//
// Samples instead of the interval's minimum: a row per sample instant is a smooth function of the
// poses (the instant is fixed), where the searched minimum's minimiser s* jumped across the
// interval wherever the distance is flat (both feet standing: s* anywhere in [0, 1]) or has two
// wells, and its gradient, concentrated on the control points near s*, jumped with it. Between
// the samples the margin covers: d is V-Lipschitz in s, so d(s) ≥ min_m d(s_m) − V/(2N).
//
// Derivative: at each s_m, the member evaluated on a dual scalar with 24 directions (the entries
// of the two frames' poses at s_m, the closest features held fixed), ∂d/∂ρ_{o,k} =
// ∂d/∂X_o(s_m) · b_k(s_m), chained through the kinematics' ∂ρ/∂(parameters), times φ′(d). The grid
// (collocation at knots) evaluates the distance at the knot only: columns 0..N−1 at s = 0, column
// N at s = 1 (the final knot).
//
// Margin per output, the largest over its members: the poses' truncation (a point x of a shape,
// |x| ≤ |p_f| + the shape's radius about its origin, moves by at most |δp| + ‖δR‖_F |x| when the
// frame's polynomial is off by δ; the distance is 1-Lipschitz in the points) plus the gap between
// samples, 1.5 · V / (2N): the true minimum is ≥ min_m d(s_m) − V/(2N), and the margin rounds
// accept a shortfall of a third of the margin, which 1.5 covers.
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

// φ is the identity up to the row's bound plus kLinearGap, then saturates over kSaturationWidth,
// m (see above).
inline constexpr double kLinearGap = 0.01;
inline constexpr double kSaturationWidth = 0.02;

// φ(d) and φ′(d) for the linear region's end c.
struct Saturated {
  double value = 0.0;
  double slope = 1.0;
};
inline Saturated saturate(double d, double c) {
  if (d <= c) return {d, 1.0};
  const double w = kSaturationWidth;
  if (d >= c + w) return {c + 0.5 * w, 0.0};
  const double x = d - c;
  return {d - x * x / (2.0 * w), 1.0 - x / w};
}

struct CollisionCounts {
  long members = 0;   // member evaluations asked for (outputs × members, summed over intervals)
  long pruned = 0;    // of which skipped by the swept spheres: at least c + w apart
  long searched = 0;  // of which evaluated at the samples
  long clipped = 0;   // samples where φ is saturated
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

  // ρ (outputs × M: column m the output's φ(d) at s_m = m / N; grid: see above) and, with
  // `jacobian`, ∂ρ/∂P (row c·M + m) from the kinematics' ρ and ∂ρ/∂P. margin: the outputs'
  // current margins (they set where φ saturates).
  void evaluate(const Eigen::MatrixXd& kin_rho, const Eigen::MatrixXd* kin_jacobian,
                const Eigen::VectorXd& margin, Eigen::MatrixXd& rho, Eigen::MatrixXd* jacobian) {
    rho.resize(output_count(), M);
    if (jacobian)
      jacobian->setZero(static_cast<Eigen::Index>(output_count()) * M, gradient_.size());
    for (int c = 0; c < output_count(); ++c) {
      const CollisionOutput& out = outputs_[static_cast<std::size_t>(c)];
      const double linear_end =
          out.safety_distance + (margin.size() > c ? margin(c) : 0.0) + kLinearGap;
      std::array<Best, M> best;
      sampled(out, kin_rho, linear_end, best);
      for (int m = 0; m < M; ++m) {
        const Best& at = best[static_cast<std::size_t>(m)];
        const Saturated phi = saturate(at.distance, linear_end);
        counts_.clipped += phi.slope == 0.0;
        rho(c, m) = phi.value;
        if (!jacobian || at.member < 0 || phi.slope == 0.0) continue;
        chain(out.members[static_cast<std::size_t>(at.member)], kin_rho, *kin_jacobian, at.s);
        jacobian->row(c * M + m) = phi.slope * gradient_.transpose();
      }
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
        if (!grid_) value += 1.5 * speed / (2.0 * N);
        margin(c) = std::max(margin(c), value);
      }
  }

 private:
  struct Best {
    double distance = 0.0;
    double s = 0.0;
    int member = -1;  // −1: saturated (every member pruned or at least c + w away)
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

  // Per column m, the least distance over the members at its instant (taylor: s_m = m / N; grid:
  // s = 0 for columns 0..N−1, 1 for column N). A member whose swept spheres stay at least
  // linear_end + w apart is skipped (φ is saturated there whatever its distance); a column left at
  // member −1 is saturated.
  void sampled(const CollisionOutput& out, const Eigen::MatrixXd& kin_rho, double linear_end,
               std::array<Best, M>& best) {
    const double saturated = linear_end + kSaturationWidth;
    for (int m = 0; m < M; ++m) {
      Best& b = best[static_cast<std::size_t>(m)];
      b.distance = saturated;
      b.member = -1;
      b.s = grid_ ? (m == N ? 1.0 : 0.0) : static_cast<double>(m) / N;
    }
    for (std::size_t i = 0; i < out.members.size(); ++i) {
      const CollisionMember& member = out.members[i];
      ++counts_.members;
      const Pose A = pose(kin_rho, member.frame_a, member.R_a, member.p_a);
      const Pose B = member.frame_b >= 0 ? pose(kin_rho, member.frame_b, member.R_b, member.p_b)
                                         : fixed(member.R_b, member.p_b);
      if (pruning_ && swept_lower_bound(member, A, B) >= saturated) {
        ++counts_.pruned;
        continue;
      }
      ++counts_.searched;
      for (int m = 0; m < M; ++m) {
        Best& b = best[static_cast<std::size_t>(m)];
        if (grid_ && m > 0 && m < N) {  // the same instant as column 0
          b = best[0];
          continue;
        }
        const double d =
            collision::signed_distance(member.a, A.at(b.s), member.b, B.at(b.s)).distance;
        if (d < b.distance) {
          b.distance = d;
          b.member = static_cast<int>(i);
        }
      }
    }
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
  CollisionCounts counts_;
};

}  // namespace mcpc::planner::detail
