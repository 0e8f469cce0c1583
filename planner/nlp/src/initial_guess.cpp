// The quasi-static initial guess (initial_guess.hpp explains what and why).
#include "mcpc/planner/initial_guess.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <stdexcept>
#include <string>

#include <Eigen/Cholesky>
#include <Eigen/Geometry>

#include "mcpc/model/algorithms.hpp"
#include "mcpc/planner/base_coordinates.hpp"
#include "mcpc/planner/bspline.hpp"

namespace mcpc::planner {
namespace {

using Vector6d = Eigen::Matrix<double, 6, 1>;

constexpr double kPlacementTolerance = 1e-6;  // m and rad, checked after every solve
constexpr double kJointMargin = 0.05;         // rad (or m), kept from every joint limit
constexpr double kSwingLiftExtra_m = 0.03;    // added to the scenario's swing clearance
constexpr int kMaxIterations = 60;
// Weights of the soft tasks (squared residuals in m² or rad²): the swing pose and the CoM are
// followed closely, the posture only fills the null space.
constexpr double kSwingPositionWeight = 10.0;
constexpr double kSwingRotationWeight = 1.0;
constexpr double kComWeight = 10.0;
constexpr double kPostureWeight = 1e-3;
constexpr double kBaseTiltWeight = 1e-2;
// Softening δ of the contact equalities (the equalities as a penalty of weight 1/δ).
constexpr double kEqualitySoftening = 1e-10;

using model::rpy_from_matrix;

// Columns a_x, a_y, a_z (world coordinates): ω = E (roll, pitch, yaw)˙ (base_coordinates.hpp).
Eigen::Matrix3d rpy_rate_matrix(const Eigen::Vector3d& rpy) {
  const double cp = std::cos(rpy(1)), sp = std::sin(rpy(1));
  const double cy = std::cos(rpy(2)), sy = std::sin(rpy(2));
  Eigen::Matrix3d E;
  E.col(0) << cy * cp, sy * cp, -sp;
  E.col(1) << -sy, cy, 0.0;
  E.col(2) << 0.0, 0.0, 1.0;
  return E;
}

Eigen::Vector3d rotation_log(const Eigen::Matrix3d& R) {
  const Eigen::AngleAxisd aa(R);
  return aa.angle() * aa.axis();
}

// d e = −J_r⁻¹(e) ω for e = log(R_target Rᵀ) when R turns at ω (R_err turns at −ω in its own
// frame): J_r⁻¹(e) = I + ½[e]× + (1/θ² − (1 + cos θ)/(2θ sin θ)) [e]×², θ = ‖e‖.
Eigen::Matrix3d log_jacobian(const Eigen::Vector3d& e) {
  Eigen::Matrix3d E;
  E << 0.0, -e(2), e(1), e(2), 0.0, -e(0), -e(1), e(0), 0.0;
  const double theta = e.norm();
  const double c = theta < 1e-6 ? 1.0 / 12.0
                                : 1.0 / (theta * theta) -
                                      (1.0 + std::cos(theta)) / (2.0 * theta * std::sin(theta));
  return Eigen::Matrix3d::Identity() + 0.5 * E + c * E * E;
}

double wrap_angle(double a) {
  return std::remainder(a, 2.0 * M_PI);
}

Eigen::Matrix3d target_rotation(const Vector6d& target) {
  return model::rpy_to_matrix(target(roll), target(pitch), target(yaw));
}

std::string format_number(double value) {
  char buffer[32];
  std::snprintf(buffer, sizeof buffer, "%.3g", value);
  return buffer;
}

// Convex hull (counter-clockwise, Andrew's monotone chain) of points in the plane.
std::vector<Eigen::Vector2d> convex_hull(std::vector<Eigen::Vector2d> points) {
  std::sort(points.begin(), points.end(), [](const Eigen::Vector2d& a, const Eigen::Vector2d& b) {
    return a.x() < b.x() || (a.x() == b.x() && a.y() < b.y());
  });
  if (points.size() < 3) return points;
  const auto turn = [](const Eigen::Vector2d& o, const Eigen::Vector2d& a,
                       const Eigen::Vector2d& b) {
    return (a - o).x() * (b - o).y() - (a - o).y() * (b - o).x();
  };
  std::vector<Eigen::Vector2d> hull(2 * points.size());
  std::size_t k = 0;
  for (const auto& p : points) {
    while (k >= 2 && turn(hull[k - 2], hull[k - 1], p) <= 0.0) --k;
    hull[k++] = p;
  }
  for (std::size_t i = points.size() - 1, lower = k + 1; i-- > 0;) {
    while (k >= lower && turn(hull[k - 2], hull[k - 1], points[i]) <= 0.0) --k;
    hull[k++] = points[i];
  }
  hull.resize(k - 1);
  return hull;
}

// Area centroid of a convex polygon; the mean of its vertices when it is degenerate.
Eigen::Vector2d centroid(const std::vector<Eigen::Vector2d>& polygon) {
  Eigen::Vector2d mean = Eigen::Vector2d::Zero();
  for (const auto& p : polygon) mean += p;
  mean /= static_cast<double>(polygon.size());
  double area = 0.0;
  Eigen::Vector2d weighted = Eigen::Vector2d::Zero();
  for (std::size_t i = 0; i < polygon.size(); ++i) {
    const Eigen::Vector2d& a = polygon[i];
    const Eigen::Vector2d& b = polygon[(i + 1) % polygon.size()];
    const double cross = a.x() * b.y() - a.y() * b.x();
    area += cross;
    weighted += cross * (a + b);
  }
  if (std::abs(area) < 1e-12) return mean;
  return weighted / (3.0 * area);
}

// The closest point of a convex polygon (counter-clockwise) to p: p itself when inside.
Eigen::Vector2d clamp_to_polygon(const std::vector<Eigen::Vector2d>& polygon,
                                 const Eigen::Vector2d& p) {
  if (polygon.size() < 3) return polygon.empty() ? p : centroid(polygon);
  bool inside = true;
  Eigen::Vector2d best = p;
  double best_distance = std::numeric_limits<double>::infinity();
  for (std::size_t i = 0; i < polygon.size(); ++i) {
    const Eigen::Vector2d& a = polygon[i];
    const Eigen::Vector2d edge = polygon[(i + 1) % polygon.size()] - a;
    if (edge.x() * (p - a).y() - edge.y() * (p - a).x() < 0.0) inside = false;
    const double s = std::clamp((p - a).dot(edge) / edge.squaredNorm(), 0.0, 1.0);
    const Eigen::Vector2d q = a + s * edge;
    if ((q - p).norm() < best_distance) {
      best_distance = (q - p).norm();
      best = q;
    }
  }
  return inside ? p : best;
}

// Control point j of a phase sits at Greville abscissa 0, 1/3, 1, 2, 3, 4, 5, 17/3, 6 intervals;
// the targets move over j = 3..6 (abscissae 2..5), a quarter per control point.
double phase_progress(int j) {
  return std::clamp((j - 2) / 4.0, 0.0, 1.0);
}

struct SwingTarget {
  int body = 0;
  Eigen::Matrix3d R = Eigen::Matrix3d::Identity();
  Eigen::Vector3d p = Eigen::Vector3d::Zero();
};

// The targets of one solve.
struct Targets {
  std::vector<int> placements;  // imposed exactly
  bool com = true;              // whether the CoM task is on
  Eigen::Vector2d com_xy = Eigen::Vector2d::Zero();
  std::vector<SwingTarget> swings;
};

class QuasiStaticSolver {
 public:
  explicit QuasiStaticSolver(const Scenario& scenario)
      : scenario_(scenario),
        model_(scenario.robot.model),
        data_(model_),
        joints_(scenario.joint_count()),
        coordinates_(scenario.coordinate_count()),
        J_frame_(6, model_.velocity_dimension()),
        placement_values_(scenario.placements.size()),
        placement_settled_(scenario.placements.size(), false),
        first_phase_(scenario.placements.size(), std::numeric_limits<int>::max()),
        last_phase_(scenario.placements.size(), -1) {
    if (!model_.floating_base)
      throw std::runtime_error("initial guess: the robot's base must be floating");
    if (scenario.initial_joints.size() != joints_)
      throw std::runtime_error("initial guess: initial_joints has " +
                               std::to_string(scenario.initial_joints.size()) +
                               " values, the robot has " + std::to_string(joints_) + " joints");
    for (std::size_t p = 0; p < scenario.placements.size(); ++p)
      placement_values_[p] = scenario.placements[p].target;
    for (std::size_t k = 0; k < scenario.phases.size(); ++k)
      for (int p : scenario.phases[k].placements) {
        first_phase_[p] = std::min(first_phase_[p], static_cast<int>(k));
        last_phase_[p] = std::max(last_phase_[p], static_cast<int>(k));
      }
    lower_ = Eigen::VectorXd::Constant(coordinates_, -std::numeric_limits<double>::infinity());
    upper_ = Eigen::VectorXd::Constant(coordinates_, std::numeric_limits<double>::infinity());
    for (int i = 0; i < kBaseCoordinates; ++i) variables_.push_back(i);
    for (int j = 0; j < joints_; ++j) {
      const double q0 = scenario.initial_joints(j);
      lower_(kBaseCoordinates + j) =
          std::min(q0, model_.limits[static_cast<std::size_t>(j)].position_min + kJointMargin);
      upper_(kBaseCoordinates + j) =
          std::max(q0, model_.limits[static_cast<std::size_t>(j)].position_max - kJointMargin);
      const bool locked = j < static_cast<int>(scenario.locked.size()) &&
                          scenario.locked[static_cast<std::size_t>(j)];
      if (!locked) variables_.push_back(kBaseCoordinates + j);
    }
    posture_ = Eigen::VectorXd::Zero(coordinates_);
    posture_.tail(joints_) = scenario.initial_joints;
    contact_points_local_.resize(scenario.contacts.size());
  }

