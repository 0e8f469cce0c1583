// Constraint control points ρ of one interval and their exact Jacobian with respect to the
// interval's parameters (paper eq. 5.2–5.4).
//
// Parameters of an interval: for each coordinate c (6 base + joints) its 4 local control points
// p_{c,0..3}, the phase duration T, and for each contact surface the weights β_start, β_end of its
// linear evolution over the phase. Outputs: the joint torques and the contact-force components
// (IntervalDynamicsTpl). For each output o the order-N Taylor coefficients a_o (normalised time)
// and ρ_o = a_o B⁻¹.
//
// How the Jacobian is obtained, exploiting the structure:
//   * Every output is a pointwise function of (x(s), ẋ(s), ẍ(s), β(s)), so its derivative with
//     respect to a parameter is
//        ∂o/∂p_{c,k}(s) = A_c(s) N_k(s) + B_c(s) N_k'(s)/h + C_c(s) N_k''(s)/h²,
//        ∂o/∂T(s)       = Σ_c −B_c(s) ẋ_c(s)/T − 2 C_c(s) ẍ_c(s)/T,
//        ∂o/∂β_start(s) = G(s) (1 − (i+s)/6),   ∂o/∂β_end(s) = G(s) (i+s)/6,
//     with the pointwise partials A_c = ∂o/∂x_c, B_c = ∂o/∂ẋ_c, C_c = ∂o/∂ẍ_c, G = ∂o/∂β as Taylor
//     polynomials and N_k the interval's cubic basis (bspline.hpp). The truncated products give
//     the exact derivatives of the computed coefficients a_o up to order N.
//   * The pointwise partials come from one pass of the same templated model on Dual<Taylor, K>
//     scalars per chunk of K seeded inputs (3 per coordinate, 1 per surface, less the base
//     translation, to which every output is invariant): 3·36 − 3 + 2 = 107 directions for HRP-2
//     in two-foot contact, instead of 4·36 + 1 + 4 = 149 parameters.
//   * Chunks hold the positions x with the weights β, then the velocities ẋ, then the
//     accelerations ẍ, in coordinate order (i.e. by limb); a quantity that does not depend on the
//     chunk's inputs carries an inactive dual (no tangent arithmetic): a leg's directions cost
//     little in the arms, and ẋ and ẍ chunks leave the kinematics and the contact geometry (Ω and
//     its factorisation) inactive. With K = 36 that is 3 passes.
//   * ρ is linear in a: ∂ρ/∂P = B⁻ᵀ ∂a/∂P. The truncated products by N_k, N_k', N_k'' and the
//     map to ρ are folded into one (4(N+1))×(3(N+1)) matrix per evaluation, so the four ρ columns
//     of a coordinate are one matrix-vector product with its stacked partials (A_c; B_c; C_c).
// The sparsity (which outputs depend on which parameters) is derived once from the kinematic tree
// and the contact set, never from values: a torque depends on its joint's ancestors, its subtree
// and the base, and on everything (through the contact forces) when a contact point is in its
// subtree; contact forces depend on everything.
#pragma once

#include <vector>

#include <Eigen/Core>

#include "mcpc/model/model.hpp"
#include "mcpc/planner/bspline.hpp"
#include "mcpc/taylor/dual.hpp"
#include "mcpc/planner/interval_dynamics.hpp"
#include "mcpc/taylor/bernstein.hpp"
#include "mcpc/taylor/taylor.hpp"

namespace mcpc::planner {

// The parameters of one interval.
struct IntervalParameters {
  int interval = 0;                          // index in its phase, 0..5
  double phase_s = 1.0;                      // phase duration T (the interval lasts h = T/6)
  Eigen::MatrixXd local;                     // coordinates × 4 local control points
  std::vector<double> beta_start, beta_end;  // per contact surface
};

// Where the Taylor series of an interval is expanded: at its start (the paper; exact at s = 0) or
// at its midpoint s = 1/2 (the remainder over [0, 1] is then that of a half-length interval, about
// 2^(N+1) times smaller; docs/taylor.md). Coefficients and ρ are always reported in s ∈ [0, 1].
enum class TaylorExpansion { interval_start, interval_midpoint };

// K: directions per dual pass (chunk); 36 (3 passes on HRP-2) measured fastest
// (tests/bench/bench_taylor.cpp).
template <int N = 5, int K = 36>
class IntervalEvaluator {
 public:
  using P = taylor::Taylor<double, N>;
  using D = ad::Dual<P, K>;
  using DependenceMatrix = Eigen::Matrix<bool, Eigen::Dynamic, Eigen::Dynamic>;

  IntervalEvaluator(const model::Model& model, const std::vector<ContactSurfacePoints>& surfaces,
                    TaylorExpansion expansion = TaylorExpansion::interval_midpoint);

