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
//   * The pointwise partials (evaluate_with_jacobian): every output is Γ = τ₀ − Σ Jᵀf or a
//     contact force f = dist(geometry, β, D₂), with τ₀ and the base wrench D₂ from the RNEA and
//     the geometry the contact points' poses relative to the base (base orientation and the
//     joints of the chains carrying them). So
//        ∂o/∂u = ∂τ₀/∂u + Φ_o ∂D₂/∂u + ∂o/∂u|_{τ₀, D₂ fixed},   Φ = ∂o/∂D₂ (f is linear in D₂),
//     where ∂τ₀/∂(x, ẋ, ẍ) and ∂D₂/∂(x, ẋ, ẍ) are closed-form (model::rnea_derivatives on Taylor
//     scalars, no tangents), Φ comes from one contact pass on Dual<Taylor, 6> seeded in D₂'s six
//     components, and the last term is non-zero only for the geometry directions and β (17 for
//     HRP-2 on both feet): contact passes on Dual<Taylor, 18>, the RNEA not among them. The base
//     translation is never seeded: every output is invariant to it (uniform gravity; positions
//     enter relative to the base or to the bodies only), so ∂o/∂x_c = 0 for c < 3 exactly.
//   * The forward-mode reference (evaluate_with_jacobian_forward_mode, kept for the tests): one
//     pass of the whole IntervalDynamicsTpl on Dual<Taylor, K> scalars per chunk of K seeded
//     inputs (3 per coordinate, 1 per surface, less the base translation: 107 directions for
//     HRP-2, 3 passes with K = 36), positions with β, then velocities, then accelerations; a
//     quantity that does not depend on the chunk's inputs carries an inactive dual.
//   * ρ is linear in a: ∂ρ/∂P = B⁻ᵀ ∂a/∂P. The truncated products by N_k, N_k', N_k'' and the
//     map to ρ are folded into one (4(N+1))×(3(N+1)) matrix per evaluation, so the four ρ columns
//     of a coordinate are one matrix-vector product with its stacked partials (A_c; B_c; C_c).
// The sparsity (which outputs depend on which parameters) is derived once from the kinematic tree
// and the contact set, never from values: a torque depends on its joint's ancestors, its subtree
// and the base, and on everything (through the contact forces) when a contact point is in its
// subtree; contact forces depend on everything.
#pragma once

#include <array>
#include <memory>
#include <vector>

#include <Eigen/Core>

#include "mcpc/model/model.hpp"
#include "mcpc/model/rnea_derivatives.hpp"
#include "mcpc/planner/bspline.hpp"
#include "mcpc/planner/interval_dynamics.hpp"
#include "mcpc/taylor/bernstein.hpp"
#include "mcpc/taylor/dual.hpp"
#include "mcpc/taylor/taylor.hpp"