  // Contact points in their contact frame, from the model at x (rigid, so any posture will do).
  void measure_contact_points(const Eigen::VectorXd& x) {
    forward(x);
    for (std::size_t c = 0; c < scenario_.contacts.size(); ++c) {
      const ContactBody& body = scenario_.contacts[c];
      Eigen::Matrix3d R;
      Eigen::Vector3d p;
      model::frame_pose(model_, data_, body.frame, R, p);
      for (int point : body.points) {
        Eigen::Matrix3d R_point;
        Eigen::Vector3d p_point;
        model::frame_pose(model_, data_, point, R_point, p_point);
        contact_points_local_[c].push_back(R.transpose() * (p_point - p));
      }
    }
  }

  Eigen::VectorXd initial_coordinates() const {
    Eigen::VectorXd x(coordinates_);
    x.head<kBaseCoordinates>() = initial_base_coordinates(scenario_);
    x.tail(joints_) = scenario_.initial_joints;
    return x;
  }

  // The free components of the placements of phase 0 come from the initial posture, and every one
  // of them must be met there (the initial state is given, so the NLP could not fix it).
  void settle_initial_placements(const Eigen::VectorXd& x) {
    forward(x);
    for (int p : scenario_.phases.front().placements) {
      settle(p);
      const auto [position_error, rotation_error] = placement_error(p);
      if (position_error > scenario_.position_tolerance_m ||
          rotation_error > scenario_.orientation_tolerance_rad)
        throw std::runtime_error(
            "initial guess: phase 0, placement " + name(p) + ": the initial posture puts " +
            body_name(p) + " " + format_number(position_error) + " m / " +
            format_number(rotation_error) + " rad from its target (tolerances " +
            format_number(scenario_.position_tolerance_m) + " m, " +
            format_number(scenario_.orientation_tolerance_rad) + " rad)");
    }
  }

