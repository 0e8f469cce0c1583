// Whole-body dynamics on one time interval, on any scalar: joint torques and contact forces from
// the coordinates and their time derivatives (paper eq. 3.3–3.9, appendix A), through the
// templated model algorithms (no second copy of them).
//
// Coordinates: the 6 floating-base coordinates (x, y, z of the base origin in the world, then
// roll, pitch, yaw with R = Rz(yaw) Ry(pitch) Rx(roll), the URDF convention), then the joints in
// model order. With S = Taylor<double, N> every input and output is the order-N Taylor polynomial
// of the quantity in the interval's normalised time; with S = Dual<Taylor, K> the outputs carry
// their pointwise partial derivatives with respect to K seeded inputs as well.
//
// Steps (allocation-free after construction):
//   1. base pose and motion from the coordinates (base_state_from_coordinates);
//   2. RNEA without contact forces: the base wrench D₂ the contacts must supply;
//   3. contact forces distributing D₂ (eq. 3.8–3.9), with weights β per contact surface, α = 1000;
//   4. joint torques Γ = τ₀ − Σᵢ Jᵢᵀ fᵢ, with τ₀ from step 2 and the contact Jacobians walked along
//      each contact point's ancestors only (the same result as an RNEA with the forces applied —
//      the tests check that — at a fraction of its cost).
#pragma once

#include <algorithm>
#include <span>
#include <vector>

#include <Eigen/Core>

#include "mcpc/model/algorithms.hpp"
#include "mcpc/model/data.hpp"
#include "mcpc/model/model.hpp"
#include "mcpc/planner/base_coordinates.hpp"

namespace mcpc::planner {

// The contact points of one active contact surface (frame indices of the model).
struct ContactSurfacePoints {
  std::vector<int> frames;
  double alpha = 1000.0;  // tangential weight α of appendix A
};

template <typename S>
class IntervalDynamicsTpl {
 public:
  using VectorXs = model::VectorX<S>;

  IntervalDynamicsTpl(const model::Model& model, std::vector<ContactSurfacePoints> surfaces);

  int coordinate_count() const { return kBaseCoordinates + model_->joint_count(); }
  int surface_count() const { return static_cast<int>(surfaces_.size()); }
  int contact_point_count() const { return static_cast<int>(contacts_.size()); }
  // Outputs: the joint torques, then 3 force components (tangent x, tangent y, normal; in the
  // contact frame) per contact point.
  int output_count() const { return model_->joint_count() + 3 * contact_point_count(); }

  // x, dx, ddx: coordinate_count() values each; beta: the force share σ ≥ 0 of each surface (the
  // inverse of the paper's β, model::ContactPointTpl). Returns false
  // when the contact distribution is singular (no contact, or all points on one line).
  bool evaluate(const VectorXs& x, const VectorXs& dx, const VectorXs& ddx,
                std::span<const S> beta);

  const S& output(int k) const {
    const int n = model_->joint_count();
    return k < n ? data_.tau(k) : forces_local_[static_cast<std::size_t>((k - n) / 3)]((k - n) % 3);
  }
  const VectorXs& torques() const { return data_.tau; }
  std::span<const model::Vector3<S>> contact_forces() const { return forces_local_; }
  // Contact points of the last evaluation (world position and frame, β) and their forces in
  // world coordinates, as model::rnea takes them.
  std::span<const model::ContactPointTpl<S>> contact_points() const { return contacts_; }
  std::span<const model::PointForceTpl<S>> contact_forces_world() const { return external_; }
  // The base wrench D₂ left unbalanced by the contact forces: D₂ − Σ (fᵢ; rᵢ × fᵢ) about the base
  // origin (zero up to rounding; a check, computed on request).
  void residual_base_wrench(model::Vector3<S>& force, model::Vector3<S>& moment) const;
  const model::DataTpl<S>& data() const { return data_; }