namespace mcpc::planner {

// The floating base's coordinates (x, y, z, roll, pitch, yaw; R = Rz(yaw) Ry(pitch) Rx(roll)) as
// the chain of virtual joints model::rnea_derivatives takes: translations along e_x, e_y, e_z, then
// yaw about a_z = e_z, pitch about a_y = Rz e_y, roll about a_x = Rz Ry e_x, each through the base
// origin p (S = (a; p × a)); ω = ψ̇ a_z + θ̇ a_y + φ̇ a_x as in base_state_from_coordinates.
template <typename S, typename Vec>
model::BaseJointsTpl<S> base_joints_from_coordinates(const Vec& x, const Vec& dx, const Vec& ddx) {
  using std::cos;
  using std::sin;
  using V3 = model::Vector3<S>;
  const S cp = cos(x(4)), sp = sin(x(4));
  const S cy = cos(x(5)), sy = sin(x(5));
  const V3 p(x(0), x(1), x(2));
  const V3 axes[3] = {V3(S(0.0), S(0.0), S(1.0)), V3(-sy, cy, S(0.0)), V3(cy * cp, sy * cp, -sp)};
  model::BaseJointsTpl<S> base;
  constexpr int rotation_coordinate[3] = {5, 4, 3};
  for (int k = 0; k < 3; ++k) {
    base.angular[k] = V3::Zero();
    base.linear[k] = V3::Zero();
    base.linear[k](k) = S(1.0);
    base.coordinate[k] = k;
    base.translation[k] = true;
    const int r = 3 + k;
    base.angular[r] = axes[k];
    base.linear[r] = model::cross<S>(p, axes[k]);
    base.coordinate[r] = rotation_coordinate[k];
    base.translation[r] = false;
  }
  for (int k = 0; k < 6; ++k) {
    base.dq[k] = dx(base.coordinate[k]);
    base.ddq[k] = ddx(base.coordinate[k]);
  }
  return base;
}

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
// The grid discretisation also expands the last interval of a phase at its end (s = 1), where
// the series is exact, to impose its constraints at the phase's final knot.
enum class TaylorExpansion { interval_start, interval_midpoint, interval_end };

// The expansion point c in s ∈ [0, 1].
constexpr double expansion_centre(TaylorExpansion expansion) {
  return expansion == TaylorExpansion::interval_start      ? 0.0
         : expansion == TaylorExpansion::interval_midpoint ? 0.5
                                                           : 1.0;
}

// The points where the truncation margin is measured: every 1/8 of the interval except c itself.
// The remainder grows like (s − c)^(N+1) away from c, so they reach the far end(s); four missed a
// gap 4.6 times their largest on a random HRP-2 interval at N = 4 (docs/taylor.md).
inline std::array<double, 8> margin_check_points(double centre) {
  std::array<double, 8> points{};
  std::size_t n = 0;
  for (int k = 0; k <= 8 && n < points.size(); ++k)
    if (k != static_cast<int>(centre * 8.0 + 0.5)) points[n++] = k / 8.0;
  return points;
}

// K: directions per dual pass (chunk) of the forward-mode reference path; 36 (3 passes on HRP-2)
// measured fastest for it. The closed-form path does not depend on K.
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
  // above). `jacobian` is resized once and overwritten. The RNEA's derivatives are closed-form
  // (model::rnea_derivatives on Taylor scalars); only the contact-force distribution and the
  // torques' contact term Γ = τ₀ − Σ Jᵀf run on duals, seeded with them.
  bool evaluate_with_jacobian(const IntervalParameters& in, Eigen::MatrixXd& coefficients,
                              Eigen::MatrixXd& rho, Eigen::MatrixXd& jacobian);

