// Joint and floating-base trajectories: clamped uniform cubic B-splines per phase (paper section
// 4.2, eq. 4.4, appendix B).
//
// Every coordinate (6 floating-base coordinates and each joint) has, in each phase of duration T,
// a cubic B-spline with 9 control points p_0..p_8 on the clamped uniform knot vector
//     u = h · [0, 0, 0, 0, 1, 2, 3, 4, 5, 6, 6, 6, 6],   h = T / 6,
// hence 6 intervals of duration h. On interval i (0..5) with normalised time s = t/h − i in [0, 1]
// the spline depends on the 4 control points p_i..p_{i+3} only (appendix B.1):
//     q(s) = Σ_{k=0..3} p_{i+k} N_ik(s),    N_ik cubic in s (interval_basis(i)),
//     q̇ = q'(s)/h,   q̈ = q''(s)/h²,   jerk = q'''(s)/h³      (' = d/ds).
// So the Taylor coefficients of q on an interval are linear in its 4 control points, and q̇, q̈, jerk
// depend on the phase duration through h^-1, h^-2, h^-3 only.
//
// Phases are joined C²: the first 3 control points of phase k+1 are computed from the last 3 of
// phase k so that q, q̇, q̈ agree at the transition, whatever the two durations (continuity_map).
//
// Limits (appendix B.2–B.3): the spline lies in the convex hull of its control points, so position
// limits are bounds on control points (eq. .10); q̇ is a quadratic B-spline with control points
// r_j = 3 / (u_{j+4} − u_{j+1}) (p_{j+1} − p_j) (eq. .11–.12), so velocity limits are the linear
// constraints v_min T/6 ≤ w_j (p_{j+1} − p_j) ≤ v_max T/6 with w_j = 3 h / (u_{j+4} − u_{j+1})
// (eq. .13; linear jointly in the control points and T).
#pragma once

#include <array>
#include <vector>

#include <Eigen/Core>

