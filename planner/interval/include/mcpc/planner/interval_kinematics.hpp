// World poses of chosen frames on one time interval as Taylor polynomials, their control points ρ
// and the exact Jacobian of ρ with respect to the interval's local control points: the contact
// frames of the active placements (position and orientation, for the contact constraints) and the
// contact points of swinging bodies (position, for the clearance above the floor).
//
// Outputs per frame: with its orientation, 12 (p_x, p_y, p_z, then R row-major), without, 3 (p).
// Parameters: the IntervalEvaluator's layout (4 per coordinate, then T and the weights), of which
// only the control points matter: poses depend on positions, not on the duration or the forces.
//
// The pointwise partials are closed-form (no derivative scalars): for a frame at p with orientation
// R on a body whose ancestors are the joints j (world axis a_j through o_j),
//   ∂p/∂x_c = e_c (base translation),  ∂p/∂θ = a × (p − p_base), ∂R/∂θ = [a]× R for the base's
//   roll, pitch, yaw with the axes a_x, a_y, a_z of base_coordinates.hpp,
//   ∂p/∂q_j = a_j × (p − o_j), ∂R/∂q_j = [a_j]× R (revolute), ∂p/∂q_j = a_j (prismatic),
// all as Taylor polynomials; the chain to a local control point is the truncated product by the
// interval's basis polynomial N_k and the map to ρ.
#pragma once

#include <algorithm>
#include <array>
#include <cmath>
#include <vector>

#include <Eigen/Core>

#include "mcpc/model/algorithms.hpp"
#include "mcpc/model/data.hpp"
#include "mcpc/model/model.hpp"
#include "mcpc/planner/base_coordinates.hpp"
#include "mcpc/planner/bspline.hpp"
#include "mcpc/planner/interval_jacobian.hpp"
#include "mcpc/taylor/bernstein.hpp"
#include "mcpc/taylor/taylor.hpp"

namespace mcpc::planner {

struct KinematicFrame {
  int frame = 0;             // model frame
  bool orientation = false;  // also the 9 entries of its world orientation
};

template <int N>
class IntervalKinematics {
 public:
  using P = taylor::Taylor<double, N>;
  static constexpr int M = N + 1;
  using DependenceMatrix = Eigen::Matrix<bool, Eigen::Dynamic, Eigen::Dynamic>;

  IntervalKinematics(const model::Model& model, std::vector<KinematicFrame> frames,
                     int surface_count, TaylorExpansion expansion);

  int output_count() const { return outputs_; }
  int parameter_count() const { return 4 * coordinates_ + 1 + 2 * surfaces_; }
  int row_count() const { return outputs_ * M; }
  // First output of frame i (p_x; then p_y, p_z and, with orientation, R row-major).
  int first_output(int i) const { return first_[static_cast<std::size_t>(i)]; }
  const DependenceMatrix& dependence() const { return dependence_; }

  // ρ (outputs × (N+1)) and, when `jacobian` is given, ∂ρ/∂P (row o·(N+1) + m; the columns of
  // the duration and the weights are zero). The local control points of `in` are used.
  void evaluate(const IntervalParameters& in, Eigen::MatrixXd& rho, Eigen::MatrixXd* jacobian);

  // Truncation margin per output (IntervalEvaluator::truncation_margin's method): safety × the
  // largest gap between the polynomial and the double model at the check points. `rho` from
  // evaluate at the same parameters.
  void truncation_margin(const IntervalParameters& in, const Eigen::MatrixXd& rho,
                         Eigen::VectorXd& margin, double safety = 3.0);

 private:
  void load(const IntervalParameters& in);

