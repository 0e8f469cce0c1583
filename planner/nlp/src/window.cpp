#include "mcpc/planner/window.hpp"

#include <Eigen/Cholesky>
#include <Eigen/LU>
#include <Eigen/QR>
#include <algorithm>
#include <cmath>
#include <numbers>
#include <sstream>
#include <stdexcept>

#include "mcpc/model/algorithms.hpp"
#include "mcpc/planner/base_coordinates.hpp"
#include "mcpc/planner/sampler.hpp"
#include "mcpc/planner/window_cut.hpp"

namespace mcpc::planner {
namespace {

std::string seconds(double t) {
  std::ostringstream out;
  out.precision(6);
  out << t << " s";
  return out.str();
}

// Stance coordinates of the locked joints (held at the scenario's initial posture).
void hold_locked(const Scenario& s, Eigen::VectorXd& x, Eigen::VectorXd& dx, Eigen::VectorXd& ddx) {
  for (int j = 0; j < s.joint_count(); ++j)
    if (s.locked[static_cast<std::size_t>(j)]) {
      x(kBaseCoordinates + j) = s.initial_joints(j);
      dx(kBaseCoordinates + j) = 0.0;
      ddx(kBaseCoordinates + j) = 0.0;
    }
}

// Projects the state's velocities onto the active contacts' constraints: J u = 0 for the frame of
// every contact body of `placements` (6 rows for a sole, the 3 linear ones for a point), u = (v,
// ω, q̇) of the floating base and the joints, by the least change of u.
void project_velocities(const Scenario& s, const std::vector<int>& placements, State& state,
                        const WindowOptions& options, Window& window) {
  const model::Model& model = s.robot.model;
  model::Data data(model);
  model::forward_kinematics<double>(model, data, state.base, state.q);
  const int nv = model.velocity_dimension();
  Eigen::VectorXd u(nv);
  u << state.base.v, state.base.w, state.v;
  std::vector<Eigen::MatrixXd> rows;
  Eigen::MatrixXd J(6, nv);
  for (const int p : placements) {
    const ContactBody& body =
        s.contacts[static_cast<std::size_t>(s.placements[static_cast<std::size_t>(p)].body)];
    J.setZero();
    model::frame_jacobian<double>(model, data, body.frame, J);
    const Eigen::VectorXd slide = J * u;
    StateCorrection c;
    c.contact = body.name;
    c.slide_mps = slide.head<3>().norm();
    c.slide_rad_s = body.planar ? slide.tail<3>().norm() : 0.0;
    if (c.slide_mps > options.slide_limit || c.slide_rad_s > options.slide_limit) {
      std::ostringstream message;
      message << "state at t = " << seconds(state.t_s) << ": contact " << body.name
              << " (placement " << s.placements[static_cast<std::size_t>(p)].name << ") slides at "
              << c.slide_mps << " m/s and turns at " << c.slide_rad_s << " rad/s; more than the "
              << options.slide_limit << " a window projects away (WindowOptions::slide_limit)";
      throw std::invalid_argument(message.str());
    }
    c.projected = c.slide_mps > options.slide_kept_mps || c.slide_rad_s > options.slide_kept_rad_s;
    window.corrections.push_back(c);
    rows.push_back(body.planar ? Eigen::MatrixXd(J) : Eigen::MatrixXd(J.topRows<3>()));
  }
  bool any = false;
  for (const StateCorrection& c : window.corrections) any = any || c.projected;
  if (rows.empty() || !any) return;
  // u' = u − Aᵀ (A Aᵀ)⁺ A u = u − Q Qᵀ u, Q a basis of the contact rows' span (rank-revealing: two
  // soles share no rows, but a point contact inside a sole would).
  const Eigen::MatrixXd Q = row_space_basis(rows, nv);
  const Eigen::VectorXd delta = Q * (Q.transpose() * u);
  window.velocity_correction = delta.norm();
  u -= delta;
  state.base.v = u.head<3>();
  state.base.w = u.segment<3>(3);
  state.v = u.tail(nv - 6);
}

// Phase 0's control points over the window's first phase [t0_local, t0_local + T] of the executing
// plan: p_0..p_2 given (the start map at T), p_6..p_8 from the executing plan's position, velocity
// and acceleration at the phase's end (the end map at T), and p_3..p_5 a least-squares fit to its
// positions in between. Matching the end exactly keeps the next phase's shared control points
// (computed from phase 0's end by the continuity maps) where the executing plan has them: a plain
// fit of p_3..p_8 moves that end a little, which moved the next phase's start and slid the stance
// foot of the weight shift's single support by centimetres (a warm start 0.09 infeasible, its
// contact cost 60 against 0.3).
Eigen::MatrixXd fit_first_phase(PlanSampler& sampler, double t0_local, double T,
                                const Eigen::MatrixXd& first_three, int coordinates) {
  const SplineTrajectory basis(9, std::vector<double>{T},
                               std::vector<Eigen::MatrixXd>{Eigen::MatrixXd::Identity(9, 9)});
  const double h = T / kIntervalsPerPhase;
  const Eigen::Matrix3d F_inv = phase_end_matrix().inverse();
  Eigen::MatrixXd points(coordinates, 9);
  points.leftCols<3>() = first_three;
  {
    const PlanSample& end = sampler.sample(t0_local + T);
    for (int c = 0; c < coordinates; ++c)
      points.row(c).tail<3>() =
          (F_inv * Eigen::Vector3d(end.x(c), h * end.dx(c), h * h * end.ddx(c))).transpose();
  }
  constexpr int kSamples = 37;
  Eigen::MatrixXd B(kSamples, 9), Y(kSamples, coordinates);
  Eigen::VectorXd b(9), db(9), ddb(9);
  for (int i = 0; i < kSamples; ++i) {
    const double tau = T * i / (kSamples - 1);
    basis.evaluate(tau, b, db, ddb);
    B.row(i) = b.transpose();
    Y.row(i) = sampler.sample(t0_local + tau).x.transpose();
  }
  const Eigen::MatrixXd rhs = Y - B.leftCols<3>() * first_three.transpose() -
                              B.rightCols<3>() * points.rightCols<3>().transpose();
  points.middleCols<3>(3) = B.middleCols<3>(3).colPivHouseholderQr().solve(rhs).transpose();
  return points;
}

}  // namespace

Eigen::MatrixXd row_space_basis(const std::vector<Eigen::MatrixXd>& blocks, Eigen::Index columns) {
  Eigen::Index count = 0;
  for (const auto& b : blocks) count += b.rows();
  if (count == 0) return Eigen::MatrixXd(columns, 0);
  Eigen::MatrixXd A(count, columns);
  count = 0;
  for (const auto& b : blocks) {
    A.middleRows(count, b.rows()) = b;
    count += b.rows();
  }
  const Eigen::ColPivHouseholderQR<Eigen::MatrixXd> qr(A.transpose());
  return qr.householderQ() * Eigen::MatrixXd::Identity(columns, qr.rank());
}

Window make_window(const Scenario& full, const Plan& executing, const Scenario& executing_scenario,
                   double t_s, const State* state, const WindowOptions& options) {
  if (full.cut.active) throw std::invalid_argument("window: the full scenario is itself a cut");
  if (options.transitions < 1)
    throw std::invalid_argument("window: transitions must be at least 1, got " +
                                std::to_string(options.transitions));
  const double offset = executing.start_time_s();
  const int phase_offset = executing.window.active ? executing.window.first_phase : 0;
  const double local = t_s - offset;
  if (!(local >= 0.0) || local > executing.duration())
    throw std::invalid_argument("window: t = " + seconds(t_s) + " is outside the executing plan (" +
                                seconds(offset) + " to " + seconds(offset + executing.duration()) +
                                ")");
  PlanSampler sampler(executing, executing_scenario);
  const PlanSample& now = sampler.sample(local);
  int ke = now.phase;
  // Time into the executing plan's phase, and into the scenario's (a window's first phase starts
  // elapsed_s into its scenario phase).
  double elapsed_local = now.phase_time_s;
  const double remaining =
      executing.phases[static_cast<std::size_t>(ke)].duration_s - elapsed_local;
  double elapsed =
      elapsed_local + (executing.window.active && ke == 0 ? executing.window.elapsed_s : 0.0);
  const int P = static_cast<int>(full.phases.size());
  Window window;
  window.state_given = state != nullptr;
  double start_local = local;
  if (remaining < kWindowMinimumRemainder) {
    if (phase_offset + ke + 1 >= P || ke + 1 >= static_cast<int>(executing.phases.size()))
      throw std::invalid_argument("window: t = " + seconds(t_s) + " leaves " + seconds(remaining) +
                                  " of the last phase, less than the " +
                                  seconds(kWindowMinimumRemainder) + " a window needs");
    start_local = local + remaining;
    ++ke;
    elapsed = elapsed_local = 0.0;
    window.at_boundary = true;
    window.state_given = false;  // the state predicted along the executing plan
  }
  const PlanSample& start = sampler.sample(start_local);
  // The state at the start, in coordinates; accelerations from the executing plan.
  Eigen::VectorXd x = start.x, dx = start.dx, ddx = start.ddx;
  const int k = phase_offset + ke;
  if (window.state_given) {
    State given = *state;
    if (given.q.size() != full.joint_count())
      throw std::invalid_argument("window: the state has " + std::to_string(given.q.size()) +
                                  " joints, the robot " + std::to_string(full.joint_count()));
    const model::Model& model = full.robot.model;
    const std::vector<std::string> names = model.joint_names();
    for (int j = 0; j < full.joint_count(); ++j) {
      if (full.locked[static_cast<std::size_t>(j)]) continue;
      const model::JointLimits& lim = model.limits[static_cast<std::size_t>(j)];
      const std::string& name = names[static_cast<std::size_t>(j)];
      if (given.q(j) < lim.position_min || given.q(j) > lim.position_max)
        throw std::invalid_argument(
            "state at t = " + seconds(given.t_s) + ": joint " + name + " at " +
            std::to_string(given.q(j)) + " rad is outside its limits [" +
            std::to_string(lim.position_min) + ", " + std::to_string(lim.position_max) + "]");
      if (std::abs(given.v(j)) > lim.velocity_max)
        throw std::invalid_argument("state at t = " + seconds(given.t_s) + ": joint " + name +
                                    " moves at " + std::to_string(given.v(j)) +
                                    " rad/s, beyond its limit " + std::to_string(lim.velocity_max));
    }
    project_velocities(full, full.phases[static_cast<std::size_t>(k)].placements, given, options,
                       window);
    state_coordinates(given, start.x, x, dx);
  }
  hold_locked(full, x, dx, ddx);

  int last = std::min(P - 1, k + options.transitions);
  while (last + 1 < P && full.phases[static_cast<std::size_t>(last + 1)].placements.size() >
                             full.phases[static_cast<std::size_t>(last)].placements.size())
    ++last;
  if (phase_offset + static_cast<int>(executing.phases.size()) <= last)
    throw std::invalid_argument("window: phases " + std::to_string(k) + ".." +
                                std::to_string(last) + " reach beyond the executing plan's last (" +
                                std::to_string(phase_offset + executing.phases.size() - 1) + ")");

  // Placement poses: the executing plan's solved ones; a given state's contacts where it has them.
  std::vector<Eigen::Matrix<double, 6, 1>> poses;
  for (const Placement& p : full.placements) poses.push_back(p.target);
  const auto full_index = [&](int i) {
    return executing_scenario.cut.active
               ? executing_scenario.cut.source_placements[static_cast<std::size_t>(i)]
               : i;
  };
  for (std::size_t i = 0; i < executing.placements.size(); ++i)
    poses[static_cast<std::size_t>(full_index(static_cast<int>(i)))] = executing.placements[i];
  if (window.state_given) {
    const model::Model& model = full.robot.model;
    model::Data data(model);
    const Eigen::VectorXd zero = Eigen::VectorXd::Zero(x.size());
    model::forward_kinematics<double>(model, data,
                                      base_state_from_coordinates<double>(x, zero, zero),
                                      x.tail(full.joint_count()));
    for (const int p : full.phases[static_cast<std::size_t>(k)].placements) {
      const ContactBody& body = full.contacts[static_cast<std::size_t>(
          full.placements[static_cast<std::size_t>(p)].body)];
      Eigen::Matrix3d R;
      Eigen::Vector3d position;
      model::frame_pose(model, data, body.frame, R, position);
      Eigen::Matrix<double, 6, 1>& pose = poses[static_cast<std::size_t>(p)];
      const Eigen::Vector3d rpy = model::rpy_from_matrix(R);
      pose.head<3>() = position;
      for (int e = 0; e < 3; ++e) {
        const double two_pi = 2.0 * std::numbers::pi;
        pose(3 + e) = rpy(e) + two_pi * std::round((pose(3 + e) - rpy(e)) / two_pi);
      }
    }
  }

  CutRequest request;
  request.first_phase = k;
  request.phase_count = last - k + 1;
  request.elapsed_s = elapsed;
  request.start_time_s = offset + start_local;
  request.x = x;
  request.dx = dx;
  request.ddx = ddx;
  request.footstep_region_m = options.footstep_region_m;
  if (!(options.footstep_region_m >= 0.0))
    throw std::invalid_argument("window: the footstep region must be ≥ 0 m, got " +
                                std::to_string(options.footstep_region_m));
  window.scenario = cut_scenario(full, request, poses);
  window.start_time_s = request.start_time_s;
  window.first_phase = k;
  window.phase_count = request.phase_count;

  // The guess: the executing plan's phases, the first fitted to its remainder.
  const Phase& phase0 = window.scenario.phases.front();
  const double T0 =
      std::clamp(executing.phases[static_cast<std::size_t>(ke)].duration_s - elapsed_local,
                 phase0.duration_min_s, phase0.duration_max_s);
  const Eigen::Matrix3d E_inv = phase_start_matrix().inverse();
  const double h = T0 / kIntervalsPerPhase;
  Eigen::MatrixXd first_three(x.size(), 3);
  for (Eigen::Index c = 0; c < x.size(); ++c)
    first_three.row(c) = (E_inv * Eigen::Vector3d(x(c), h * dx(c), h * h * ddx(c))).transpose();
  window.guess.durations_s.push_back(T0);
  window.guess.control_points.push_back(
      fit_first_phase(sampler, start_local, T0, first_three, static_cast<int>(x.size())));
  for (int j = 1; j < window.phase_count; ++j) {
    const PlanPhase& phase = executing.phases[static_cast<std::size_t>(ke + j)];
    window.guess.durations_s.push_back(phase.duration_s);
    window.guess.control_points.push_back(phase.control_points);
  }
  for (std::size_t i = 0; i < window.scenario.placements.size(); ++i)
    window.guess.placements.push_back(
        poses[static_cast<std::size_t>(window.scenario.cut.source_placements[i])]);
  return window;
}

}  // namespace mcpc::planner