  // The reference: the same Jacobian with every pointwise partial from forward-mode duals through
  // the whole IntervalDynamicsTpl (model::rnea included), as before the closed-form derivatives.
  // Slower; for tests and benchmarks. Its dual workspace is created on the first call.
  bool evaluate_with_jacobian_forward_mode(const IntervalParameters& in,
                                           Eigen::MatrixXd& coefficients, Eigen::MatrixXd& rho,
                                           Eigen::MatrixXd& jacobian);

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
  // Builds basis_rho_, the β weight maps and duration_rho_ for this interval (after load_inputs).
  void prepare_maps(const IntervalParameters& in);
  // Seeds the duals of chunk `chunk` (inputs x, ẋ, ẍ, β) as schedule_ says.
  void seed_chunk(int chunk);
  // Writes the chunk's tangents of output `out(o)` into partials_ / beta_partials_.
  template <typename Output>
  void gather_chunk(int chunk, const Output& out);
  // ρ, coefficients and the Jacobian from sigma_coefficients_ and the gathered partials.
  void assemble(Eigen::MatrixXd& coefficients, Eigen::MatrixXd& rho, Eigen::MatrixXd& jacobian);
  // The dual part of the closed-form path: kinematics of the contact bodies' chains from
  // w.x, the contact distribution of the base wrench (force, moment) and the contact term of the
  // torques on those chains, w.torques(j) −= (Jᵀf)_j (w.torques holds τ₀ on entry). Returns false
  // when the distribution is singular.
  template <typename Dn>
  struct ContactWorkspace {
    std::vector<model::Matrix3<Dn>> R;  // body orientations and origins (contact chains only)
    std::vector<model::Vector3<Dn>> p;
    std::vector<model::ContactPointTpl<Dn>> contacts;
    std::vector<model::Vector3<Dn>> forces;  // contact frames
    std::vector<model::Vector3<Dn>> forces_world;
    model::VectorX<Dn> torques;
    model::VectorX<Dn> x;  // coordinates
    std::vector<Dn> beta;
    void resize(const model::Model& model, std::size_t points, int surfaces);
    const Dn& output(int o, int joints) const {
      return o < joints ? torques(o)
                        : forces[static_cast<std::size_t>((o - joints) / 3)]((o - joints) % 3);
    }
  };
  template <typename Dn>
  bool contact_pass(ContactWorkspace<Dn>& w, const model::Vector3<Dn>& force,
                    const model::Vector3<Dn>& moment);
  // The outputs depend on x, ẋ, ẍ, β through τ₀ and the base wrench D₂ (closed form,
  // derivatives_), and through the contact geometry — the poses of the contact points relative to
  // the base, i.e. the base orientation and the joints of the contact chains — and β. D₂ enters
  // linearly at fixed geometry, so ∂o/∂u = ∂τ₀/∂u + Φ_o ∂D₂/∂u + (∂o/∂u at fixed τ₀, D₂) with
  // Φ = ∂o/∂D₂ from one contact pass on Dual<P, 6> seeded in D₂'s six components; the last term is
  // non-zero only for the geometry directions and comes from contact passes on Dual<P, G>.
  // linear_partials writes the first two terms of every x, ẋ, ẍ partial; geometry_chunk adds the
  // third for its directions and writes the β partials.
  bool linear_partials();
  bool geometry_chunk(int chunk);
  int coordinates_;
  int surfaces_;
  double centre_;                               // expansion point in s: 0, 1/2 or 1
  Eigen::Matrix<double, N + 1, N + 1> to_s_;    // σ-coefficients -> s-coefficients
  Eigen::Matrix<double, N + 1, N + 1> to_rho_;  // σ-coefficients -> ρ (B⁻ᵀ to_s_)
  const model::Model* model_;
  int joints_;
  IntervalDynamicsTpl<P> values_;
  std::unique_ptr<IntervalDynamicsTpl<D>> duals_;  // the forward-mode reference, created on use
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
  constexpr static int M_ = N + 1;
  Eigen::Matrix<double, 4 * M_, 3 * M_> basis_rho_;
  Eigen::Matrix<double, M_, M_> weight_start_rho_, weight_end_rho_;
  Eigen::MatrixXd by_point_;  // basis_rho_ · partials_ (4(N+1) × outputs·coordinates)
  // Closed-form path: the RNEA's derivatives, and the dual workspace of the contact part.
  model::RneaDerivativesTpl<P> derivatives_;
  std::vector<int> point_frames_, point_surfaces_, point_groups_, group_bodies_;
  std::vector<int> contact_chain_;  // bodies carrying contact points and their ancestors, sorted
  std::vector<bool> on_chain_;      // per joint: an ancestor of a contact point (Γ ≠ τ₀)
  // G: directions per geometry pass; 3 + 12 + 2 = 17 for HRP-2 on both feet fit one pass of 18.
  static constexpr int G = 18;
  using DG = ad::Dual<P, G>;
  using D6 = ad::Dual<P, 6>;
  ContactWorkspace<DG> contact_dg_;
  ContactWorkspace<D6> contact_d6_;
  std::vector<int> geometry_directions_;  // g as in schedule_ (x_c: c, β_s: 3 nc + s)
  // Coefficient j of ∂D₂/∂(x, ẋ, ẍ) as (3 nc) × 6, Φ's coefficient i as 6 × outputs, and the
  // coefficients m of Φ ∂D₂ as (3 nc) × outputs.
  std::array<Eigen::MatrixXd, N + 1> wrench_partials_, phi_, phi_wrench_;
  std::vector<int> schedule_;     // seeded directions in pass order (see schedule_directions)
  std::vector<int> chunk_begin_;  // chunk k seeds schedule_[chunk_begin_[k] .. chunk_begin_[k+1])
};

}  // namespace mcpc::planner

#include "mcpc/planner/interval_jacobian_impl.hpp"