 private:
  const model::Model* model_;
  std::vector<ContactSurfacePoints> surfaces_;
  model::DataTpl<S> data_;
  std::vector<model::ContactPointTpl<S>> contacts_;  // one per point, surface order
  std::vector<int> point_frames_;                    // frame of each point
  std::vector<int> point_surfaces_;                  // surface of each point
  std::vector<int> point_groups_;                    // index in group_bodies_ of each point
  std::vector<int> group_bodies_;                    // distinct bodies carrying contact points
  std::vector<model::Vector3<S>> forces_local_;      // distributed forces, contact frames
  std::vector<model::PointForceTpl<S>> external_;    // the same in world coordinates
  model::Vector3<S> base_p_;                         // base origin of the last evaluation
};

// --- implementation ------------------------------------------------------------------------------

template <typename S>
IntervalDynamicsTpl<S>::IntervalDynamicsTpl(const model::Model& model,
                                            std::vector<ContactSurfacePoints> surfaces)
    : model_(&model),
      surfaces_(std::move(surfaces)),
      data_(model),
      base_p_(model::Vector3<S>::Zero()) {
  for (std::size_t surface = 0; surface < surfaces_.size(); ++surface)
    for (int frame : surfaces_[surface].frames) {
      point_frames_.push_back(frame);
      point_surfaces_.push_back(static_cast<int>(surface));
    }
  for (const int frame : point_frames_) {
    const int body = model.frames[static_cast<std::size_t>(frame)].body;
    const auto found = std::find(group_bodies_.begin(), group_bodies_.end(), body);
    point_groups_.push_back(static_cast<int>(found - group_bodies_.begin()));
    if (found == group_bodies_.end()) group_bodies_.push_back(body);
  }
  contacts_.resize(point_frames_.size());
  forces_local_.assign(point_frames_.size(), model::Vector3<S>::Zero());
  external_.resize(point_frames_.size());
  for (std::size_t i = 0; i < point_frames_.size(); ++i) {
    contacts_[i].alpha = surfaces_[static_cast<std::size_t>(point_surfaces_[i])].alpha;
    external_[i].frame = point_frames_[i];
  }
}

template <typename S>
bool IntervalDynamicsTpl<S>::evaluate(const VectorXs& x, const VectorXs& dx, const VectorXs& ddx,
                                      std::span<const S> beta) {
  const int n = model_->joint_count();
  const model::BaseStateTpl<S> base = base_state_from_coordinates<S>(x, dx, ddx);
  const auto q = x.tail(n), dq = dx.tail(n), ddq = ddx.tail(n);
  // D₂: the base wrench without contact forces (also computes the body poses).
  model::rnea(*model_, data_, base, q, dq, ddq);
  for (std::size_t i = 0; i < contacts_.size(); ++i) {
    model::frame_pose(*model_, data_, point_frames_[i], contacts_[i].R_world, contacts_[i].p_world);
    contacts_[i].share = beta[static_cast<std::size_t>(point_surfaces_[i])];
  }
  const model::Vector3<S> force = data_.base_force_world, moment = data_.base_moment_world;
  if (!model::distribute_contact_forces<S>(contacts_, base.p, force, moment, forces_local_))
    return false;
  for (std::size_t i = 0; i < contacts_.size(); ++i)
    external_[i].f_world = model::times(contacts_[i].R_world, forces_local_[i]);
  base_p_ = base.p;
  // Γ = τ₀ − Σᵢ Jᵢᵀ fᵢ, the points of one body summed first: with its origin o, F = Σᵢ fᵢ and
  // M = Σᵢ (pᵢ − o) × fᵢ go through model::subtract_wrench_torques.
  for (std::size_t g = 0; g < group_bodies_.size(); ++g) {
    const int body_of_points = group_bodies_[g];
    const model::Vector3<S>& origin = data_.oPi[static_cast<std::size_t>(body_of_points)];
    model::Vector3<S> F = model::Vector3<S>::Zero(), M = model::Vector3<S>::Zero();
    for (std::size_t i = 0; i < contacts_.size(); ++i) {
      if (point_groups_[i] != static_cast<int>(g)) continue;
      const model::Vector3<S>& f = external_[i].f_world;
      F += f;
      M += model::cross<S>(model::Vector3<S>(contacts_[i].p_world - origin), f);
    }
    model::subtract_wrench_torques(*model_, data_, body_of_points, F, M);
  }
  return true;
}

template <typename S>
void IntervalDynamicsTpl<S>::residual_base_wrench(model::Vector3<S>& force,
                                                  model::Vector3<S>& moment) const {
  force = data_.base_force_world;
  moment = data_.base_moment_world;
  for (std::size_t i = 0; i < contacts_.size(); ++i) {
    const model::Vector3<S>& f = external_[i].f_world;
    const model::Vector3<S> r = contacts_[i].p_world - base_p_;
    const model::Vector3<S> m = model::cross<S>(r, f);
    for (int k = 0; k < 3; ++k) {
      force(k) -= f(k);
      moment(k) -= m(k);
    }
  }
}

}  // namespace mcpc::planner
