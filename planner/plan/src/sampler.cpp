#include "mcpc/planner/sampler.hpp"

#include <Eigen/Geometry>
#include <charconv>
#include <cmath>
#include <fstream>
#include <optional>
#include <ostream>
#include <stdexcept>

#include "mcpc/collision/scenario_pairs.hpp"
#include "mcpc/model/algorithms.hpp"
#include "mcpc/planner/base_coordinates.hpp"

namespace mcpc::planner {

PlanSampler::PlanSampler(const Plan& plan, const Scenario& scenario)
    : plan_(&plan),
      scenario_(&scenario),
      trajectory_((check_plan(plan, scenario, "plan of scenario '" + scenario.name + "'"),
                   plan.trajectory())),
      data_(scenario.robot.model) {
  const model::Model& model = scenario.robot.model;
  for (std::size_t k = 0; k < scenario.phases.size(); ++k) {
    PhaseContacts phase;
    const auto& placements = scenario.phases[k].placements;
    for (std::size_t slot = 0; slot < placements.size(); ++slot) {
      const Placement& placement = scenario.placements[static_cast<std::size_t>(placements[slot])];
      const ContactBody& body = scenario.contacts[static_cast<std::size_t>(placement.body)];
      for (std::size_t i = 0; i < body.points.size(); ++i) {
        phase.points.emplace_back();
        phase.forces_local.push_back(Eigen::Vector3d::Zero());
        phase.external.push_back({body.points[i], Eigen::Vector3d::Zero()});
        phase.point_contact.push_back(placement.body);
        phase.point_index.push_back(static_cast<int>(i));
        phase.point_slot.push_back(static_cast<int>(slot));
      }
    }
    phases_.push_back(std::move(phase));
  }
  const int coordinates = scenario.coordinate_count();
  sample_.x = Eigen::VectorXd::Zero(coordinates);
  sample_.dx = Eigen::VectorXd::Zero(coordinates);
  sample_.ddx = Eigen::VectorXd::Zero(coordinates);
  sample_.tau = Eigen::VectorXd::Zero(model.joint_count());
  for (const ContactBody& body : scenario.contacts) {
    ContactSample contact;
    const std::size_t n = body.points.size();
    contact.p_world.assign(n, Eigen::Vector3d::Zero());
    contact.R_world.assign(n, Eigen::Matrix3d::Identity());
    contact.f_local.assign(n, Eigen::Vector3d::Zero());
    contact.f_world.assign(n, Eigen::Vector3d::Zero());
    sample_.contacts.push_back(std::move(contact));
  }
}

const PlanSample& PlanSampler::sample(double t_s) {
  const model::Model& model = scenario_->robot.model;
  const Scenario& scenario = *scenario_;
  const double t = std::clamp(t_s, 0.0, duration());
  // The phase the trajectory evaluates (SplineTrajectory::evaluate: a boundary belongs to the
  // later phase).
  int k = 0;
  while (k + 1 < trajectory_.phase_count() && t >= trajectory_.start_time(k + 1)) ++k;
  PlanSample& out = sample_;
  out.t_s = t;
  out.phase = k;
  out.phase_time_s = t - trajectory_.start_time(k);
  trajectory_.evaluate(t, out.x, out.dx, out.ddx);
  out.base = base_state_from_coordinates<double>(out.x, out.dx, out.ddx);
  Eigen::Quaterniond quaternion(out.base.R);
  if (quaternion.w() < 0.0) quaternion.coeffs() = -quaternion.coeffs();
  out.base_quaternion_wxyz = {quaternion.w(), quaternion.x(), quaternion.y(), quaternion.z()};

  const int n = model.joint_count();
  const auto q = out.x.tail(n), dq = out.dx.tail(n), ddq = out.ddx.tail(n);
  // The base wrench without contacts (and the body poses).
  model::rnea(model, data_, out.base, q, dq, ddq);

  for (std::size_t c = 0; c < scenario.contacts.size(); ++c) {
    const ContactBody& body = scenario.contacts[c];
    ContactSample& contact = out.contacts[c];
    contact.active = false;
    contact.placement = -1;
    contact.share = 0.0;
    contact.friction = 0.0;
    model::frame_pose(model, data_, body.frame, contact.frame_R_world, contact.frame_p_world);
    for (std::size_t i = 0; i < body.points.size(); ++i) {
      model::frame_pose(model, data_, body.points[i], contact.R_world[i], contact.p_world[i]);
      contact.f_local[i].setZero();
      contact.f_world[i].setZero();
    }
  }

  const PlanPhase& plan_phase = plan_->phases[static_cast<std::size_t>(k)];
  const double fraction = std::clamp(out.phase_time_s / plan_phase.duration_s, 0.0, 1.0);
  const auto& placements = scenario.phases[static_cast<std::size_t>(k)].placements;
  for (std::size_t slot = 0; slot < placements.size(); ++slot) {
    const Placement& placement = scenario.placements[static_cast<std::size_t>(placements[slot])];
    ContactSample& contact = out.contacts[static_cast<std::size_t>(placement.body)];
    contact.active = true;
    contact.placement = placements[slot];
    contact.share = plan_phase.share_start[slot] +
                    fraction * (plan_phase.share_end[slot] - plan_phase.share_start[slot]);
    contact.friction = placement.friction;
  }

  PhaseContacts& phase = phases_[static_cast<std::size_t>(k)];
  for (std::size_t i = 0; i < phase.points.size(); ++i) {
    const ContactSample& contact = out.contacts[static_cast<std::size_t>(phase.point_contact[i])];
    const auto point = static_cast<std::size_t>(phase.point_index[i]);
    phase.points[i].p_world = contact.p_world[point];
    phase.points[i].R_world = contact.R_world[point];
    phase.points[i].share = contact.share;
  }
  const Eigen::Vector3d force = data_.base_force_world, moment = data_.base_moment_world;
  out.forces_ok =
      !phase.points.empty() && model::distribute_contact_forces<double>(
                                   phase.points, out.base.p, force, moment, phase.forces_local);
  if (!out.forces_ok) {
    out.tau.setZero();
    return out;
  }
  for (std::size_t i = 0; i < phase.points.size(); ++i) {
    ContactSample& contact = out.contacts[static_cast<std::size_t>(phase.point_contact[i])];
    const auto point = static_cast<std::size_t>(phase.point_index[i]);
    contact.f_local[point] = phase.forces_local[i];
    contact.f_world[point] = phase.points[i].R_world * phase.forces_local[i];
    phase.external[i].f_world = contact.f_world[point];
  }
  model::rnea(model, data_, out.base, q, dq, ddq,
              std::span<const model::PointForce>(phase.external));
  out.tau = data_.tau;
  return out;
}

std::vector<double> sample_times(double duration_s, double rate_hz) {
  if (!(rate_hz > 0.0) || !std::isfinite(rate_hz))
    throw std::invalid_argument("sample rate must be a positive number of Hz");
  std::vector<double> times;
  const auto last = static_cast<long>(std::floor(duration_s * rate_hz + 1e-9));
  times.reserve(static_cast<std::size_t>(last) + 2);
  for (long i = 0; i <= last; ++i) times.push_back(std::min(duration_s, i / rate_hz));
  if (duration_s - times.back() > 1e-9) times.push_back(duration_s);
  return times;
}

std::vector<std::string> sample_csv_columns(const Scenario& scenario) {
  std::vector<std::string> columns = {"t_s", "phase"};
  for (const char* name : {"base_x", "base_y", "base_z", "base_qw", "base_qx", "base_qy", "base_qz",
                           "base_vx", "base_vy", "base_vz", "base_wx", "base_wy", "base_wz",
                           "base_ax", "base_ay", "base_az", "base_dwx", "base_dwy", "base_dwz"})
    columns.emplace_back(name);
  for (const std::string& joint : scenario.robot.model.joint_names())
    for (const char* prefix : {"q_", "v_", "a_", "tau_"}) columns.push_back(prefix + joint);
  for (const ContactBody& body : scenario.contacts) {
    columns.push_back("active_" + body.name);
    for (std::size_t k = 0; k < body.points.size(); ++k) {
      const std::string point = body.name + "_" + std::to_string(k) + "_";
      for (const char* axis : {"x", "y", "z"}) columns.push_back("p_" + point + axis);
      for (const char* axis : {"x", "y", "z"}) columns.push_back("f_" + point + axis);
    }
  }
  // The scenario's collision pairs (closed-form signed distances, m).
  for (const CollisionPair& pair : scenario.collision_pairs)
    columns.push_back("dist_" + pair.link + "_" + pair.other);
  return columns;
}

namespace {

// Shortest decimal form that reads back to the same double.
void put(std::ostream& out, double value) {
  char buffer[32];
  const auto result = std::to_chars(buffer, buffer + sizeof buffer, value);
  out.write(buffer, result.ptr - buffer);
}

}  // namespace

void write_samples_csv(std::ostream& out, const Plan& plan, const Scenario& scenario,
                       double rate_hz) {
  const std::vector<double> times = sample_times(plan.duration(), rate_hz);
  PlanSampler sampler(plan, scenario);
  const std::vector<std::string> columns = sample_csv_columns(scenario);
  for (std::size_t i = 0; i < columns.size(); ++i) out << (i ? "," : "") << columns[i];
  out << "\n";
  const int n = scenario.joint_count();
  std::optional<collision::ScenarioPairs> pairs;
  if (!scenario.collision_pairs.empty()) pairs.emplace(scenario);
  std::vector<double> distances;
  for (const double t : times) {
    const PlanSample& s = sampler.sample(t);
    if (!s.forces_ok)
      throw std::runtime_error("plan of scenario '" + scenario.name +
                               "': singular contact distribution at t = " + std::to_string(t) +
                               " s (phase " + std::to_string(s.phase) + ")");
    const auto comma = [&](double value) {
      out << ',';
      put(out, value);
    };
    put(out, s.t_s);
    out << ',' << s.phase;
    for (int i = 0; i < 3; ++i) comma(s.base.p(i));
    for (int i = 0; i < 4; ++i) comma(s.base_quaternion_wxyz(i));
    for (int i = 0; i < 3; ++i) comma(s.base.v(i));
    for (int i = 0; i < 3; ++i) comma(s.base.w(i));
    for (int i = 0; i < 3; ++i) comma(s.base.a(i));
    for (int i = 0; i < 3; ++i) comma(s.base.dw(i));
    for (int j = 0; j < n; ++j) {
      comma(s.x(6 + j));
      comma(s.dx(6 + j));
      comma(s.ddx(6 + j));
      comma(s.tau(j));
    }
    for (const ContactSample& contact : s.contacts) {
      out << ',' << (contact.active ? 1 : 0);
      for (std::size_t k = 0; k < contact.p_world.size(); ++k) {
        for (int i = 0; i < 3; ++i) comma(contact.p_world[k](i));
        for (int i = 0; i < 3; ++i) comma(contact.f_world[k](i));
      }
    }
    if (pairs) {
      pairs->distances(sampler.data().oRi, sampler.data().oPi, distances);
      for (const double d : distances) comma(d);
    }
    out << '\n';
  }
}

void write_samples_csv(const std::string& path, const Plan& plan, const Scenario& scenario,
                       double rate_hz) {
  std::ofstream out(path);
  if (!out) throw std::runtime_error(path + ": cannot open for writing");
  write_samples_csv(out, plan, scenario, rate_hz);
  if (!out) throw std::runtime_error(path + ": write failed");
}

}  // namespace mcpc::planner