  // Support polygon (ground projection) of a set of placements, from their targets.
  std::vector<Eigen::Vector2d> support(const std::vector<int>& placements) const {
    std::vector<Eigen::Vector2d> points;
    for (int p : placements) {
      const Placement& placement = scenario_.placements[static_cast<std::size_t>(p)];
      const Vector6d& value = placement_values_[static_cast<std::size_t>(p)];
      const Eigen::Matrix3d R = target_rotation(value);
      for (const Eigen::Vector3d& local :
           contact_points_local_[static_cast<std::size_t>(placement.body)])
        points.push_back((value.head<3>() + R * local).head<2>());
    }
    return convex_hull(points);
  }

  Eigen::Vector2d com_xy(const Eigen::VectorXd& x) {
    forward(x);
    return model::center_of_mass(model_, data_).head<2>();
  }

  // The targets of control point j of phase k, the CoM moving from com_start towards com_end.
  Targets targets(int k, int j, const Eigen::Vector2d& com_start, const Eigen::Vector2d& com_end,
                  const std::vector<Eigen::Vector2d>& polygon) const {
    Targets t;
    const int phases = static_cast<int>(scenario_.phases.size());
    const auto& active = scenario_.phases[static_cast<std::size_t>(k)].placements;
    t.placements = active;
    const bool landing = j >= 6 && k + 1 < phases;
    if (landing)
      for (int p : scenario_.phases[static_cast<std::size_t>(k + 1)].placements)
        if (std::find(active.begin(), active.end(), p) == active.end()) t.placements.push_back(p);
    t.com_xy = clamp_to_polygon(polygon, com_start + phase_progress(j) * (com_end - com_start));
    for (int c = 0; c < static_cast<int>(scenario_.contacts.size()); ++c) {
      int previous = -1, next = -1;
      bool active_now = false;
      for (int p = 0; p < static_cast<int>(scenario_.placements.size()); ++p) {
        if (scenario_.placements[static_cast<std::size_t>(p)].body != c || last_phase_[p] < 0)
          continue;
        if (first_phase_[p] <= k && k <= last_phase_[p]) active_now = true;
        if (last_phase_[p] < k && (previous < 0 || last_phase_[p] > last_phase_[previous]))
          previous = p;
        if (first_phase_[p] > k && (next < 0 || first_phase_[p] < first_phase_[next])) next = p;
      }
      if (active_now || (previous < 0 && next < 0)) continue;
      if (landing && next >= 0 && first_phase_[next] == k + 1) continue;  // a placement task now
      if (previous < 0 && first_phase_[next] != k + 1) continue;  // approached in the phase before
      // Between two placements: interpolated over the phases in between. Released for good (or
      // not yet made): held lifted above the last (or the next) placement.
      const int gap_start = previous >= 0 ? last_phase_[previous] + 1 : 0;
      const int gap_end = next >= 0 ? first_phase_[next] : phases;
      const int gap = gap_end - gap_start;
      const int g = k - gap_start;
      const double s = previous < 0 ? 1.0 : next < 0 ? 0.0 : (g + phase_progress(j)) / gap;
      const Vector6d& from =
          placement_values_[static_cast<std::size_t>(previous >= 0 ? previous : next)];
      const Vector6d& to = placement_values_[static_cast<std::size_t>(next >= 0 ? next : previous)];
      const double lift =
          (g == 0 && j == 3 ? 0.5 : 1.0) * (scenario_.swing_clearance_m + kSwingLiftExtra_m);
      SwingTarget swing;
      swing.body = c;
      swing.p = (1.0 - s) * from.head<3>() + s * to.head<3>() + lift * Eigen::Vector3d::UnitZ();
      swing.R = Eigen::Quaterniond(target_rotation(from))
                    .slerp(s, Eigen::Quaterniond(target_rotation(to)))
                    .toRotationMatrix();
      t.swings.push_back(swing);
    }
    return t;
  }