  const model::Model* model_;
  std::vector<KinematicFrame> frames_;
  std::vector<int> first_;
  int coordinates_;
  int surfaces_;
  int outputs_ = 0;
  double centre_;
  Eigen::Matrix<double, M, M> to_rho_;
  Eigen::Matrix<double, M, M> from_rho_;  // ρ -> s-coefficients
  model::DataTpl<P> data_;
  model::DataTpl<double> reference_;
  model::VectorX<P> x_;
  model::VectorX<P> zero_;  // the base's rates in the pose-only kinematics: zeros, sized once
  std::vector<P> out_;      // output polynomials (σ = s − c)
  std::vector<std::vector<int>> ancestors_;  // per frame: coordinates it depends on
  DependenceMatrix dependence_;
};

// --- implementation ------------------------------------------------------------------------------

template <int N>
IntervalKinematics<N>::IntervalKinematics(const model::Model& model,
                                          std::vector<KinematicFrame> frames, int surface_count,
                                          TaylorExpansion expansion)
    : model_(&model),
      frames_(std::move(frames)),
      coordinates_(kBaseCoordinates + model.joint_count()),
      surfaces_(surface_count),
      centre_(expansion_centre(expansion)),
      to_rho_(taylor::monomial_to_bernstein<N>().transpose() * taylor::shift_matrix<N>(-centre_)),
      data_(model),
      reference_(model),
      x_(coordinates_),
      zero_(model::VectorX<P>::Constant(coordinates_, P(0.0))) {
  from_rho_ = taylor::bernstein_basis_matrix<N>().transpose();
  for (const KinematicFrame& f : frames_) {
    first_.push_back(outputs_);
    outputs_ += f.orientation ? 12 : 3;
  }
  out_.assign(static_cast<std::size_t>(outputs_), P(0.0));
  dependence_ = DependenceMatrix::Constant(outputs_, parameter_count(), false);
  for (std::size_t i = 0; i < frames_.size(); ++i) {
    std::vector<int> coordinates = {0, 1, 2, 3, 4, 5};
    for (int b = model.frames[static_cast<std::size_t>(frames_[i].frame)].body; b > 0;
         b = model.bodies[static_cast<std::size_t>(b)].parent)
      coordinates.push_back(kBaseCoordinates + b - 1);
    std::sort(coordinates.begin(), coordinates.end());
    const int count = frames_[i].orientation ? 12 : 3;
    for (int o = first_[i]; o < first_[i] + count; ++o)
      for (int c : coordinates)
        for (int k = 0; k < 4; ++k) dependence_(o, 4 * c + k) = true;
    ancestors_.push_back(std::move(coordinates));
  }
}

template <int N>
void IntervalKinematics<N>::load(const IntervalParameters& in) {
  const double h = in.phase_s / kIntervalsPerPhase;
  for (int c = 0; c < coordinates_; ++c) {
    const SegmentPolynomials seg = segment(in.interval, in.local.row(c).transpose(), h);
    P q;
    for (int m = 0; m < 4; ++m) q[m] = seg.q(m);
    x_(c) = taylor::shifted(q, centre_);
  }
}

template <int N>
void IntervalKinematics<N>::evaluate(const IntervalParameters& in, Eigen::MatrixXd& rho,
                                     Eigen::MatrixXd* jacobian) {
  using V3 = model::Vector3<P>;
  using M3 = model::Matrix3<P>;
  load(in);
  const model::BaseStateTpl<P> base = base_state_from_coordinates<P>(x_, zero_, zero_);
  const int n = model_->joint_count();
  model::forward_kinematics<P>(*model_, data_, base, x_.tail(n));
  rho.resize(outputs_, M);
  if (jacobian) jacobian->setZero(row_count(), parameter_count());

  // σ-polynomials of the basis functions N_k of this interval, folded with the map to ρ.
  std::array<Eigen::Matrix<double, M, M>, 4> basis_rho;
  if (jacobian) {
    const Eigen::Matrix4d b = segment_basis(in.interval, 0, in.phase_s / kIntervalsPerPhase);
    for (int k = 0; k < 4; ++k) {
      P poly;
      for (int m = 0; m < 4; ++m) poly[m] = b(k, m);
      basis_rho[static_cast<std::size_t>(k)] =
          to_rho_ * detail::product_matrix(taylor::shifted(poly, centre_));
    }
  }
  // The base rotation axes: ω = ψ̇ a_z + θ̇ a_y + φ̇ a_x.
  const P cp = cos(x_(4)), sp = sin(x_(4)), cy = cos(x_(5)), sy = sin(x_(5));
  const std::array<V3, 3> base_axes = {V3(cy * cp, sy * cp, -sp), V3(-sy, cy, P(0.0)),
                                       V3(P(0.0), P(0.0), P(1.0))};

  for (std::size_t i = 0; i < frames_.size(); ++i) {
    M3 R;
    V3 p;
    model::frame_pose<P>(*model_, data_, frames_[i].frame, R, p);
    const int first = first_[i];
    const bool with_R = frames_[i].orientation;
    for (int a = 0; a < 3; ++a) out_[static_cast<std::size_t>(first + a)] = p(a);
    if (with_R)
      for (int a = 0; a < 3; ++a)
        for (int b = 0; b < 3; ++b) out_[static_cast<std::size_t>(first + 3 + 3 * a + b)] = R(a, b);
    const int count = with_R ? 12 : 3;
    for (int o = first; o < first + count; ++o) {
      const Eigen::Map<const Eigen::Matrix<double, M, 1>> a(
          out_[static_cast<std::size_t>(o)].coefficients().data());
      rho.row(o) = (to_rho_ * a).transpose();
    }
    if (!jacobian) continue;
    // Pointwise partials of (p, R) for each coordinate this frame depends on.
    for (int c : ancestors_[i]) {
      std::array<P, 12> d{};
      for (auto& e : d) e = P(0.0);
      if (c < 3) {
        d[static_cast<std::size_t>(c)] = P(1.0);
      } else {
        V3 axis, origin;
        bool revolute = true;
        if (c < kBaseCoordinates) {
          axis = base_axes[static_cast<std::size_t>(c - 3)];
          origin = base.p;
        } else {
          const int body = c - kBaseCoordinates + 1;
          const model::Body& bd = model_->bodies[static_cast<std::size_t>(body)];
          const M3& oRb = data_.oRi[static_cast<std::size_t>(body)];
          axis = model::times_constant_vector(oRb, bd.axis);
          origin = data_.oPi[static_cast<std::size_t>(body)];
          revolute = bd.joint_type == model::JointType::revolute;
        }
        if (revolute) {
          const V3 dp = model::cross<P>(axis, V3(p - origin));
          for (int a = 0; a < 3; ++a) d[static_cast<std::size_t>(a)] = dp(a);
          if (with_R)
            for (int col = 0; col < 3; ++col) {
              const V3 dR = model::cross<P>(axis, V3(R.col(col)));
              for (int a = 0; a < 3; ++a) d[static_cast<std::size_t>(3 + 3 * a + col)] = dR(a);
            }
        } else {
          for (int a = 0; a < 3; ++a) d[static_cast<std::size_t>(a)] = axis(a);
        }
      }
      for (int e = 0; e < count; ++e) {
        const Eigen::Map<const Eigen::Matrix<double, M, 1>> partial(
            d[static_cast<std::size_t>(e)].coefficients().data());
        for (int k = 0; k < 4; ++k)
          jacobian->template block<M, 1>((first + e) * M, 4 * c + k).noalias() =
              basis_rho[static_cast<std::size_t>(k)] * partial;
      }
    }
  }
}

template <int N>
void IntervalKinematics<N>::truncation_margin(const IntervalParameters& in,
                                              const Eigen::MatrixXd& rho, Eigen::VectorXd& margin,
                                              double safety) {
  margin.setZero(outputs_);
  const double h = in.phase_s / kIntervalsPerPhase;
  Eigen::VectorXd x(coordinates_);
  const Eigen::VectorXd zero = Eigen::VectorXd::Zero(coordinates_);
  const int n = model_->joint_count();
  for (const double s : margin_check_points(centre_)) {
    for (int c = 0; c < coordinates_; ++c) {
      const SegmentPolynomials seg = segment(in.interval, in.local.row(c).transpose(), h);
      x(c) = seg.q(0) + s * (seg.q(1) + s * (seg.q(2) + s * seg.q(3)));
    }
    const model::BaseState base = base_state_from_coordinates<double>(x, zero, zero);
    model::forward_kinematics<double>(*model_, reference_, base, x.tail(n));
    for (std::size_t i = 0; i < frames_.size(); ++i) {
      Eigen::Matrix3d R;
      Eigen::Vector3d p;
      model::frame_pose<double>(*model_, reference_, frames_[i].frame, R, p);
      const int first = first_[i];
      const int count = frames_[i].orientation ? 12 : 3;
      for (int e = 0; e < count; ++e) {
        const double truth = e < 3 ? p(e) : R((e - 3) / 3, (e - 3) % 3);
        const Eigen::Matrix<double, M, 1> a = from_rho_ * rho.row(first + e).transpose();
        double polynomial = a(N);
        for (int m = N - 1; m >= 0; --m) polynomial = polynomial * s + a(m);
        margin(first + e) = std::max(margin(first + e), safety * std::abs(truth - polynomial));
      }
    }
  }
}

}  // namespace mcpc::planner
