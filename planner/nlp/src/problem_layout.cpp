#include "problem_layout.hpp"

#include <Eigen/LU>
#include <algorithm>
#include <cmath>
#include <filesystem>
#include <limits>
#include <stdexcept>

#include "mcpc/model/algorithms.hpp"
#include "mcpc/planner/base_coordinates.hpp"
#include "mcpc/planner/initial_guess.hpp"

namespace mcpc::planner::detail {
namespace {

constexpr double kInfinity = 2e19;  // IPOPT's default "no bound"

const char* const kComponentNames[6] = {"x", "y", "z", "roll", "pitch", "yaw"};

}  // namespace

Eigen::VectorXd stance_coordinates(const Scenario& scenario) {
  const int n = scenario.joint_count();
  Eigen::VectorXd x(6 + n);
  const Eigen::Matrix<double, 6, 1> base = initial_base_coordinates(scenario);
  for (int c = 0; c < 6; ++c) x(c) = base(c);
  x.tail(n) = scenario.initial_joints;
  return x;
}

ProblemLayout::ProblemLayout(const Scenario& scenario, const ProblemOptions& options)
    : scenario_(&scenario),
      options_(options),
      coordinates_(scenario.coordinate_count()),
      initial_(scenario.cut.active ? scenario.cut.x : stance_coordinates(scenario)) {
  const int P = phases();
  point_vars_.assign(static_cast<std::size_t>(P * coordinates_ * 9), -1);
  for (int k = 0; k < P; ++k)
    for (int c = 0; c < coordinates_; ++c) {
      if (locked(c)) continue;
      for (int j = kSharedControlPoints; j < kControlPointsPerPhase; ++j)
        point_vars_[static_cast<std::size_t>((k * coordinates_ + c) * 9 + j)] = variables_++;
    }
  for (int k = 0; k < P; ++k) duration_vars_.push_back(variables_++);
  share_vars_.resize(static_cast<std::size_t>(P));
  for (int k = 0; k < P; ++k)
    for (std::size_t a = 0; a < 2 * scenario.phases[static_cast<std::size_t>(k)].placements.size();
         ++a)
      share_vars_[static_cast<std::size_t>(k)].push_back(variables_++);
  free_vars_.assign(6 * scenario.placements.size(), -1);
  for (std::size_t p = 0; p < scenario.placements.size(); ++p)
    for (int e = 0; e < 6; ++e)
      if (!scenario.placements[p].kappa[static_cast<std::size_t>(e)])
        free_vars_[6 * p + static_cast<std::size_t>(e)] = variables_++;
  fresh_.durations.assign(static_cast<std::size_t>(P), 1.0);
  start_active_ = scenario.cut.active;
  fresh_.start.active = start_active_;
  if (start_active_) {
    if (scenario.cut.x.size() != coordinates_ || scenario.cut.dx.size() != coordinates_ ||
        scenario.cut.ddx.size() != coordinates_)
      throw std::invalid_argument("window of scenario '" + scenario.name +
                                  "': the start state needs " + std::to_string(coordinates_) +
                                  " coordinates and derivatives");
    fresh_.start.value = Eigen::MatrixXd::Zero(coordinates_, 3);
    fresh_.start.derivative = Eigen::MatrixXd::Zero(coordinates_, 3);
  }
  fresh_.continuity.resize(static_cast<std::size_t>(P));
  fresh_.points.assign(static_cast<std::size_t>(P), Eigen::MatrixXd::Zero(coordinates_, 9));
  loaded_ = fresh_;
  for (const LayoutRowFamily* family : layout_row_families()) family->add_rows(*this, rows_);
}

void ProblemLayout::load(const double* z, Loaded& into) const {
  const int P = phases();
  for (int k = 0; k < P; ++k) into.durations[static_cast<std::size_t>(k)] = z[duration_vars_[k]];
  if (start_active_) into.start.load(scenario_->cut, into.durations.front());
  for (int k = 1; k < P; ++k)
    into.continuity[static_cast<std::size_t>(k)] =
        continuity_map(into.durations[static_cast<std::size_t>(k - 1)],
                       into.durations[static_cast<std::size_t>(k)]);
  for (int k = 0; k < P; ++k) {
    Eigen::MatrixXd& pts = into.points[static_cast<std::size_t>(k)];
    for (int c = 0; c < coordinates_; ++c)
      for (int j = 0; j < 9; ++j) {
        const int var = point_var(k, c, j);
        if (var >= 0) {
          pts(c, j) = z[var];
        } else if (locked(c)) {
          pts(c, j) = initial_(c);
        } else if (k == 0) {
          pts(c, j) = start_active_ ? into.start.value(c, j) : initial_(c);
        } else {
          const Eigen::Matrix3d& C = into.continuity[static_cast<std::size_t>(k)].C;
          const Eigen::MatrixXd& prev = into.points[static_cast<std::size_t>(k - 1)];
          pts(c, j) = C(j, 0) * prev(c, 6) + C(j, 1) * prev(c, 7) + C(j, 2) * prev(c, 8);
        }
      }
  }
}

double ProblemLayout::share(int phase, int active, bool end, const double* z) const {
  return z[share_var(phase, active, end)];
}

Eigen::Matrix<double, 6, 1> ProblemLayout::placement_pose(int placement, const double* z) const {
  Eigen::Matrix<double, 6, 1> pose =
      scenario_->placements[static_cast<std::size_t>(placement)].target;
  for (int e = 0; e < 6; ++e)
    if (free_var(placement, e) >= 0) pose(e) = z[free_var(placement, e)];
  return pose;
}

PointExpression ProblemLayout::point(int phase, int coordinate, int index) const {
  PointExpression e;
  e.value = loaded_.points[static_cast<std::size_t>(phase)](coordinate, index);
  const int var = point_var(phase, coordinate, index);
  if (var >= 0) {
    e.count = 1;
    e.vars[0] = var;
    e.grads[0] = 1.0;
    return e;
  }
  if (locked(coordinate)) return e;
  if (phase == 0) {
    if (start_active_) {
      e.count = 1;
      e.vars[0] = duration_var(0);
      e.grads[0] = loaded_.start.d_dT(coordinate, index);
    }
    return e;
  }
  const ContinuityMap& map = loaded_.continuity[static_cast<std::size_t>(phase)];
  const Eigen::MatrixXd& prev = loaded_.points[static_cast<std::size_t>(phase - 1)];
  double d_prev = 0.0, d_next = 0.0;
  for (int m = 0; m < 3; ++m) {
    e.vars[static_cast<std::size_t>(m)] = point_var(phase - 1, coordinate, 6 + m);
    e.grads[static_cast<std::size_t>(m)] = map.C(index, m);
    d_prev += map.dC_dT_prev(index, m) * prev(coordinate, 6 + m);
    d_next += map.dC_dT_next(index, m) * prev(coordinate, 6 + m);
  }
  e.vars[3] = duration_var(phase - 1);
  e.grads[3] = d_prev;
  e.vars[4] = duration_var(phase);
  e.grads[4] = d_next;
  e.count = 5;
  return e;
}

std::vector<int> ProblemLayout::point_structure(int phase, int coordinate, int index) const {
  const int var = point_var(phase, coordinate, index);
  if (var >= 0) return {var};
  if (locked(coordinate)) return {};
  if (phase == 0) return start_active_ ? std::vector<int>{duration_var(0)} : std::vector<int>{};
  return {point_var(phase - 1, coordinate, 6), point_var(phase - 1, coordinate, 7),
          point_var(phase - 1, coordinate, 8), duration_var(phase - 1), duration_var(phase)};
}

void ProblemLayout::small_row_values(const double* z, double* g) const {
  for (std::size_t r = 0; r < rows_.size(); ++r) {
    const SmallRow& row = rows_[r];
    g[r] = row.family->value(row, *this, z) * row.scale;
  }
}

void ProblemLayout::small_row_jacobian(const double*, double* values) const {
  double* out = values;
  for (const SmallRow& row : rows_) {
    std::fill(out, out + row.vars.size(), 0.0);
    row.family->jacobian(row, *this, out);
    out += row.vars.size();
  }
}

void ProblemLayout::variable_bounds(double* lower, double* upper) const {
  const Scenario& s = *scenario_;
  const model::Model& model = s.robot.model;
  std::fill(lower, lower + variables_, -kInfinity);
  std::fill(upper, upper + variables_, kInfinity);
  for (int k = 0; k < phases(); ++k) {
    for (int c = 6; c < coordinates_; ++c) {
      const model::JointLimits& lim = model.limits[static_cast<std::size_t>(c - 6)];
      for (int j = 3; j < 9; ++j) {
        const int var = point_var(k, c, j);
        if (var < 0) continue;
        if (std::isfinite(lim.position_min)) lower[var] = lim.position_min;
        if (std::isfinite(lim.position_max)) upper[var] = lim.position_max;
      }
    }
    const Phase& phase = s.phases[static_cast<std::size_t>(k)];
    lower[duration_var(k)] = phase.duration_min_s;
    upper[duration_var(k)] = phase.duration_max_s;
    for (std::size_t a = 0; a < phase.placements.size(); ++a) {
      const int p = phase.placements[a];
      const bool made = s.made_at_start(p, k);
      const bool broken = s.broken_at_end(p, k);
      const int start = share_var(k, static_cast<int>(a), false);
      const int end = share_var(k, static_cast<int>(a), true);
      // A contact that persists through a phase end keeps a share of at least minimum_share
      // there (docs/planner.md: a share near zero puts a pole of the force distribution next to
      // the phase end, where the Taylor polynomials stop converging).
      const double floor =
          std::min(options_.minimum_share, 0.5 / static_cast<double>(phase.placements.size()));
      lower[start] = made ? 0.0 : floor;
      upper[start] = made ? 0.0 : 1.0;
      lower[end] = broken ? 0.0 : floor;
      upper[end] = broken ? 0.0 : 1.0;
    }
  }
  for (std::size_t p = 0; p < s.placements.size(); ++p)
    for (int e = 0; e < 6; ++e) {
      const int var = free_var(static_cast<int>(p), e);
      if (var < 0) continue;
      lower[var] = std::max(lower[var], s.placements[p].free_lower(e));
      upper[var] = std::min(upper[var], s.placements[p].free_upper(e));
    }
}

Eigen::VectorXd ProblemLayout::variables(const TrajectoryGuess& guess) const {
  const Scenario& s = *scenario_;
  if (static_cast<int>(guess.durations_s.size()) != phases() ||
      static_cast<int>(guess.control_points.size()) != phases())
    throw std::invalid_argument(
        "initial guess: one duration and one control-point matrix per "
        "phase expected");
  Eigen::VectorXd z = Eigen::VectorXd::Zero(variables_);
  for (int k = 0; k < phases(); ++k) {
    const Eigen::MatrixXd& pts = guess.control_points[static_cast<std::size_t>(k)];
    if (pts.rows() != coordinates_ || pts.cols() != 9)
      throw std::invalid_argument("initial guess: phase " + std::to_string(k) +
                                  " needs coordinates × 9 control points");
    for (int c = 0; c < coordinates_; ++c)
      for (int j = 3; j < 9; ++j)
        if (point_var(k, c, j) >= 0) z(point_var(k, c, j)) = pts(c, j);
    z(duration_var(k)) = guess.durations_s[static_cast<std::size_t>(k)];
  }
  // Shares: an equal split among the placements that may carry force at each phase end.
  Eigen::VectorXd lower(variables_), upper(variables_);
  variable_bounds(lower.data(), upper.data());
  for (int k = 0; k < phases(); ++k) {
    const std::size_t count = s.phases[static_cast<std::size_t>(k)].placements.size();
    for (int end = 0; end < 2; ++end) {
      int carrying = 0;
      for (std::size_t a = 0; a < count; ++a)
        carrying += upper(share_var(k, static_cast<int>(a), end != 0)) > 0.0;
      for (std::size_t a = 0; a < count; ++a) {
        const int var = share_var(k, static_cast<int>(a), end != 0);
        z(var) = upper(var) > 0.0 ? 1.0 / std::max(1, carrying) : 0.0;
      }
    }
  }
  for (std::size_t p = 0; p < s.placements.size(); ++p)
    for (int e = 0; e < 6; ++e) {
      const int var = free_var(static_cast<int>(p), e);
      if (var < 0) continue;
      z(var) = p < guess.placements.size() ? guess.placements[p](e) : s.placements[p].target(e);
    }
  return z;
}

Eigen::VectorXd ProblemLayout::variables(const Plan& plan) const {
  TrajectoryGuess guess;
  for (const PlanPhase& phase : plan.phases) {
    guess.durations_s.push_back(phase.duration_s);
    guess.control_points.push_back(phase.control_points);
  }
  guess.placements = plan.placements;
  Eigen::VectorXd z = variables(guess);
  for (int k = 0; k < phases() && k < static_cast<int>(plan.phases.size()); ++k) {
    const PlanPhase& phase = plan.phases[static_cast<std::size_t>(k)];
    for (std::size_t a = 0; a < phase.share_start.size() && a < phase.share_end.size(); ++a) {
      z(share_var(k, static_cast<int>(a), false)) = phase.share_start[a];
      z(share_var(k, static_cast<int>(a), true)) = phase.share_end[a];
    }
  }
  return z;
}

Plan ProblemLayout::plan(const double* z) const {
  const Scenario& s = *scenario_;
  Loaded at = fresh_;
  load(z, at);
  Plan plan;
  plan.scenario_name = s.name;
  // Absolute paths: the embedded scenario's relative robot path resolves from any directory.
  plan.scenario_file = std::filesystem::absolute(s.file).lexically_normal().string();
  plan.scenario_text = s.text;
  plan.robot = s.robot.model.name;
  plan.robot_file = std::filesystem::absolute(s.robot.config_path).lexically_normal().string();
  if (!s.robot.config_path.empty()) plan.robot_digest = robot_digest(s.robot);
  plan.discretisation = options_.discretisation;
  plan.taylor_order = options_.taylor_order;
  plan.coordinate_names = coordinate_names(s.robot.model);
  if (s.cut.active) {
    plan.window.active = true;
    plan.window.first_phase = s.cut.first_phase;
    plan.window.phase_count = phases();
    plan.window.start_time_s = s.cut.start_time_s;
    plan.window.elapsed_s = s.cut.elapsed_s;
    plan.window.x = s.cut.x;
    plan.window.dx = s.cut.dx;
    plan.window.ddx = s.cut.ddx;
    plan.window.footstep_region_m = s.cut.footstep_region_m;
  }
  for (int k = 0; k < phases(); ++k) {
    PlanPhase phase;
    phase.duration_s = at.durations[static_cast<std::size_t>(k)];
    phase.control_points = at.points[static_cast<std::size_t>(k)];
    const std::size_t count = s.phases[static_cast<std::size_t>(k)].placements.size();
    for (std::size_t a = 0; a < count; ++a) {
      phase.share_start.push_back(share(k, static_cast<int>(a), false, z));
      phase.share_end.push_back(share(k, static_cast<int>(a), true, z));
    }
    plan.phases.push_back(std::move(phase));
  }
  for (std::size_t p = 0; p < s.placements.size(); ++p)
    plan.placements.push_back(placement_pose(static_cast<int>(p), z));
  return plan;
}

void StartMap::load(const ScenarioCut& cut, double T) {
  // [q, q', q''](0) = E (p_0, p_1, p_2), derivatives per interval unit: q' = h q̇, q'' = h² q̈.
  const Eigen::Matrix3d E_inv = phase_start_matrix().inverse();
  const double h = T / kIntervalsPerPhase;
  for (int c = 0; c < cut.x.size(); ++c) {
    const Eigen::Vector3d d(cut.x(c), h * cut.dx(c), h * h * cut.ddx(c));
    const Eigen::Vector3d dd_dT(0.0, cut.dx(c) / kIntervalsPerPhase,
                                2.0 * h * cut.ddx(c) / kIntervalsPerPhase);
    value.row(c) = (E_inv * d).transpose();
    derivative.row(c) = (E_inv * dd_dT).transpose();
  }
}

const char* component_name(int e) {
  return kComponentNames[e];
}

}  // namespace mcpc::planner::detail