  // Levenberg–Marquardt from x (updated in place), then, if a placement is still not met (the soft
  // tasks pulling against it), again with the placements and the posture only. Throws naming the
  // placement that is not met.
  void solve(const Targets& t, Eigen::VectorXd& x, int phase, int control_point) {
    const Eigen::VectorXd start = x;
    minimise(t, x);
    if (max_placement_error(t, x) > 0.1 * kPlacementTolerance) {
      Targets placements_only;
      placements_only.placements = t.placements;
      placements_only.com = false;
      x = start;
      minimise(placements_only, x);
    }
    // When the placements cannot all be met, the solve spreads the error over them: name the
    // worst (the unreachable one), then the others that are off.
    forward(x);
    std::vector<std::pair<double, std::string>> failures;
    for (int p : t.placements) {
      const auto [position_error, rotation_error] = placement_error(p);
      if (position_error > kPlacementTolerance || rotation_error > kPlacementTolerance)
        failures.emplace_back(std::max(position_error, rotation_error),
                              "placement " + name(p) + ": " + body_name(p) + " " +
                                  format_number(position_error) + " m / " +
                                  format_number(rotation_error) + " rad from its target");
    }
    if (!failures.empty()) {
      std::sort(failures.begin(), failures.end(),
                [](const auto& a, const auto& b) { return a.first > b.first; });
      std::string message = "initial guess: phase " + std::to_string(phase) + ", control point " +
                            std::to_string(control_point) + ", " + failures.front().second +
                            ", out of reach";
      for (std::size_t f = 1; f < failures.size(); ++f)
        message += (f == 1 ? " (which leaves " : ", ") + failures[f].second;
      if (failures.size() > 1) message += ")";
      throw std::runtime_error(message);
    }
    for (int p : t.placements) settle(p);
  }

 private:
  double max_placement_error(const Targets& t, const Eigen::VectorXd& x) {
    forward(x);
    double worst = 0.0;
    for (int p : t.placements) {
      const auto [position_error, rotation_error] = placement_error(p);
      worst = std::max({worst, position_error, rotation_error});
    }
    return worst;
  }

  // Levenberg–Marquardt from x (updated in place). A step is accepted when it decreases the exact
  // penalty Σ w‖e‖² + ν‖e_c‖, with ν above twice the (cost-scaled) multipliers of the equalities
  // so that the constrained minimum is a minimum of the penalty (Nocedal & Wright, 15.4).
  void minimise(const Targets& t, Eigen::VectorXd& x) {
    double lambda = 1e-4;
    double nu = 1.0;
    evaluate(t, x, true);
    for (int iteration = 0; iteration < kMaxIterations; ++iteration) {
      const double cost = cost_, residual = e_c_.norm();
      bool accepted = false;
      double step_size = 0.0;
      for (int attempt = 0; attempt < 10 && !accepted; ++attempt) {
        const Eigen::VectorXd step = solve_step(x, lambda);
        nu = std::max(nu, 4.0 * multiplier_norm_ + 1e-3);
        step_size = step.lpNorm<Eigen::Infinity>();
        Eigen::VectorXd trial = x;
        for (std::size_t v = 0; v < variables_.size(); ++v)
          trial(variables_[v]) += step(static_cast<Eigen::Index>(v));
        evaluate(t, trial, false);
        if (cost_ + nu * e_c_.norm() <= cost + nu * residual) {
          x = trial;
          lambda = std::max(lambda / 3.0, 1e-9);
          accepted = true;
        } else {
          lambda *= 10.0;
        }
      }
      evaluate(t, x, true);
      if (!accepted || (contact_residual_ < 1e-12 && step_size < 1e-10)) break;
    }
  }

  void forward(const Eigen::VectorXd& x) {
    const Eigen::VectorXd zero = Eigen::VectorXd::Zero(kBaseCoordinates);
    const model::BaseState base = base_state_from_coordinates<double>(
        Eigen::VectorXd(x.head<kBaseCoordinates>()), zero, zero);
    model::forward_kinematics<double>(model_, data_, base, x.tail(joints_));
    base_rpy_rate_ = rpy_rate_matrix(x.segment<3>(3));
  }

