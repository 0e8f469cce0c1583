#include "mcpc/mpc/tracking_error.hpp"

#include <Eigen/Geometry>
#include <Eigen/LU>
#include <Eigen/QR>
#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>
#include <vector>

#include "mcpc/model/algorithms.hpp"
#include "mcpc/planner/window.hpp"

namespace mcpc::mpc {
namespace {

double truncated_normal(std::mt19937_64& rng, double sigma, double max) {
  if (sigma <= 0.0 || max <= 0.0) return 0.0;
  std::normal_distribution<double> normal(0.0, sigma);
  for (;;) {
    const double x = normal(rng);
    if (std::abs(x) <= max) return x;
  }
}

// The contacts' constraint on a tangent perturbation (δb, δq) of the base (6) and the joints:
// δb = −B⁻¹ Q δq from the anchor sole, C δq = 0 for the other contacts.
struct ContactMap {
  Eigen::MatrixXd base_of_joints;  // −B⁻¹ Q, 6 × joints
  Eigen::MatrixXd null_projector;  // I − Cᵀ (C Cᵀ)⁺ C on the free joints (locked columns zero)
};

ContactMap contact_map(const planner::Scenario& s, int phase, const model::BaseState& base,
                       const Eigen::VectorXd& q) {
  const model::Model& model = s.robot.model;
  model::Data data(model);
  model::forward_kinematics<double>(model, data, base, q);
  const int nv = model.velocity_dimension();
  const int n = nv - 6;
  const auto& placements = s.phases[static_cast<std::size_t>(phase)].placements;
  int anchor = -1;
  for (const int p : placements)
    if (s.contacts[static_cast<std::size_t>(s.placements[static_cast<std::size_t>(p)].body)]
            .planar) {
      anchor = p;
      break;
    }
  if (anchor < 0)
    throw std::invalid_argument("tracking error model: the active contacts of phase " +
                                std::to_string(phase) + " have no sole to derive the base from");
  Eigen::MatrixXd J(6, nv);
  const auto jacobian = [&](int placement) {
    const planner::ContactBody& body = s.contacts[static_cast<std::size_t>(
        s.placements[static_cast<std::size_t>(placement)].body)];
    J.setZero();
    model::frame_jacobian<double>(model, data, body.frame, J);
    for (int j = 0; j < n; ++j)
      if (s.locked[static_cast<std::size_t>(j)]) J.col(6 + j).setZero();
    return body.planar ? Eigen::MatrixXd(J) : Eigen::MatrixXd(J.topRows<3>());
  };
  const Eigen::MatrixXd Ja = jacobian(anchor);
  const Eigen::FullPivLU<Eigen::MatrixXd> B(Ja.leftCols<6>());
  if (!B.isInvertible())
    throw std::invalid_argument("tracking error model: the anchor sole's base block is singular");
  ContactMap map;
  map.base_of_joints = -B.solve(Ja.rightCols(n));
  std::vector<Eigen::MatrixXd> rows;
  for (const int p : placements) {
    if (p == anchor) continue;
    const Eigen::MatrixXd Ji = jacobian(p);
    rows.push_back(Ji.rightCols(n) + Ji.leftCols<6>() * map.base_of_joints);
  }
  const Eigen::MatrixXd Qb = planner::row_space_basis(rows, n);
  map.null_projector = Eigen::MatrixXd::Identity(n, n) - Qb * Qb.transpose();
  return map;
}

}  // namespace

std::vector<JointGroupError> mock_servo_errors() {
  // Measured on the mock robot (tests/mpc/tracking_errors.py over the open-loop runs of the weight
  // shift, the walk and the kick, docs/controller.md): σ the largest RMS of a run, the truncation
  // the largest error of any run. prefix, σ_q, max_q (rad), σ_v, max_v (rad/s).
  return {{"RLEG", 0.0024, 0.0082, 0.034, 0.67},  {"LLEG", 0.0024, 0.0082, 0.034, 0.67},
          {"CHEST", 0.0011, 0.0032, 0.023, 0.49}, {"HEAD", 0.0002, 0.0008, 0.0046, 0.030},
          {"RARM", 0.0028, 0.0127, 0.058, 1.54},  {"LARM", 0.0028, 0.0127, 0.058, 1.54}};
}

ContactSlide stance_slide(const planner::Scenario& s, int phase, const planner::State& state) {
  const model::Model& model = s.robot.model;
  model::Data data(model);
  model::forward_kinematics<double>(model, data, state.base, state.q);
  const int nv = model.velocity_dimension();
  Eigen::VectorXd u(nv);
  u << state.base.v, state.base.w, state.v;
  Eigen::MatrixXd J(6, nv);
  ContactSlide slide;
  for (const int p : s.phases[static_cast<std::size_t>(phase)].placements) {
    const planner::ContactBody& body =
        s.contacts[static_cast<std::size_t>(s.placements[static_cast<std::size_t>(p)].body)];
    J.setZero();
    model::frame_jacobian<double>(model, data, body.frame, J);
    const Eigen::Matrix<double, 6, 1> w = J * u;
    slide.mps = std::max(slide.mps, w.head<3>().norm());
    if (body.planar) slide.rad_s = std::max(slide.rad_s, w.tail<3>().norm());
  }
  return slide;
}

void project_onto_contacts(const planner::Scenario& s, int phase, planner::State& state) {
  // The joints' velocities projected onto the other contacts' constraint, the base's from the
  // anchor; then clamped to the joints' velocity limits.
  const ContactMap at = contact_map(s, phase, state.base, state.q);
  const Eigen::VectorXd joint_v = at.null_projector * state.v;
  const Eigen::Matrix<double, 6, 1> base_v = at.base_of_joints * joint_v;
  state.base.v = base_v.head<3>();
  state.base.w = base_v.tail<3>();
  const model::Model& model = s.robot.model;
  for (int j = 0; j < s.joint_count(); ++j) {
    if (s.locked[static_cast<std::size_t>(j)]) continue;
    const model::JointLimits& lim = model.limits[static_cast<std::size_t>(j)];
    state.v(j) = std::clamp(joint_v(j), -lim.velocity_max, lim.velocity_max);
  }
}

planner::State perturbed_state(const planner::Scenario& s, const planner::PlanSample& sample,
                               const TrackingErrorModel& error, std::mt19937_64& rng) {
  for (const JointGroupError& g : error.groups)
    for (const double x : {g.joint_sigma_rad, g.joint_max_rad, g.velocity_sigma_rad_s,
                           g.velocity_max_rad_s, error.scale})
      if (!std::isfinite(x) || x < 0.0)
        throw std::invalid_argument("tracking error model: the group '" + g.prefix +
                                    "' has a negative or non-finite sigma, truncation or scale");
  planner::State state = planner::state_from_sample(sample);
  const int n = s.joint_count();
  const std::vector<std::string> names = s.robot.model.joint_names();
  Eigen::VectorXd dq = Eigen::VectorXd::Zero(n), dv = Eigen::VectorXd::Zero(n);
  for (int j = 0; j < n; ++j) {
    if (s.locked[static_cast<std::size_t>(j)]) continue;
    const std::string& name = names[static_cast<std::size_t>(j)];
    const auto group = std::find_if(error.groups.begin(), error.groups.end(), [&](const auto& g) {
      return name.compare(0, g.prefix.size(), g.prefix) == 0;
    });
    if (group == error.groups.end()) continue;
    const double k = error.scale;
    dq(j) = truncated_normal(rng, k * group->joint_sigma_rad, k * group->joint_max_rad);
    dv(j) = truncated_normal(rng, k * group->velocity_sigma_rad_s, k * group->velocity_max_rad_s);
  }
  // Positions: linearised at the plan's configuration.
  const ContactMap map = contact_map(s, sample.phase, sample.base, sample.q());
  dq = map.null_projector * dq;
  const Eigen::Matrix<double, 6, 1> db = map.base_of_joints * dq;
  state.base.p += db.head<3>();
  const Eigen::Vector3d dtheta = db.tail<3>();
  if (dtheta.norm() > 0.0)
    state.base.R =
        Eigen::AngleAxisd(dtheta.norm(), dtheta.normalized()).toRotationMatrix() * state.base.R;
  const model::Model& model = s.robot.model;
  // The locked joints stay exact (they may sit on a limit, as half-sitting's arm joints do).
  for (int j = 0; j < n; ++j) {
    if (s.locked[static_cast<std::size_t>(j)]) continue;
    const model::JointLimits& lim = model.limits[static_cast<std::size_t>(j)];
    state.q(j) = std::clamp(state.q(j) + dq(j), lim.position_min + 1e-6, lim.position_max - 1e-6);
  }
  // Velocities: at the perturbed configuration, so the soles do not slide at all.
  state.v += dv;
  project_onto_contacts(s, sample.phase, state);
  // Measured accelerations are noisy and a window takes the executing plan's: none given.
  state.has_accelerations = false;
  return state;
}

}  // namespace mcpc::mpc
