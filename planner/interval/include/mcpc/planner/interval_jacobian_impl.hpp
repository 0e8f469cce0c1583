// Implementation of interval_jacobian.hpp (included from there).
#pragma once

#include <algorithm>
#include <array>
#include <cmath>

#include "mcpc/model/polynomial.hpp"

namespace mcpc::planner {

namespace detail {
// The truncated product by b as a matrix on the other factor's coefficients:
// (p b)_m = Σ_{i≤m} b_{m−i} p_i.
template <int N>
Eigen::Matrix<double, N + 1, N + 1> product_matrix(const taylor::Taylor<double, N>& b) {
  Eigen::Matrix<double, N + 1, N + 1> product = Eigen::Matrix<double, N + 1, N + 1>::Zero();
  for (int m = 0; m <= N; ++m)
    for (int i = 0; i <= m; ++i) product(m, i) = b[m - i];
  return product;
}
}  // namespace detail

template <int N, int K>
IntervalEvaluator<N, K>::IntervalEvaluator(const model::Model& model,
                                           const std::vector<ContactSurfacePoints>& surfaces,
                                           TaylorExpansion expansion)
    : coordinates_(kBaseCoordinates + model.joint_count()),
      surfaces_(static_cast<int>(surfaces.size())),
      centre_(expansion_centre(expansion)),
      // p(s) = p̃(s − c): the σ-series shifted by −c.
      to_s_(taylor::shift_matrix<N>(-centre_)),
      to_rho_(taylor::monomial_to_bernstein<N>().transpose() * to_s_),
      model_(&model),
      joints_(model.joint_count()),
      values_(model, surfaces),
      reference_(model, surfaces),
      x_ref_(coordinates_),
      dx_ref_(coordinates_),
      ddx_ref_(coordinates_),
      beta_ref_(surfaces.size()),
      sigma_coefficients_(values_.output_count(), N + 1),
      x_(coordinates_),
      dx_(coordinates_),
      ddx_(coordinates_),
      beta_(surfaces.size()),
      x_d_(coordinates_),
      dx_d_(coordinates_),
      ddx_d_(coordinates_),
      beta_d_(surfaces.size()),
      partials_(Eigen::MatrixXd::Zero(3 * (N + 1), values_.output_count() * coordinates_)),
      beta_partials_(Eigen::MatrixXd::Zero(N + 1, values_.output_count() * surfaces_)),
      duration_rho_(N + 1, 2 * (N + 1) * coordinates_),
      by_point_(4 * (N + 1), values_.output_count() * coordinates_),
      derivatives_(model) {
  static_assert(N >= 3, "the cubic segments need Taylor order N >= 3 to be represented exactly");
  derive_dependence(model, surfaces);
  schedule_directions();
  // The contact points as IntervalDynamicsTpl orders them (surface order), grouped by body.
  for (std::size_t surface = 0; surface < surfaces.size(); ++surface)
    for (int frame : surfaces[surface].frames) {
      point_frames_.push_back(frame);
      point_surfaces_.push_back(static_cast<int>(surface));
    }
  std::vector<bool> on_chain(model.bodies.size(), false);
  for (const int frame : point_frames_) {
    const int body = model.frames[static_cast<std::size_t>(frame)].body;
    const auto found = std::find(group_bodies_.begin(), group_bodies_.end(), body);
    point_groups_.push_back(static_cast<int>(found - group_bodies_.begin()));
    if (found == group_bodies_.end()) group_bodies_.push_back(body);
    for (int b = body; b >= 0; b = model.bodies[static_cast<std::size_t>(b)].parent)
      on_chain[static_cast<std::size_t>(b)] = true;
  }
  on_chain_.assign(static_cast<std::size_t>(joints_), false);
  for (std::size_t b = 1; b < on_chain.size(); ++b)
    if (on_chain[b]) {
      contact_chain_.push_back(static_cast<int>(b));
      on_chain_[b - 1] = true;
    }
  contact_dg_.resize(model, point_frames_.size(), surfaces_);
  contact_d6_.resize(model, point_frames_.size(), surfaces_);
  for (std::size_t i = 0; i < point_frames_.size(); ++i) {
    const double alpha = surfaces[static_cast<std::size_t>(point_surfaces_[i])].alpha;
    contact_dg_.contacts[i].alpha = alpha;
    contact_d6_.contacts[i].alpha = alpha;
  }
  // Geometry: the base orientation, the contact chains' joints, β.
  for (int c = 3; c < kBaseCoordinates; ++c) geometry_directions_.push_back(c);
  for (const int b : contact_chain_) geometry_directions_.push_back(kBaseCoordinates + b - 1);
  for (int s = 0; s < surfaces_; ++s) geometry_directions_.push_back(3 * coordinates_ + s);
  for (int m = 0; m <= N; ++m) {
    wrench_partials_[static_cast<std::size_t>(m)].setZero(3 * coordinates_, 6);
    phi_[static_cast<std::size_t>(m)].setZero(6, output_count());
    phi_wrench_[static_cast<std::size_t>(m)].setZero(3 * coordinates_, output_count());
  }
}

template <int N, int K>
template <typename Dn>
void IntervalEvaluator<N, K>::ContactWorkspace<Dn>::resize(const model::Model& model,
                                                           std::size_t points, int surfaces) {
  R.resize(model.bodies.size());
  p.resize(model.bodies.size());
  contacts.resize(points);
  forces.resize(points);
  forces_world.resize(points);
  torques.resize(model.joint_count());
  x.resize(kBaseCoordinates + model.joint_count());
  beta.resize(static_cast<std::size_t>(surfaces));
}

template <int N, int K>
void IntervalEvaluator<N, K>::schedule_directions() {
  const int nc = coordinates_;
  // Groups of directions that leave the same parts of a pass inactive: (1) the positions x_c with
  // the weights β (the positions activate everything anyway), (2) the velocities ẋ_c (kinematics
  // and contact geometry inactive), (3) the accelerations ẍ_c (the velocity recursion too). The
  // base translation x_0..x_2 is not seeded: every output is invariant to a translation of the
  // base (uniform gravity; the base wrench, the contact distribution and the lever arms use
  // positions relative to the base or to the bodies only), so ∂o/∂x_c = 0 for c < 3 exactly.
  // Each group is cut into chunks of at most K.
  std::vector<std::vector<int>> groups(3);
  for (int c = 3; c < nc; ++c) groups[0].push_back(c);
  for (int s = 0; s < surfaces_; ++s) groups[0].push_back(3 * nc + s);
  for (int c = 0; c < nc; ++c) groups[1].push_back(nc + c);
  for (int c = 0; c < nc; ++c) groups[2].push_back(2 * nc + c);
  schedule_.clear();
  chunk_begin_.assign(1, 0);
  for (const std::vector<int>& group : groups)
    for (std::size_t e = 0; e < group.size(); e += K) {
      for (std::size_t f = e; f < std::min(group.size(), e + K); ++f) schedule_.push_back(group[f]);
      chunk_begin_.push_back(static_cast<int>(schedule_.size()));
    }
}

template <int N, int K>
void IntervalEvaluator<N, K>::derive_dependence(const model::Model& model,
                                                const std::vector<ContactSurfacePoints>& surfaces) {
  const int n = model.joint_count();
  const int bodies = static_cast<int>(model.bodies.size());
  // ancestor(a, b): a is b or one of its ancestors.
  auto ancestor = [&](int a, int b) {
    for (int i = b; i >= 0; i = model.bodies[static_cast<std::size_t>(i)].parent)
      if (i == a) return true;
    return false;
  };
  std::vector<bool> contact_below(static_cast<std::size_t>(bodies), false);
  for (const ContactSurfacePoints& surface : surfaces)
    for (int frame : surface.frames)
      for (int i = model.frames[static_cast<std::size_t>(frame)].body; i >= 0;
           i = model.bodies[static_cast<std::size_t>(i)].parent)
        contact_below[static_cast<std::size_t>(i)] = true;

  dependence_ = DependenceMatrix::Constant(output_count(), parameter_count(), true);
  for (int j = 0; j < n; ++j) {
    const int body = j + 1;
    if (contact_below[static_cast<std::size_t>(body)]) continue;  // coupled through the forces
    for (int s = 0; s < surfaces_; ++s) {
      dependence_(j, beta_start_column(s)) = false;
      dependence_(j, beta_end_column(s)) = false;
    }
    for (int other = 0; other < n; ++other) {
      const int other_body = other + 1;
      const bool related = ancestor(other_body, body) || ancestor(body, other_body);
      if (!related)
        for (int k = 0; k < 4; ++k)
          dependence_(j, control_point_column(kBaseCoordinates + other, k)) = false;
    }
  }
}

template <int N, int K>
void IntervalEvaluator<N, K>::load_inputs(const IntervalParameters& in) {
  const double h = in.phase_s / kIntervalsPerPhase;
  for (int c = 0; c < coordinates_; ++c) {
    const SegmentPolynomials seg = segment(in.interval, in.local.row(c).transpose(), h);
    P q, dq, ddq;
    for (int m = 0; m < 4; ++m) {
      q[m] = seg.q(m);
      dq[m] = seg.dq(m);
      ddq[m] = seg.ddq(m);
    }
    // Series in σ = s − c: q̃(σ) = q(σ + c).
    x_(c) = taylor::shifted(q, centre_);
    dx_(c) = taylor::shifted(dq, centre_);
    ddx_(c) = taylor::shifted(ddq, centre_);
  }
  for (int s = 0; s < surfaces_; ++s) {
    const auto us = static_cast<std::size_t>(s);
    const double slope = (in.beta_end[us] - in.beta_start[us]) / kIntervalsPerPhase;
    beta_[us] = P::variable(in.beta_start[us] + slope * (in.interval + centre_), slope);
  }
}

template <int N, int K>
bool IntervalEvaluator<N, K>::evaluate(const IntervalParameters& in, Eigen::MatrixXd& coefficients,
                                       Eigen::MatrixXd& rho) {
  load_inputs(in);
  if (!values_.evaluate(x_, dx_, ddx_, beta_)) return false;
  coefficients.resize(output_count(), N + 1);
  rho.resize(output_count(), N + 1);
  for (int o = 0; o < output_count(); ++o) {
    const Eigen::Map<const Eigen::Matrix<double, N + 1, 1>> a(
        values_.output(o).coefficients().data());
    coefficients.row(o) = (to_s_ * a).transpose();
    rho.row(o) = (to_rho_ * a).transpose();
  }
  return true;
}

template <int N, int K>
void IntervalEvaluator<N, K>::prepare_maps(const IntervalParameters& in) {
  const int nc = coordinates_;
  const double T = in.phase_s;
  const double h = T / kIntervalsPerPhase;
  const int i = in.interval;
  // N_k, N_k'/h, N_k''/h² of this interval as σ-polynomials, folded with the map to ρ: block
  // (k, r) of basis_rho is to_rho · Π(N_k^(r)), Π(b) being the matrix of the truncated product by b
  // ((p b)_m = Σ_{i≤m} b_{m−i} p_i). The four ρ columns of coordinate c are then one product,
  //   ∂ρ_o/∂p_{c,k} = Σ_r to_rho Π(N_k^(r)) ∂a_o/∂(x, ẋ, ẍ)_c.
  constexpr int M = N + 1;
  for (int r = 0; r < 3; ++r) {
    const Eigen::Matrix4d b = segment_basis(i, r, h);
    for (int k = 0; k < 4; ++k) {
      P poly;
      for (int m = 0; m < 4; ++m) poly[m] = b(k, m);
      basis_rho_.template block<M, M>(k * M, r * M).noalias() =
          to_rho_ * detail::product_matrix(taylor::shifted(poly, centre_));
    }
  }
  // The β weights of eq. (3.7) over the phase: β(s) = β_start (1 − (i+s)/6) + β_end (i+s)/6.
  const P weight_end = P::variable((i + centre_) / kIntervalsPerPhase, 1.0 / kIntervalsPerPhase);
  weight_end_rho_ = to_rho_ * detail::product_matrix(weight_end);
  weight_start_rho_ = to_rho_ * detail::product_matrix(P(1.0 - weight_end));

  // ∂ẋ/∂T = −ẋ/T, ∂ẍ/∂T = −2ẍ/T at fixed control points (normalised time), so
  // ∂a_o/∂T = Σ_c −B_c ẋ_c/T − 2 C_c ẍ_c/T (truncated products): block c of duration_rho_ maps
  // (B_c; C_c) to its share of ∂ρ_o/∂T.
  for (int c = 0; c < nc; ++c) {
    duration_rho_.template middleCols<M>(2 * M * c).noalias() =
        to_rho_ * detail::product_matrix(dx_(c)) * (-1.0 / T);
    duration_rho_.template middleCols<M>(2 * M * c + M).noalias() =
        to_rho_ * detail::product_matrix(ddx_(c)) * (-2.0 / T);
  }
}

template <int N, int K>
void IntervalEvaluator<N, K>::seed_chunk(int chunk) {
  const int nc = coordinates_;
  const int first = chunk_begin_[static_cast<std::size_t>(chunk)];
  const int last = chunk_begin_[static_cast<std::size_t>(chunk) + 1];
  for (int c = 0; c < nc; ++c) {
    x_d_(c) = D(x_(c));
    dx_d_(c) = D(dx_(c));
    ddx_d_(c) = D(ddx_(c));
  }
  for (int s = 0; s < surfaces_; ++s)
    beta_d_[static_cast<std::size_t>(s)] = D(beta_[static_cast<std::size_t>(s)]);
  for (int e = first; e < last; ++e) {
    const int g = schedule_[static_cast<std::size_t>(e)];
    const int slot = e - first;
    if (g < 3 * nc) {
      const int c = g % nc;
      switch (g / nc) {
        case 0:
          x_d_(c) = D::seeded(x_(c), slot);
          break;
        case 1:
          dx_d_(c) = D::seeded(dx_(c), slot);
          break;
        default:
          ddx_d_(c) = D::seeded(ddx_(c), slot);
          break;
      }
    } else {
      const auto s = static_cast<std::size_t>(g - 3 * nc);
      beta_d_[s] = D::seeded(beta_[s], slot);
    }
  }
}

template <int N, int K>
template <typename Output>
void IntervalEvaluator<N, K>::gather_chunk(int chunk, const Output& output) {
  constexpr int M = N + 1;
  const int nc = coordinates_;
  const int first = chunk_begin_[static_cast<std::size_t>(chunk)];
  const int last = chunk_begin_[static_cast<std::size_t>(chunk) + 1];
  // Structural zeros (dependence_) and inactive outputs are written as zeros, so every seeded
  // entry is overwritten in each evaluation.
  for (int o = 0; o < output_count(); ++o) {
    const D& out = output(o);
    for (int e = first; e < last; ++e) {
      const int g = schedule_[static_cast<std::size_t>(e)];
      const int slot = e - first;
      double* partial;
      bool depends;
      if (g < 3 * nc) {
        const int c = g % nc;
        partial = &partials_(g / nc * M, o * nc + c);
        depends = dependence_(o, control_point_column(c, 0));
      } else {
        const int s = g - 3 * nc;
        partial = &beta_partials_(0, o * surfaces_ + s);
        depends = dependence_(o, beta_start_column(s));
      }
      if (out.active() && depends)
        for (int m = 0; m < M; ++m) partial[m] = out.tangent_coefficient(m, slot);
      else
        for (int m = 0; m < M; ++m) partial[m] = 0.0;
    }
  }
}

template <int N, int K>
void IntervalEvaluator<N, K>::assemble(Eigen::MatrixXd& coefficients, Eigen::MatrixXd& rho,
                                       Eigen::MatrixXd& jacobian) {
  constexpr int M = N + 1;
  const int nc = coordinates_;
  coefficients.resize(output_count(), M);
  rho.resize(output_count(), M);
  jacobian.resize(row_count(), parameter_count());
  using Column = Eigen::Matrix<double, M, 1>;
  for (int o = 0; o < output_count(); ++o) {
    // The four ρ columns of every coordinate of this output at once (one product per output keeps
    // Eigen's blocking buffers on the stack: no allocation).
    by_point_.middleCols(o * nc, nc).noalias() = basis_rho_ * partials_.middleCols(o * nc, nc);
    coefficients.row(o) = sigma_coefficients_.row(o) * to_s_.transpose();
    rho.row(o) = sigma_coefficients_.row(o) * to_rho_.transpose();
    Column duration = Column::Zero();
    for (int c = 0; c < nc; ++c) {
      const double* partial = &partials_(0, o * nc + c);
      for (int k = 0; k < 4; ++k)
        jacobian.template block<M, 1>(o * M, control_point_column(c, k)) =
            by_point_.template block<M, 1>(k * M, o * nc + c);
      duration.noalias() += duration_rho_.template middleCols<2 * M>(2 * M * c) *
                            Eigen::Map<const Eigen::Matrix<double, 2 * M, 1>>(partial + M);
    }
    jacobian.template block<M, 1>(o * M, duration_column()) = duration;
    for (int s = 0; s < surfaces_; ++s) {
      const Eigen::Map<const Column> partial(&beta_partials_(0, o * surfaces_ + s));
      jacobian.template block<M, 1>(o * M, beta_start_column(s)).noalias() =
          weight_start_rho_ * partial;
      jacobian.template block<M, 1>(o * M, beta_end_column(s)).noalias() =
          weight_end_rho_ * partial;
    }
  }
}

template <int N, int K>
bool IntervalEvaluator<N, K>::evaluate_with_jacobian_forward_mode(const IntervalParameters& in,
                                                                  Eigen::MatrixXd& coefficients,
                                                                  Eigen::MatrixXd& rho,
                                                                  Eigen::MatrixXd& jacobian) {
  if (!duals_) {
    std::vector<ContactSurfacePoints> surfaces;
    for (int s = 0; s < surfaces_; ++s) {
      ContactSurfacePoints surface;
      for (std::size_t i = 0; i < point_frames_.size(); ++i)
        if (point_surfaces_[i] == s) {
          surface.frames.push_back(point_frames_[i]);
          surface.alpha = contact_dg_.contacts[i].alpha;
        }
      surfaces.push_back(surface);
    }
    duals_ = std::make_unique<IntervalDynamicsTpl<D>>(*model_, surfaces);
  }
  load_inputs(in);
  prepare_maps(in);
  // Directions g (0..nc−1: x_c, nc..2nc−1: ẋ_c, 2nc..3nc−1: ẍ_c, then β per surface) in the chunk
  // order of schedule_directions().
  const int chunk_count = static_cast<int>(chunk_begin_.size()) - 1;
  for (int chunk = 0; chunk < chunk_count; ++chunk) {
    seed_chunk(chunk);
    if (!duals_->evaluate(x_d_, dx_d_, ddx_d_, beta_d_)) return false;
    if (chunk == 0)
      for (int o = 0; o < output_count(); ++o)
        for (int m = 0; m <= N; ++m) sigma_coefficients_(o, m) = duals_->output(o).value()[m];
    gather_chunk(chunk, [this](int o) -> const D& { return duals_->output(o); });
  }
  assemble(coefficients, rho, jacobian);
  return true;
}

template <int N, int K>
template <typename Dn>
bool IntervalEvaluator<N, K>::contact_pass(ContactWorkspace<Dn>& w, const model::Vector3<Dn>& force,
                                           const model::Vector3<Dn>& moment) {
  using V3 = model::Vector3<Dn>;
  const model::Model& model = *model_;
  // Base pose, R = Rz(yaw) Ry(pitch) Rx(roll) (base_state_from_coordinates without its motion).
  {
    using std::cos;
    using std::sin;
    const Dn cr = cos(w.x(3)), sr = sin(w.x(3));
    const Dn cp = cos(w.x(4)), sp = sin(w.x(4));
    const Dn cy = cos(w.x(5)), sy = sin(w.x(5));
    model::Matrix3<Dn>& R = w.R[0];
    const Dn cy_sp = cy * sp, sy_sp = sy * sp;
    R(0, 0) = cy * cp;
    R(0, 1) = cy_sp * sr - sy * cr;
    R(0, 2) = cy_sp * cr + sy * sr;
    R(1, 0) = sy * cp;
    R(1, 1) = sy_sp * sr + cy * cr;
    R(1, 2) = sy_sp * cr - cy * sr;
    R(2, 0) = -sp;
    R(2, 1) = cp * sr;
    R(2, 2) = cp * cr;
    for (int k = 0; k < 3; ++k) w.p[0](k) = w.x(k);
  }
  for (const int b : contact_chain_) {
    const model::Body& body = model.bodies[static_cast<std::size_t>(b)];
    const auto parent = static_cast<std::size_t>(body.parent);
    model::Matrix3<Dn> R;
    V3 p;
    model::detail::joint_transform(body, w.x(kBaseCoordinates + b - 1), R, p);
    w.R[static_cast<std::size_t>(b)] = model::detail::times_joint_rotation(body, w.R[parent], R);
    w.p[static_cast<std::size_t>(b)] =
        w.p[parent] + (body.joint_type == model::JointType::revolute
                           ? model::times_constant_vector(w.R[parent], body.parent_p_joint)
                           : model::times(w.R[parent], p));
  }
  for (std::size_t i = 0; i < w.contacts.size(); ++i) {
    const model::Frame& f = model.frames[static_cast<std::size_t>(point_frames_[i])];
    const model::Matrix3<Dn>& R = w.R[static_cast<std::size_t>(f.body)];
    w.contacts[i].R_world = model::times_constant(R, f.body_R_frame);
    w.contacts[i].p_world =
        w.p[static_cast<std::size_t>(f.body)] + model::times_constant_vector(R, f.body_p_frame);
    w.contacts[i].share = w.beta[static_cast<std::size_t>(point_surfaces_[i])];
  }
  if (!model::distribute_contact_forces<Dn>(w.contacts, w.p[0], force, moment, w.forces))
    return false;
  for (std::size_t i = 0; i < w.contacts.size(); ++i)
    w.forces_world[i] = model::times(w.contacts[i].R_world, w.forces[i]);
  // Γ = τ₀ − Σᵢ Jᵢᵀ fᵢ along the contact bodies' ancestors, as IntervalDynamicsTpl::evaluate: with
  // the body origin o, F = Σᵢ fᵢ and M = Σᵢ (pᵢ − o) × fᵢ, joint j receives aⱼ · (M + (o − oⱼ) × F)
  // (revolute) or aⱼ · F (prismatic).
  for (std::size_t g = 0; g < group_bodies_.size(); ++g) {
    const int body_of_points = group_bodies_[g];
    const V3& origin = w.p[static_cast<std::size_t>(body_of_points)];
    V3 F = V3::Zero(), Mo = V3::Zero();
    for (std::size_t i = 0; i < w.contacts.size(); ++i) {
      if (point_groups_[i] != static_cast<int>(g)) continue;
      const V3& f = w.forces_world[i];
      F += f;
      Mo += model::cross<Dn>(V3(w.contacts[i].p_world - origin), f);
    }
    for (int b = body_of_points; b > 0; b = model.bodies[static_cast<std::size_t>(b)].parent) {
      const model::Body& body = model.bodies[static_cast<std::size_t>(b)];
      const model::Matrix3<Dn>& oRb = w.R[static_cast<std::size_t>(b)];
      const V3 axis = body.axis_index >= 0 ? V3(oRb.col(body.axis_index))
                                           : model::times_constant_vector(oRb, body.axis);
      const V3* load = &F;
      V3 lever_moment;
      if (body.joint_type == model::JointType::revolute) {
        lever_moment = Mo;
        if (b != body_of_points)
          lever_moment += model::cross<Dn>(V3(origin - w.p[static_cast<std::size_t>(b)]), F);
        load = &lever_moment;
      }
      w.torques(b - 1) -= axis(0) * (*load)(0) + axis(1) * (*load)(1) + axis(2) * (*load)(2);
    }
  }
  return true;
}

template <int N, int K>
bool IntervalEvaluator<N, K>::linear_partials() {
  constexpr int M = N + 1;
  const int nc = coordinates_;
  const int outputs = output_count();
  // Φ = ∂o/∂D₂ at fixed geometry and τ₀ = 0: D₂'s components seeded.
  ContactWorkspace<D6>& w = contact_d6_;
  for (int c = 0; c < nc; ++c) w.x(c) = D6(x_(c));
  for (int s = 0; s < surfaces_; ++s)
    w.beta[static_cast<std::size_t>(s)] = D6(beta_[static_cast<std::size_t>(s)]);
  for (int j = 0; j < joints_; ++j) w.torques(j) = D6(0.0);
  model::Vector3<D6> force, moment;
  for (int r = 0; r < 3; ++r) {
    force(r) = D6::seeded(derivatives_.base_force(r), r);
    moment(r) = D6::seeded(derivatives_.base_moment(r), 3 + r);
  }
  if (!contact_pass(w, force, moment)) return false;
  for (int o = 0; o < outputs; ++o) {
    const D6& out = w.output(o, joints_);
    for (int m = 0; m < M; ++m)
      for (int r = 0; r < 6; ++r)
        phi_[static_cast<std::size_t>(m)](r, o) =
            out.active() ? out.tangent_coefficient(m, r) : 0.0;
  }
  // ∂D₂/∂(x, ẋ, ẍ) by coefficient, then Φ ∂D₂ as truncated products of the coefficient matrices.
  for (int g = 0; g < 3 * nc; ++g)
    for (int r = 0; r < 6; ++r) {
      const P& d = derivatives_.dwrench(r, g);
      for (int m = 0; m < M; ++m) wrench_partials_[static_cast<std::size_t>(m)](g, r) = d[m];
    }
  for (int m = 0; m < M; ++m) {
    Eigen::MatrixXd& product = phi_wrench_[static_cast<std::size_t>(m)];
    product.noalias() = wrench_partials_[static_cast<std::size_t>(m)] * phi_[0];
    for (int i = 1; i <= m; ++i)
      product.noalias() +=
          wrench_partials_[static_cast<std::size_t>(m - i)] * phi_[static_cast<std::size_t>(i)];
  }
  // Structural zeros (dependence_) are written as zeros, so every entry is overwritten in each
  // evaluation; the base translation x_0..x_2 is invariant (its partials stay zero).
  for (int o = 0; o < outputs; ++o)
    for (int g = 0; g < 3 * nc; ++g) {
      const int kind = g / nc, c = g % nc;
      double* partial = &partials_(kind * M, o * nc + c);
      if (!dependence_(o, control_point_column(c, 0)) || (kind == 0 && c < 3)) {
        for (int m = 0; m < M; ++m) partial[m] = 0.0;
        continue;
      }
      for (int m = 0; m < M; ++m) partial[m] = phi_wrench_[static_cast<std::size_t>(m)](g, o);
      if (o < joints_) {
        const P& d = derivatives_.dtau(o, g);
        for (int m = 0; m < M; ++m) partial[m] += d[m];
      }
    }
  return true;
}

template <int N, int K>
bool IntervalEvaluator<N, K>::geometry_chunk(int chunk) {
  constexpr int M = N + 1;
  const int nc = coordinates_;
  const int count = static_cast<int>(geometry_directions_.size());
  const int first = chunk * G;
  const int last = std::min(count, first + G);
  ContactWorkspace<DG>& w = contact_dg_;
  for (int c = 0; c < nc; ++c) w.x(c) = DG(x_(c));
  for (int s = 0; s < surfaces_; ++s)
    w.beta[static_cast<std::size_t>(s)] = DG(beta_[static_cast<std::size_t>(s)]);
  for (int e = first; e < last; ++e) {
    const int g = geometry_directions_[static_cast<std::size_t>(e)];
    if (g < nc) {
      w.x(g) = DG::seeded(x_(g), e - first);
    } else {
      const auto s = static_cast<std::size_t>(g - 3 * nc);
      w.beta[s] = DG::seeded(beta_[s], e - first);
    }
  }
  // τ₀ and D₂ held fixed (their share is in linear_partials).
  model::Vector3<DG> force, moment;
  for (int r = 0; r < 3; ++r) {
    force(r) = DG(derivatives_.base_force(r));
    moment(r) = DG(derivatives_.base_moment(r));
  }
  for (int j = 0; j < joints_; ++j)
    if (on_chain_[static_cast<std::size_t>(j)]) w.torques(j) = DG(derivatives_.tau(j));
  if (!contact_pass(w, force, moment)) return false;
  for (int o = 0; o < output_count(); ++o) {
    if (o < joints_ && !on_chain_[static_cast<std::size_t>(o)]) continue;  // Γ = τ₀ there
    const DG& out = w.output(o, joints_);
    for (int e = first; e < last; ++e) {
      const int g = geometry_directions_[static_cast<std::size_t>(e)];
      const int slot = e - first;
      if (g < nc) {
        if (!out.active() || !dependence_(o, control_point_column(g, 0))) continue;
        double* partial = &partials_(0, o * nc + g);
        for (int m = 0; m < M; ++m) partial[m] += out.tangent_coefficient(m, slot);
      } else {
        const int s = g - 3 * nc;
        double* partial = &beta_partials_(0, o * surfaces_ + s);
        const bool depends = out.active() && dependence_(o, beta_start_column(s));
        for (int m = 0; m < M; ++m) partial[m] = depends ? out.tangent_coefficient(m, slot) : 0.0;
      }
    }
  }
  return true;
}

template <int N, int K>
bool IntervalEvaluator<N, K>::evaluate_with_jacobian(const IntervalParameters& in,
                                                     Eigen::MatrixXd& coefficients,
                                                     Eigen::MatrixXd& rho,
                                                     Eigen::MatrixXd& jacobian) {
  load_inputs(in);
  // Values: the plain Taylor pass (its RNEA also leaves the body poses for the derivatives).
  if (!values_.evaluate(x_, dx_, ddx_, beta_)) return false;
  for (int o = 0; o < output_count(); ++o)
    for (int m = 0; m <= N; ++m) sigma_coefficients_(o, m) = values_.output(o)[m];
  const auto dq = dx_.tail(joints_), ddq = ddx_.tail(joints_);
  const model::BaseJointsTpl<P> base = base_joints_from_coordinates<P>(x_, dx_, ddx_);
  const model::Vector3<P> origin(x_(0), x_(1), x_(2));
  model::rnea_derivatives(*model_, values_.data(), base, origin, dq, ddq, derivatives_);
  prepare_maps(in);
  if (!linear_partials()) return false;
  const int geometry_chunks = (static_cast<int>(geometry_directions_.size()) + G - 1) / G;
  for (int chunk = 0; chunk < geometry_chunks; ++chunk)
    if (!geometry_chunk(chunk)) return false;
  assemble(coefficients, rho, jacobian);
  return true;
}

template <int N, int K>
bool IntervalEvaluator<N, K>::truncation_margin(const IntervalParameters& in,
                                                const Eigen::MatrixXd& coefficients,
                                                Eigen::VectorXd& margin, double safety) {
  const double h = in.phase_s / kIntervalsPerPhase;
  margin.setZero(output_count());
  for (const double s : margin_check_points(centre_)) {
    for (int c = 0; c < coordinates_; ++c) {
      const SegmentPolynomials seg = segment(in.interval, in.local.row(c).transpose(), h);
      auto at = [s](const Cubic& p) { return model::horner(p, 4, s); };
      x_ref_(c) = at(seg.q);
      dx_ref_(c) = at(seg.dq);
      ddx_ref_(c) = at(seg.ddq);
    }
    for (int j = 0; j < surfaces_; ++j) {
      const auto uj = static_cast<std::size_t>(j);
      const double fraction = (in.interval + s) / kIntervalsPerPhase;
      beta_ref_[uj] = in.beta_start[uj] + (in.beta_end[uj] - in.beta_start[uj]) * fraction;
    }
    if (!reference_.evaluate(x_ref_, dx_ref_, ddx_ref_, beta_ref_)) return false;
    for (int o = 0; o < output_count(); ++o) {
      const double polynomial = model::horner(coefficients.row(o), N + 1, s);
      margin(o) = std::max(margin(o), safety * std::abs(reference_.output(o) - polynomial));
    }
  }
  return true;
}

}  // namespace mcpc::planner