  // Columns of a ν Jacobian (rows × nv) as derivatives in the IK variables.
  Eigen::MatrixXd in_variables(const Eigen::MatrixXd& J_nu) const {
    Eigen::MatrixXd J(J_nu.rows(), static_cast<Eigen::Index>(variables_.size()));
    J.leftCols<3>() = J_nu.leftCols<3>();
    J.middleCols<3>(3) = J_nu.middleCols<3>(3) * base_rpy_rate_;
    for (std::size_t v = kBaseCoordinates; v < variables_.size(); ++v)
      J.col(static_cast<Eigen::Index>(v)) = J_nu.col(variables_[v]);
    return J;
  }

  // Rows (residual, Jacobian in the variables) of placement p: its imposed components, or with
  // `free_components` its free ones (towards the values the scenario gives as their guess).
  void placement_rows(int p, bool with_jacobian, Eigen::VectorXd& e, Eigen::MatrixXd& J,
                      bool free_components = false) {
    const Placement& placement = scenario_.placements[static_cast<std::size_t>(p)];
    const int frame = scenario_.contacts[static_cast<std::size_t>(placement.body)].frame;
    const Vector6d& target = placement_values_[static_cast<std::size_t>(p)];
    const bool settled = placement_settled_[static_cast<std::size_t>(p)];
    const auto imposed = [&](int component) {
      return (settled || placement.kappa[static_cast<std::size_t>(component)]) != free_components;
    };
    Eigen::Matrix3d R;
    Eigen::Vector3d position;
    model::frame_pose(model_, data_, frame, R, position);
    Eigen::MatrixXd J_all;
    if (with_jacobian) {
      model::frame_jacobian(model_, data_, frame, J_frame_);
      J_all = in_variables(J_frame_);
    }
    std::vector<double> values;
    std::vector<Eigen::RowVectorXd> rows;
    for (int i = 0; i < 3; ++i)
      if (imposed(i)) {
        values.push_back(target(i) - position(i));
        if (with_jacobian) rows.push_back(J_all.row(i));
      }
    if (imposed(roll) && imposed(pitch) && imposed(yaw)) {
      const Eigen::Vector3d error = rotation_log(target_rotation(target) * R.transpose());
      Eigen::MatrixXd J_error;
      if (with_jacobian) J_error = -log_jacobian(error) * J_all.bottomRows<3>();
      for (int i = 0; i < 3; ++i) {
        values.push_back(error(i));
        if (with_jacobian) rows.push_back(-J_error.row(i));
      }
    } else {
      const Eigen::Vector3d rpy = rpy_from_matrix(R);
      Eigen::MatrixXd J_rpy;
      if (with_jacobian) J_rpy = rpy_rate_matrix(rpy).inverse() * J_all.bottomRows<3>();
      for (int i = 0; i < 3; ++i)
        if (imposed(roll + i)) {
          values.push_back(wrap_angle(target(roll + i) - rpy(i)));
          if (with_jacobian) rows.push_back(J_rpy.row(i));
        }
    }
    e = Eigen::Map<const Eigen::VectorXd>(values.data(), static_cast<Eigen::Index>(values.size()));
    if (with_jacobian) {
      J.resize(static_cast<Eigen::Index>(rows.size()),
               static_cast<Eigen::Index>(variables_.size()));
      for (std::size_t r = 0; r < rows.size(); ++r) J.row(static_cast<Eigen::Index>(r)) = rows[r];
    }
  }

  // Position and rotation error (norms of the imposed components) after forward().
  std::pair<double, double> placement_error(int p) {
    Eigen::VectorXd e;
    Eigen::MatrixXd J;
    placement_rows(p, false, e, J);
    const Placement& placement = scenario_.placements[static_cast<std::size_t>(p)];
    const bool settled = placement_settled_[static_cast<std::size_t>(p)];
    int positions = 0;
    for (int i = 0; i < 3; ++i)
      if (settled || placement.kappa[static_cast<std::size_t>(i)]) ++positions;
    return {e.head(positions).norm(), e.tail(e.size() - positions).norm()};
  }

  // Fixes the free components of placement p at the frame's pose (after forward()).
  void settle(int p) {
    if (placement_settled_[static_cast<std::size_t>(p)]) return;
    const Placement& placement = scenario_.placements[static_cast<std::size_t>(p)];
    Eigen::Matrix3d R;
    Eigen::Vector3d position;
    model::frame_pose(model_, data_,
                      scenario_.contacts[static_cast<std::size_t>(placement.body)].frame, R,
                      position);
    Vector6d pose;
    pose << position, rpy_from_matrix(R);
    Vector6d& value = placement_values_[static_cast<std::size_t>(p)];
    for (int i = 0; i < 6; ++i)
      if (!placement.kappa[static_cast<std::size_t>(i)]) value(i) = pose(i);
    placement_settled_[static_cast<std::size_t>(p)] = true;
  }

  // Adds w ‖e − J Δ‖² to the soft part (H, g, cost).
  void add_soft(double w, const Eigen::VectorXd& e, const Eigen::MatrixXd* J) {
    cost_ += w * e.squaredNorm();
    if (J == nullptr) return;
    H_.noalias() += w * J->transpose() * *J;
    g_.noalias() += w * J->transpose() * e;
  }