namespace mcpc::planner {

inline constexpr int kControlPointsPerPhase = 9;
inline constexpr int kIntervalsPerPhase = 6;
inline constexpr int kSharedControlPoints = 3;  // computed from the previous phase
inline constexpr int kFreeControlPointsAfterFirstPhase =
    kControlPointsPerPhase - kSharedControlPoints;

// Coefficients (c_0..c_3) of a cubic in normalised time s.
using Cubic = Eigen::Vector4d;

// Basis matrix of interval i: row k holds the coefficients of N_ik(s), so for the row vector of
// local control points P = (p_i..p_{i+3}), the coefficients of q(s) are P · interval_basis(i).
const Eigen::Matrix4d& interval_basis(int interval);

// d/ds on coefficient vectors: (D c)_m = (m+1) c_{m+1}.
const Eigen::Matrix4d& cubic_derivative();

// q, q̇, q̈ and jerk on one interval, as exact polynomials in s (physical time units: rad, rad/s,
// rad/s², rad/s³ or m…). Their dependence on the parameters: the local control points enter
// linearly through the basis rows; ∂q̇/∂h = −q̇/h, ∂q̈/∂h = −2 q̈/h, ∂jerk/∂h = −3 jerk/h.
struct SegmentPolynomials {
  Cubic q = Cubic::Zero();
  Cubic dq = Cubic::Zero();
  Cubic ddq = Cubic::Zero();
  Cubic jerk = Cubic::Zero();
};

// `local` = (p_i, .., p_{i+3}); `interval_s` = h = T / 6.
SegmentPolynomials segment(int interval, const Eigen::Vector4d& local, double interval_s);

// Coefficients of d^r q / dt^r (r = 0..3) with respect to the local control points for a given h:
// row k = ∂(coefficients)/∂p_{i+k} = interval_basis(i).row(k) · (Dᵀ)^r / h^r.
Eigen::Matrix4d segment_basis(int interval, int derivative_order, double interval_s);

// Value, first and second s-derivatives of a phase's spline at its start (from p_0..p_2) and at its
// end (from p_6..p_8): constant 3×3 matrices E and F with [q, q', q''](0) = E (p_0, p_1, p_2) and
// [q, q', q''](6 in interval units) = F (p_6, p_7, p_8), derivatives per interval unit.
const Eigen::Matrix3d& phase_start_matrix();
const Eigen::Matrix3d& phase_end_matrix();

// (p'_0, p'_1, p'_2) of the next phase = C (p_6, p_7, p_8) of the previous one, so that q, q̇, q̈
// are continuous: E p' = diag(1, ρ, ρ²) F p with ρ = h'/h = T_next/T_prev. Also ∂C/∂T_prev and
// ∂C/∂T_next.
struct ContinuityMap {
  Eigen::Matrix3d C = Eigen::Matrix3d::Identity();
  Eigen::Matrix3d dC_dT_prev = Eigen::Matrix3d::Zero();
  Eigen::Matrix3d dC_dT_next = Eigen::Matrix3d::Zero();
};
ContinuityMap continuity_map(double T_prev_s, double T_next_s);

// Velocity control points of one phase (eq. .12): r_j = (w_j / h)(p_{j+1} − p_j), j = 0..7, with
// the dimensionless weights w_j = 3 h / (u_{j+4} − u_{j+1}) = 3/1, 3/2, 1, 1, 1, 1, 3/2, 3/1.
const std::array<double, kControlPointsPerPhase - 1>& velocity_weights();
Eigen::Matrix<double, kControlPointsPerPhase - 1, 1> velocity_control_points(
    const Eigen::Matrix<double, kControlPointsPerPhase, 1>& p, double T_s);

// The linear velocity-limit constraints of eq. (.13) for one coordinate and phase, as
// g_j = w_j (p_{j+1} − p_j) − bound · T / 6 (upper: bound = v_max, g ≤ 0; lower: bound = v_min,
// g ≥ 0). Each row touches p_j, p_{j+1} and T: ∂g/∂p_j = −w_j, ∂g/∂p_{j+1} = w_j, ∂g/∂T = −bound/6.
double velocity_constraint(const Eigen::Matrix<double, kControlPointsPerPhase, 1>& p, double T_s,
                           int j, double bound);

// How one control point of a phase depends on the free parameters: p = Σ weight · p[phase][index]
// over `count` sources (the same for every coordinate). A free control point is its own single
// source; a shared one (p_0..p_2 of a phase after the first) is a combination of p_6..p_8 of the
// previous phase whose weights depend on the two phase durations (continuity_map).
struct ControlPointSources {
  struct Source {
    int phase = 0;
    int index = 0;  // 0..8 in that phase, always a free control point
    double weight = 1.0;
    double d_weight_d_T_prev = 0.0;  // ∂weight/∂T of the previous phase (s⁻¹)
    double d_weight_d_T_next = 0.0;  // ∂weight/∂T of this phase
  };
  std::array<Source, kSharedControlPoints> sources{};
  int count = 1;
};

// A multi-phase trajectory of `coordinates` coordinates. Parameters: per phase its duration T_k;
// for phase 0 all 9 control points per coordinate, for every later phase the 6 free control points
// p_3..p_8 (p_0..p_2 come from the previous phase through continuity_map).
class SplineTrajectory {
 public:
  SplineTrajectory(int coordinates, const std::vector<double>& durations_s,
                   const std::vector<Eigen::MatrixXd>& free_control_points);

  int coordinates() const { return coordinates_; }
  int phase_count() const { return static_cast<int>(durations_.size()); }
  double duration(int phase) const { return durations_[static_cast<std::size_t>(phase)]; }
  double interval_duration(int phase) const { return duration(phase) / kIntervalsPerPhase; }
  double start_time(int phase) const { return starts_[static_cast<std::size_t>(phase)]; }
  double total_duration() const { return starts_.back(); }

  // All 9 control points of a phase (coordinates × 9), shared ones included.
  const Eigen::MatrixXd& control_points(int phase) const {
    return points_[static_cast<std::size_t>(phase)];
  }
  // Local control points (coordinates × 4) of interval i of a phase.
  Eigen::MatrixXd local_control_points(int phase, int interval) const {
    return control_points(phase).middleCols(interval, 4);
  }

  // Dependence of control point `index` (0..8) of `phase` on the free parameters; the chain rule
  // from an interval's local control points to the trajectory's variables.
  ControlPointSources control_point_sources(int phase, int index) const;

  // q, q̇, q̈ at absolute time t (clamped to the trajectory), every coordinate.
  void evaluate(double t_s, Eigen::VectorXd& q, Eigen::VectorXd& dq, Eigen::VectorXd& ddq) const;

 private:
  int coordinates_;
  std::vector<double> durations_;
  std::vector<double> starts_;  // phase start times, plus the end
  std::vector<Eigen::MatrixXd> points_;
};

}  // namespace mcpc::planner