  int coordinate_count() const { return coordinates_; }
  int surface_count() const { return surfaces_; }
  int output_count() const { return values_.output_count(); }
  int parameter_count() const { return 4 * coordinates_ + 1 + 2 * surfaces_; }
  int row_count() const { return output_count() * (N + 1); }
  static int control_point_column(int coordinate, int k) { return 4 * coordinate + k; }
  int duration_column() const { return 4 * coordinates_; }
  int beta_start_column(int surface) const { return 4 * coordinates_ + 1 + 2 * surface; }
  int beta_end_column(int surface) const { return beta_start_column(surface) + 1; }

  // Taylor coefficients of every output (output_count × (N+1), row o = a_o) and their control
  // points ρ (same shape). Returns false when the contact distribution is singular.
  bool evaluate(const IntervalParameters& in, Eigen::MatrixXd& coefficients, Eigen::MatrixXd& rho);

  // The same and ∂ρ/∂P (row_count × parameter_count; row o·(N+1) + m is ρ_{o,m}, columns as
  // above). `jacobian` is resized once and overwritten.
  bool evaluate_with_jacobian(const IntervalParameters& in, Eigen::MatrixXd& coefficients,
                              Eigen::MatrixXd& rho, Eigen::MatrixXd& jacobian);

  // Truncation-error margin per output (docs/taylor.md): the Taylor polynomial is exact at its
  // expansion point c and its remainder grows like (s − c)^(N+1), so the gap to the true model is
  // measured a posteriori with the plain double model at eight check points reaching the far ends
  // of the interval (s = k/8 for k = 1..8 when c = 0, k = 0..8 but 4 when c = 1/2), and
  //     margin_o = safety · max_k |o_true(s_k) − P_o(s_k)|.
  // The planner tightens every limit of output o by margin_o (held constant within a solver
  // iteration; it has no derivative). `coefficients` from evaluate*. Returns false when the
  // double model's contact distribution is singular at a check point.
  bool truncation_margin(const IntervalParameters& in, const Eigen::MatrixXd& coefficients,
                         Eigen::VectorXd& margin, double safety = 3.0);

  // Structural dependence of each output on each parameter (output_count × parameter_count).
  const DependenceMatrix& dependence() const { return dependence_; }
  // Number of structurally non-zero entries of the ρ Jacobian.
  int structural_nonzeros() const { return static_cast<int>(dependence_.count()) * (N + 1); }

 private:
  void load_inputs(const IntervalParameters& in);
  void derive_dependence(const model::Model& model,
                         const std::vector<ContactSurfacePoints>& surfaces);
  void schedule_directions();

  int coordinates_;
  int surfaces_;
  double centre_;                               // expansion point in s: 0 or 1/2
  Eigen::Matrix<double, N + 1, N + 1> to_s_;    // σ-coefficients -> s-coefficients
  Eigen::Matrix<double, N + 1, N + 1> to_rho_;  // σ-coefficients -> ρ (B⁻ᵀ to_s_)
  IntervalDynamicsTpl<P> values_;
  IntervalDynamicsTpl<D> duals_;
  IntervalDynamicsTpl<double> reference_;
  Eigen::VectorXd x_ref_, dx_ref_, ddx_ref_;
  std::vector<double> beta_ref_;
  Eigen::MatrixXd sigma_coefficients_;  // outputs × (N+1), series in σ
  model::VectorX<P> x_, dx_, ddx_;
  std::vector<P> beta_;
  model::VectorX<D> x_d_, dx_d_, ddx_d_;
  std::vector<D> beta_d_;
  // Pointwise partials in σ of output o w.r.t. coordinate c: column o·coordinates + c holds
  // ∂a_o/∂x_c, ∂a_o/∂ẋ_c, ∂a_o/∂ẍ_c (N+1 coefficients each); ∂a_o/∂x_c = 0 for the base
  // translation c < 3 (never seeded). beta_partials_: column o·surfaces + s holds ∂a_o/∂β_s.
  Eigen::MatrixXd partials_;
  Eigen::MatrixXd beta_partials_;
  // Per coordinate c, the (N+1)×(2(N+1)) map from (∂a/∂ẋ_c; ∂a/∂ẍ_c) to the share of ∂ρ/∂T.
  Eigen::Matrix<double, N + 1, Eigen::Dynamic> duration_rho_;
  DependenceMatrix dependence_;
  std::vector<int> schedule_;     // seeded directions in pass order (see schedule_directions)
  std::vector<int> chunk_begin_;  // chunk k seeds schedule_[chunk_begin_[k] .. chunk_begin_[k+1])
};

}  // namespace mcpc::planner

#include "mcpc/planner/interval_jacobian_impl.hpp"