  // Tasks at x: fills the equalities (A, e_c) and the soft part (H, g) with the Jacobians, and
  // the soft cost Σ w‖e‖².
  void evaluate(const Targets& t, const Eigen::VectorXd& x, bool with_jacobians) {
    forward(x);
    const auto n = static_cast<Eigen::Index>(variables_.size());
    cost_ = 0.0;
    if (with_jacobians) {
      H_ = Eigen::MatrixXd::Zero(n, n);
      g_ = Eigen::VectorXd::Zero(n);
    }
    std::vector<Eigen::VectorXd> es;
    std::vector<Eigen::MatrixXd> Js;
    Eigen::Index rows = 0;
    for (int p : t.placements) {
      Eigen::VectorXd e;
      Eigen::MatrixXd J;
      placement_rows(p, with_jacobians, e, J);
      rows += e.size();
      es.push_back(std::move(e));
      Js.push_back(std::move(J));
    }
    e_c_.resize(rows);
    if (with_jacobians) A_.resize(rows, n);
    Eigen::Index row = 0;
    for (std::size_t i = 0; i < es.size(); ++i) {
      e_c_.segment(row, es[i].size()) = es[i];
      if (with_jacobians) A_.middleRows(row, es[i].size()) = Js[i];
      row += es[i].size();
    }
    contact_residual_ = e_c_.size() > 0 ? e_c_.lpNorm<Eigen::Infinity>() : 0.0;

    // Free components of placements not yet settled: towards the scenario's guess.
    for (int p : t.placements) {
      if (placement_settled_[static_cast<std::size_t>(p)]) continue;
      Eigen::VectorXd e;
      Eigen::MatrixXd J;
      placement_rows(p, with_jacobians, e, J, true);
      if (e.size() > 0) add_soft(kSwingPositionWeight, e, with_jacobians ? &J : nullptr);
    }

    // Centre of mass, ground projection.
    if (t.com) {
      const Eigen::Vector3d com = model::center_of_mass(model_, data_);
      Eigen::VectorXd e_com(2);
      e_com << t.com_xy.x() - com.x(), t.com_xy.y() - com.y();
      if (with_jacobians) {
        const Eigen::MatrixXd J_com = in_variables(com_jacobian(com)).topRows<2>();
        add_soft(kComWeight, e_com, &J_com);
      } else {
        add_soft(kComWeight, e_com, nullptr);
      }
    }

    for (const SwingTarget& swing : t.swings) {
      const int frame = scenario_.contacts[static_cast<std::size_t>(swing.body)].frame;
      Eigen::Matrix3d R;
      Eigen::Vector3d position;
      model::frame_pose(model_, data_, frame, R, position);
      const Eigen::VectorXd e_p = swing.p - position;
      const Eigen::VectorXd e_r = rotation_log(swing.R * R.transpose());
      if (with_jacobians) {
        model::frame_jacobian(model_, data_, frame, J_frame_);
        const Eigen::MatrixXd J = in_variables(J_frame_);
        const Eigen::MatrixXd J_p = J.topRows<3>(), J_r = J.bottomRows<3>();
        add_soft(kSwingPositionWeight, e_p, &J_p);
        add_soft(kSwingRotationWeight, e_r, &J_r);
      } else {
        add_soft(kSwingPositionWeight, e_p, nullptr);
        add_soft(kSwingRotationWeight, e_r, nullptr);
      }
    }

    // Posture: joints towards the initial ones, base roll and pitch towards theirs.
    for (std::size_t v = 3; v < variables_.size(); ++v) {
      const int coordinate = variables_[v];
      if (coordinate == 5) continue;  // yaw follows the feet
      const double w = coordinate < kBaseCoordinates ? kBaseTiltWeight : kPostureWeight;
      const double e = posture_(coordinate) - x(coordinate);
      cost_ += w * e * e;
      if (with_jacobians) {
        H_(static_cast<Eigen::Index>(v), static_cast<Eigen::Index>(v)) += w;
        g_(static_cast<Eigen::Index>(v)) += w * e;
      }
    }
  }

