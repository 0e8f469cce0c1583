// Closed-form derivatives of the floating-base inverse dynamics (Carpentier & Mansard, RSS 2018,
// in the world-aligned formulation), templated on the scalar like the other algorithms:
// ∂τ/∂q, ∂τ/∂q̇, ∂τ/∂q̈ (= M(q), the CRBA) and the same for the base wrench, in one forward and one
// backward sweep and a loop over (joint, ancestor) pairs. No tangents are carried, so on Taylor
// scalars a derivative costs a handful of polynomial products instead of a pass of K-direction
// duals through the whole RNEA.
//
// Spatial vectors are Plücker coordinates at the world origin, world-aligned: a motion is
// (ω; v_O), v_O the velocity of the body point at the world origin; a force is (n_O; f).
//   motion cross  (ω; v) × (ω'; v') = (ω × ω'; ω × v' + v × ω')
//   force cross   (ω; v) ×* (n; f)  = (ω × n + v × f; ω × f)
// Joint k has motion subspace S_k: (a; o × a) for a revolute joint of world axis a through o,
// (0; a) for a prismatic one. The floating base is a chain of six massless virtual joints (its
// coordinates, e.g. x, y, z, yaw, pitch, roll), the last of which carries body 0; the caller gives
// their subspaces and rates (BaseJointsTpl). With λ(k) the parent joint, v_k = v_λ + S_k q̇_k,
// a_k = a_λ + S_k q̈_k − u_k q̇_k (a_0 = −g), and for k ⪯ i (k an ancestor of i or i itself):
//   u_k = S_k × v_λ,   α_k = S_k × a_λ − u_k × v_λ,
//   ∂τ_i/∂q_k  = −(Y_i S_i)·α_k − (C_iᵀ S_i)·u_k,
//   ∂τ_i/∂q̇_k  =  (C_iᵀ S_i)·S_k − 2 (Y_i S_i)·u_k,
//   ∂τ_i/∂q̈_k  =  (Y_i S_i)·S_k,
// and for i ≺ k (i a strict ancestor of k) ∂τ_i/∂(q_k, q̇_k, q̈_k) = S_i·(γ_k, ν_k, Y_k S_k), with
//   γ_k = S_k ×* F_k − Y_k α_k − C_k u_k,   ν_k = C_k S_k − 2 Y_k u_k,
// the derivatives of the subtree force F_k = Σ_{j ⪰ k} f_j (f_j = I_j a_j + v_j ×* I_j v_j). Here
// Y_k = Σ_{j ⪰ k} I_j (composite inertia) and C_k m = Σ_{j ⪰ k} (v_j ×* I_j m − I_j (v_j × m))
// + m ×* H_k with H_k = Σ_{j ⪰ k} I_j v_j. Written out, C_k m = ((B_k − [H_k,ω]×) m_ω;
// −2 H_k,lin × m_ω) with the symmetric B_k = Σ_j ([ω_j]× Ī_j − Ī_j [ω_j]× − h_j v_jᵀ − v_j h_jᵀ
// + 2 (v_j·h_j) 1) (I_j as mass m_j, first moment h_j = m_j c_j and rotational inertia Ī_j about
// the origin): C_k acts on angular parts only. The base wrench is F_0 (for every joint k, virtual
// or not, ∂F_0/∂k = (γ_k, ν_k, Y_k S_k), the virtual joints' subtree being the whole robot),
// reported as force and moment about the base origin p: (F_lin; F_ang − p × F_lin).
//
// Derivation (docs/taylor.md): moving q_k displaces the subtree of k rigidly along S_k, so every
// subtree quantity is transported by S_k ×, except the parent's motion v_λ, a_λ, which does not
// move; the transported part of ∂τ_i cancels (S_i·(S_k ×* F) + (S_k × S_i)·F = 0) and the rest is
// the correction above. The tests compare every entry with forward-mode duals through model::rnea.
#pragma once

#include <array>
#include <vector>

#include <Eigen/Core>

#include "mcpc/model/algorithms.hpp"
#include "mcpc/model/data.hpp"
#include "mcpc/model/model.hpp"
#include "mcpc/model/spatial.hpp"

namespace mcpc::model {

// The six virtual joints of a floating base, parent to child; the last carries body 0. Each has
// its world motion subspace (angular; linear at the world origin), its rate and acceleration, and
// the column of its coordinate in the derivative matrices. `translation` marks the joints that
// translate the base origin (the base wrench's moment is taken about it).
template <typename S>
struct BaseJointsTpl {
  std::array<Vector3<S>, 6> angular, linear;
  std::array<S, 6> dq, ddq;
  std::array<int, 6> coordinate{};
  std::array<bool, 6> translation{};
};

// Results and workspace (allocation-free after construction).
template <typename S>
class RneaDerivativesTpl {
 public:
  // nv: 6 + joint count (the column count of each of the three blocks).
  explicit RneaDerivativesTpl(const Model& model);

  int nv = 0;
  // Columns: kind · nv + coordinate, kind 0: q, 1: q̇, 2: q̈ (coordinates of the base as given by
  // BaseJointsTpl::coordinate, joint j at 6 + j).
  MatrixX<S> dtau;     // joint_count × 3 nv
  MatrixX<S> dwrench;  // 6 × 3 nv: base force (rows 0–2), moment about the base origin (3–5)
  VectorX<S> tau;      // τ (no external forces), as model::rnea
  Vector3<S> base_force, base_moment;  // as model::rnea's data.base_force_world, base_moment_world

  // Per joint (virtual joints first), filled by rnea_derivatives.
  struct Joint {
    int parent = -1;            // joint index, −1 for the first
    int body = -1;              // body carried, −1 for a massless virtual joint
    int column = 0;             // coordinate
    Vector3<S> sa, sl;          // S
    Vector3<S> va, vl, aa, al;  // motion of the joint's body
    Vector3<S> ua, ul, alpha_a, alpha_l;
    // Composite of the subtree.
    double mass = 0.0;
    Vector3<S> h, Ha, Hl, Fa, Fl;
    Matrix3<S> Ibar, B;
    // Y S, (Cᵀ S)_ω, γ, ν.
    Vector3<S> Pa, Pl, Qa, ga, gl, na, nl;
  };
  std::vector<Joint> joints;
};

// From the body poses of a previous forward kinematics (data.oRi, data.oPi: model::rnea or
// forward_kinematics on the same scalar), the base's virtual joints, the base origin p and the
// joint rates and accelerations. Requires a floating base.
template <typename S>
void rnea_derivatives(const Model& model, const DataTpl<S>& kinematics,
                      const BaseJointsTpl<S>& base, const Vector3<S>& base_origin,
                      const ConstVectorRefArg<S>& dq, const ConstVectorRefArg<S>& ddq,
                      RneaDerivativesTpl<S>& out);

}  // namespace mcpc::model

#include "mcpc/model/rnea_derivatives_impl.hpp"
