// Rigid-body algorithms, each written once and templated on the scalar S (double, truncated
// Taylor polynomials, derivative types). They read the immutable Model, write into DataTpl<S>
// and allocate nothing.
//
//   forward_kinematics  liRi, liPi, oRi, oPi of every body
//   frame_pose          world pose of a frame (after forward_kinematics)
//   frame_jacobian      6×nv world-aligned Jacobian of a frame origin, rows [linear; angular]
//   center_of_mass      data.com_world
//   rnea                inverse dynamics with a floating or fixed base and external point forces
//   distribute_contact_forces   the analytic contact forces of appendix A (eq. 3.8–3.9)
#pragma once

#include <Eigen/Core>
#include <span>
#include <type_traits>

#include "mcpc/model/data.hpp"
#include "mcpc/model/model.hpp"
#include "mcpc/model/spatial.hpp"

namespace mcpc::model {

template <typename S>
using ConstVectorRef = Eigen::Ref<const VectorX<S>>;
// The same, as a parameter type that does not take part in deducing S (S comes from the Data).
template <typename S>
using ConstVectorRefArg = std::type_identity_t<ConstVectorRef<S>>;

// Pose of every body: oRi = oR_parent · liRi, oPi = oP_parent + oR_parent · liPi, where the joint
// transform is liRi = parent_R_joint · Rot(axis, q) (revolute) or liPi = parent_p_joint +
// parent_R_joint · axis · q (prismatic). The base pose is (base.R, base.p).
template <typename S>
void forward_kinematics(const Model& model, DataTpl<S>& data, const BaseStateTpl<S>& base,
                        const ConstVectorRefArg<S>& q);

// World orientation and origin of a frame, from the last forward_kinematics.
template <typename S>
void frame_pose(const Model& model, const DataTpl<S>& data, int frame, Matrix3<S>& oRf,
                Vector3<S>& oPf);

// World-aligned Jacobian of the frame origin (6 × nv, rows: linear velocity, angular velocity),
// from the last forward_kinematics. `J` must already have that size; it is overwritten.
template <typename S>
void frame_jacobian(const Model& model, const DataTpl<S>& data, int frame, MatrixX<S>& J);

// Joint torques of a wrench on one body, subtracted from data.tau: τ ← τ − J_bᵀ (F; M), with F
// the total force on body `body` and M its moment about the body's origin oPi[body] (world
// coordinates), after forward_kinematics. Joint j, with world axis aⱼ and origin oⱼ, receives
// aⱼ · (M + (o − oⱼ) × F) when revolute, aⱼ · F when prismatic, and only the body's ancestors
// receive anything (the walk of frame_jacobian). Summed over the bodies that carry contact points
// this is Γ = τ₀ − Σᵢ Jᵢᵀ fᵢ (the paper's torques from the distributed contact forces).
template <typename S>
void subtract_wrench_torques(const Model& model, DataTpl<S>& data, int body,
                             const Vector3<S>& force, const Vector3<S>& moment);

// Centre of mass in world coordinates, from the last forward_kinematics; stored in data.com_world.
template <typename S>
const Vector3<S>& center_of_mass(const Model& model, DataTpl<S>& data);

// Recursive Newton–Euler inverse dynamics (Featherstone, RNEA) with gravity model.gravity.
// Computes forward kinematics as well. Outputs:
//   data.tau              joint generalised forces (N·m or N), one per actuated joint
//   data.base_force_world, data.base_moment_world
//                         the wrench the floating base itself would need (force, and moment about
//                         the base origin, world coordinates); zero when the external forces
//                         balance the motion. Unused with a fixed base.
// With a floating base, `base` gives its pose and motion (world coordinates, see BaseStateTpl);
// with a fixed base only its pose is used. `external` are forces on the robot at frame origins.
template <typename S>
void rnea(const Model& model, DataTpl<S>& data, const BaseStateTpl<S>& base,
          const ConstVectorRefArg<S>& q, const ConstVectorRefArg<S>& dq,
          const ConstVectorRefArg<S>& ddq,
          std::type_identity_t<std::span<const PointForceTpl<S>>> external = {});

// One contact point of the distribution: position, contact frame (columns: two tangents and the
// normal, world coordinates), force share σ ≥ 0 of its contact and the tangential weight α ≫ 1.
// σ is the inverse of the paper's weight β (W = diag(βα, βα, β), so W⁻¹ = diag(σ/α, σ/α, σ)): a
// contact with σ = 0 carries no force while the others keep Ω invertible, which is how a contact
// made or broken at a phase boundary starts or ends at zero force without a pole in σ.
template <typename S>
struct ContactPointTpl {
  Vector3<S> p_world = Vector3<S>::Zero();
  Matrix3<S> R_world = Matrix3<S>::Identity();
  S share = S(1.0);
  double alpha = 1000.0;
};
using ContactPoint = ContactPointTpl<double>;

// Contact forces that exactly supply the wrench (force, moment about `reference`) the base needs,
// with the least weighted norm ½ Σ βᵢ (αᵢ ‖Fᵢᵗ‖² + (Fᵢⁿ)²) (paper eq. 3.7–3.9, appendix A):
//   Gᵢ = [Aᵢ; [rᵢ]× Aᵢ], rᵢ = pᵢ − reference, Wᵢ⁻¹ = diag(σᵢ/αᵢ, σᵢ/αᵢ, σᵢ), σᵢ = 1/βᵢ,
//   Ω = Σ Gᵢ Wᵢ⁻¹ Gᵢᵀ (6×6), Ω λ = [force; moment], Fᵢ = Wᵢ⁻¹ Gᵢᵀ λ.
// Ω is solved by LDLᵀ without pivoting (it is symmetric positive definite whenever the contact
// points are not all on one line), so polynomial scalars need no comparisons. Writes Fᵢ in the
// contact frame (tangent x, tangent y, normal) into forces_local, which must have one entry per
// contact. Returns false, writing nothing, when Ω is singular (a double-only check).
template <typename S>
bool distribute_contact_forces(std::type_identity_t<std::span<const ContactPointTpl<S>>> contacts,
                               const Vector3<S>& reference, const Vector3<S>& force,
                               const Vector3<S>& moment,
                               std::type_identity_t<std::span<Vector3<S>>> forces_local);

}  // namespace mcpc::model

#include "mcpc/model/algorithms_impl.hpp"

namespace mcpc::model {
extern template void forward_kinematics<double>(const Model&, Data&, const BaseState&,
                                                const ConstVectorRef<double>&);
extern template void frame_jacobian<double>(const Model&, const Data&, int, Eigen::MatrixXd&);
extern template void rnea<double>(const Model&, Data&, const BaseState&,
                                  const ConstVectorRef<double>&, const ConstVectorRef<double>&,
                                  const ConstVectorRef<double>&, std::span<const PointForce>);
extern template bool distribute_contact_forces<double>(std::span<const ContactPoint>,
                                                       const Eigen::Vector3d&,
                                                       const Eigen::Vector3d&,
                                                       const Eigen::Vector3d&,
                                                       std::span<Eigen::Vector3d>);
}  // namespace mcpc::model