  // 3 × nv Jacobian of the CoM (ν coordinates): Σ over joints of the subtree mass fraction times
  // the velocity the joint gives the subtree's CoM; the base moves all of it rigidly.
  Eigen::MatrixXd com_jacobian(const Eigen::Vector3d& com) const {
    const std::size_t bodies = model_.bodies.size();
    std::vector<double> mass(bodies, 0.0);
    std::vector<Eigen::Vector3d> moment(bodies, Eigen::Vector3d::Zero());
    for (std::size_t i = 0; i < bodies; ++i) {
      const model::Inertia& inertia = model_.bodies[i].inertia;
      mass[i] = inertia.mass;
      moment[i] = inertia.mass * (data_.oPi[i] + data_.oRi[i] * inertia.com);
    }
    for (std::size_t i = bodies; i-- > 1;) {
      const auto parent = static_cast<std::size_t>(model_.bodies[i].parent);
      mass[parent] += mass[i];
      moment[parent] += moment[i];
    }
    const double total = mass[0];
    Eigen::MatrixXd J = Eigen::MatrixXd::Zero(3, model_.velocity_dimension());
    J.leftCols<3>().setIdentity();
    const Eigen::Vector3d r = com - data_.oPi[0];
    J.middleCols<3>(3) << 0.0, r(2), -r(1), -r(2), 0.0, r(0), r(1), -r(0), 0.0;
    for (std::size_t i = 1; i < bodies; ++i) {
      if (mass[i] <= 0.0) continue;
      const model::Body& body = model_.bodies[i];
      const Eigen::Vector3d axis = data_.oRi[i] * body.axis;
      const Eigen::Vector3d subtree_com = moment[i] / mass[i];
      const auto column = static_cast<Eigen::Index>(kBaseCoordinates + i - 1);
      const Eigen::Vector3d velocity = body.joint_type == model::JointType::revolute
                                           ? Eigen::Vector3d(axis.cross(subtree_com - data_.oPi[i]))
                                           : axis;
      for (int a = 0; a < 3; ++a) J(a, column) = (mass[i] / total) * velocity(a);
    }
    return J;
  }

  // One damped step from the last evaluate(…, true): the equalities A Δ = e_c (softened by δ) and
  // the soft tasks, through the Schur complement of H + λI; joints that would leave their range
  // are fixed at the bound and the rest re-solved.
  Eigen::VectorXd solve_step(const Eigen::VectorXd& x, double lambda) {
    multiplier_norm_ = 0.0;
    const auto n = static_cast<Eigen::Index>(variables_.size());
    Eigen::VectorXd step = Eigen::VectorXd::Zero(n);
    std::vector<bool> fixed(static_cast<std::size_t>(n), false);
    const double delta = kEqualitySoftening;
    for (int pass = 0; pass < 6; ++pass) {
      std::vector<Eigen::Index> free;
      for (Eigen::Index v = 0; v < n; ++v)
        if (!fixed[static_cast<std::size_t>(v)]) free.push_back(v);
      const auto m = static_cast<Eigen::Index>(free.size());
      Eigen::MatrixXd H(m, m), A(A_.rows(), m);
      Eigen::VectorXd g(m);
      // Fixed variables move by their (bound-hitting) step: move it to the right-hand sides.
      const Eigen::VectorXd g_shifted = g_ - H_ * step;
      const Eigen::VectorXd e_shifted = e_c_ - A_ * step;
      for (Eigen::Index a = 0; a < m; ++a) {
        g(a) = g_shifted(free[static_cast<std::size_t>(a)]);
        A.col(a) = A_.col(free[static_cast<std::size_t>(a)]);
        for (Eigen::Index b = 0; b < m; ++b)
          H(a, b) = H_(free[static_cast<std::size_t>(a)], free[static_cast<std::size_t>(b)]);
        H(a, a) += lambda;
      }
      const Eigen::LLT<Eigen::MatrixXd> H_llt(H);
      Eigen::VectorXd reduced = H_llt.solve(g);
      if (A.rows() > 0) {
        const Eigen::MatrixXd Y = H_llt.solve(A.transpose());
        Eigen::MatrixXd S = A * Y;
        S.diagonal().array() += delta;
        const Eigen::VectorXd mu = S.llt().solve(A * reduced - e_shifted);
        multiplier_norm_ = mu.norm();
        reduced -= Y * mu;
      }
      // Trust region: no coordinate moves more than 0.3 (rad or m) in one step.
      const double largest = reduced.lpNorm<Eigen::Infinity>();
      if (largest > 0.3) reduced *= 0.3 / largest;
      bool clamped = false;
      for (Eigen::Index a = 0; a < m; ++a) {
        const Eigen::Index v = free[static_cast<std::size_t>(a)];
        const int coordinate = variables_[static_cast<std::size_t>(v)];
        const double target = x(coordinate) + reduced(a);
        if (target < lower_(coordinate) || target > upper_(coordinate)) {
          step(v) = std::clamp(target, lower_(coordinate), upper_(coordinate)) - x(coordinate);
          fixed[static_cast<std::size_t>(v)] = true;
          clamped = true;
        }
      }
      if (!clamped) {
        for (Eigen::Index a = 0; a < m; ++a) step(free[static_cast<std::size_t>(a)]) = reduced(a);
        return step;
      }
    }
    return step;
  }

  const std::string& name(int p) const {
    return scenario_.placements[static_cast<std::size_t>(p)].name;
  }
  const std::string& body_name(int p) const {
    return scenario_
        .contacts[static_cast<std::size_t>(scenario_.placements[static_cast<std::size_t>(p)].body)]
        .name;
  }

 public:
  const std::vector<Vector6d>& placement_values() const { return placement_values_; }
  int last_phase(int p) const { return last_phase_[static_cast<std::size_t>(p)]; }

 private:
  const Scenario& scenario_;
  const model::Model& model_;
  model::Data data_;
  int joints_;
  int coordinates_;
  std::vector<int> variables_;  // coordinates that are IK variables (base, unlocked joints)
  Eigen::VectorXd lower_, upper_, posture_;
  Eigen::Matrix3d base_rpy_rate_ = Eigen::Matrix3d::Identity();
  Eigen::MatrixXd J_frame_;
  std::vector<std::vector<Eigen::Vector3d>> contact_points_local_;
  std::vector<Vector6d> placement_values_;
  std::vector<bool> placement_settled_;
  std::vector<int> first_phase_, last_phase_;
  // Last evaluation.
  Eigen::MatrixXd H_, A_;
  Eigen::VectorXd g_, e_c_;
  double cost_ = 0.0;
  double contact_residual_ = 0.0;
  double multiplier_norm_ = 0.0;
};

}  // namespace

Eigen::Matrix<double, 6, 1> initial_base_coordinates(const Scenario& scenario) {
  if (scenario.phases.empty() || scenario.phases.front().placements.empty())
    throw std::runtime_error("initial guess: phase 0 has no placement to stand on");
  const model::Model& model = scenario.robot.model;
  const auto& first = scenario.phases.front().placements;
  int chosen = first.front();
  for (int p : first)
    if (scenario
            .contacts[static_cast<std::size_t>(
                scenario.placements[static_cast<std::size_t>(p)].body)]
            .planar) {
      chosen = p;
      break;
    }
  const Placement& placement = scenario.placements[static_cast<std::size_t>(chosen)];
  const ContactBody& body = scenario.contacts[static_cast<std::size_t>(placement.body)];
  // The frame's pose in the base frame, from the kinematics with the base at the origin.
  model::Data data(model);
  model::forward_kinematics<double>(model, data, model::BaseState{}, scenario.initial_joints);
  Eigen::Matrix3d base_R_frame;
  Eigen::Vector3d base_p_frame;
  model::frame_pose(model, data, body.frame, base_R_frame, base_p_frame);
  const Eigen::Matrix3d R_target = target_rotation(placement.target);
  const Eigen::Matrix3d R_base = body.planar ? Eigen::Matrix3d(R_target * base_R_frame.transpose())
                                             : scenario.robot.half_sitting_base.R;
  Vector6d base;
  base.head<3>() = placement.target.head<3>() - R_base * base_p_frame;
  base.tail<3>() = rpy_from_matrix(R_base);
  return base;
}

InitialGuess quasi_static_guess(const Scenario& scenario) {
  QuasiStaticSolver solver(scenario);
  InitialGuess guess;
  guess.initial_coordinates = solver.initial_coordinates();
  solver.measure_contact_points(guess.initial_coordinates);
  solver.settle_initial_placements(guess.initial_coordinates);

  const int phases = static_cast<int>(scenario.phases.size());
  const int coordinates = scenario.coordinate_count();
  Eigen::MatrixXd previous;
  for (int k = 0; k < phases; ++k) {
    const Phase& phase = scenario.phases[static_cast<std::size_t>(k)];
    guess.durations_s.push_back(phase.duration_initial_s);
    Eigen::MatrixXd points(coordinates, kControlPointsPerPhase);
    if (k == 0) {
      points.leftCols<kSharedControlPoints>() =
          guess.initial_coordinates.replicate(1, kSharedControlPoints);
    } else {
      const Eigen::Matrix3d C = continuity_map(guess.durations_s[static_cast<std::size_t>(k - 1)],
                                               phase.duration_initial_s)
                                    .C;
      points.leftCols<kSharedControlPoints>() =
          previous.rightCols<kSharedControlPoints>() * C.transpose();
    }
    // The CoM moves from where the phase starts to the centroid of the support that carries the
    // transition at its end: the placements active in both k and k+1 (or k+1's alone when none
    // is), the phase's own in the last phase.
    std::vector<int> carrying;
    if (k + 1 < phases) {
      const auto& next = scenario.phases[static_cast<std::size_t>(k + 1)].placements;
      for (int p : phase.placements)
        if (std::find(next.begin(), next.end(), p) != next.end()) carrying.push_back(p);
      if (carrying.empty()) carrying = next;
    } else {
      carrying = phase.placements;
    }
    const std::vector<Eigen::Vector2d> polygon = solver.support(phase.placements);
    const Eigen::Vector2d com_start = solver.com_xy(points.col(kSharedControlPoints - 1));
    const Eigen::Vector2d com_end = centroid(solver.support(carrying));
    Eigen::VectorXd x = points.col(kSharedControlPoints - 1);
    for (int j = kSharedControlPoints; j < kControlPointsPerPhase; ++j) {
      if (j <= 6) solver.solve(solver.targets(k, j, com_start, com_end, polygon), x, k, j);
      points.col(j) = x;  // p_6 = p_7 = p_8: at rest at the transition
    }
    guess.control_points.push_back(points);
    previous = points;
  }
  guess.placements = solver.placement_values();
  return guess;
}

}  // namespace mcpc::planner
