// A multi-contact motion problem as read from config/scenarios/*.yaml (schema: docs/scenarios.md):
// the robot, its initial posture, the environment, the contact bodies, their placements in the
// world and the contact sequence as phases, limits, cost weights, tolerances and solver settings.
//
// A *contact body* is a part of the robot that may touch the environment (right_foot, left_hand),
// with its contact points as model frames. A *placement* is one stay of a contact body in the
// world: a target frame X^e (position, roll-pitch-yaw), a κ mask per component (x, y, z, roll,
// pitch, yaw; κ = 0: that component is free but constant over the placement's phases, e.g. a hand
// "on the table, wherever"), a friction coefficient. A walking foot has one placement per step.
// A *phase* is the set of placements active during it; a placement is active in a contiguous run
// of phases (first_phase..last_phase), and the reader checks that.
#pragma once

#include <array>
#include <limits>
#include <string>
#include <utility>
#include <variant>
#include <vector>

#include <Eigen/Core>

#include "mcpc/model/robot.hpp"

namespace mcpc::planner {

enum class Discretisation { taylor, grid };

// The Hessian IPOPT works with: L-BFGS (the paper's), the Gauss–Newton Hessian of the cost
// (MotionProblem::hessian; the constraints' curvature left out), or that plus a partitioned
// quasi-Newton (SR1) block per interval for the constraints' curvature
// (MotionProblem::lagrangian_hessian, docs/convergence.md).
enum class Hessian { limited_memory, gauss_newton, partitioned_quasi_newton };

// The scenario's and `mcpc plan --hessian`'s spelling of each.
const char* hessian_name(Hessian hessian);

enum class ObstacleType { box, cylinder, plane };

struct Obstacle {
  std::string name;  // floor, table, chair, platform, desk, …
  ObstacleType type = ObstacleType::box;
  // box: full extents (x, y, z); cylinder: (radius, length along local z, ·); plane: unused (the
  // plane is the local z = 0 plane, normal +z).
  Eigen::Vector3d size = Eigen::Vector3d::Zero();
  Eigen::Matrix3d R_world = Eigen::Matrix3d::Identity();  // orientation of the obstacle frame
  Eigen::Vector3d p_world = Eigen::Vector3d::Zero();      // centre (box, cylinder), a point (plane)
};

struct ContactBody {
  std::string name;         // e.g. right_foot; columns of `mcpc sample` use it
  std::string link;         // the URDF link it is fixed to
  int frame = -1;           // model frame of the contact body (its placement refers to it)
  std::vector<int> points;  // model frames of its contact points (≥ 1)
  bool planar = true;       // a sole (≥ 3 non-collinear points) or a point contact
  double friction = 0.5;    // default μ for its placements
  double max_normal_force_N = std::numeric_limits<double>::infinity();  // per contact point
  double min_normal_force_N = 0.0;                                      // per contact point
};

// Components of a placement, in the order of `Placement::target` and `Placement::kappa`.
enum PlacementComponent { px = 0, py, pz, roll, pitch, yaw };

struct Placement {
  std::string name;
  int body = 0;  // index in Scenario::contacts
  // Target pose of the contact body's frame in the world: x, y, z (m), roll, pitch, yaw (rad),
  // R = Rz(yaw) Ry(pitch) Rx(roll). Free components (κ = 0) hold the initial guess.
  Eigen::Matrix<double, 6, 1> target = Eigen::Matrix<double, 6, 1>::Zero();
  std::array<bool, 6> kappa{true, true, true, true, true, true};  // true: imposed (κ = 1)
  double friction = 0.5;                                          // μ
  int first_phase = 0;  // the contiguous run of phases it is active in (derived by the reader)
  int last_phase = 0;
};

struct Phase {
  std::vector<int> placements;  // indices in Scenario::placements, in the file's order
  double duration_min_s = 0.3;
  double duration_max_s = 5.0;
  double duration_initial_s = 1.0;  // initial guess, within [min, max]
};

// Cost of eq. (6.1): torque ∫ΣΓ² + jerk ∫Σ(d³q/dt³)² + time · T (docs/scenarios.md says why jerk),
// and two regularisation terms outside the paper's cost (docs/scenarios.md): `posture`, per free
// joint control point of the motion, (p − q_initial)² (rad²); `final_posture`, per free joint,
// (q(T) − q_final)² with q_final the scenario's final posture (the initial one by default).
struct CostWeights {
  double torque = 1e-2;
  double jerk = 1e-5;
  double time = 4.0;
  double posture = 1e-3;
  double final_posture = 1.0;
};

using SolverOption = std::variant<std::string, int, double>;

struct Scenario {
  std::string name;
  std::string file;    // the YAML it was read from
  std::string text;    // its full text (plan.json embeds it so a plan can be resampled alone)
  model::Robot robot;  // with the scenario's limit overrides applied and contact frames added
  Eigen::VectorXd initial_joints;  // joint positions in model order at t = 0 (at rest)
  std::vector<bool> locked;        // per joint: held at its initial value over the whole motion
  std::vector<Obstacle> obstacles;
  std::vector<ContactBody> contacts;
  std::vector<Placement> placements;
  std::vector<Phase> phases;
  CostWeights cost;
  double position_tolerance_m = 1e-3;       // ε on the contact frames' position error
  double orientation_tolerance_rad = 1e-2;  // ε on their orientation error
  // Swing contact bodies (not active in a phase) keep their points this high above the floor and
  // any platform under them.
  double swing_clearance_m = 0.02;
  // And at most this high above the higher of the surface they leave and the one they land on
  // (a body that starts in the air: above its start height when that is higher), m.
  double max_swing_height_m = 0.1;
  // The posture the final-posture cost pulls toward (joint positions in model order; the initial
  // posture unless `final_posture` is given), and per joint whether `final_posture` imposes it
  // (within kFinalPostureTolerance_rad) at the motion's end.
  Eigen::VectorXd final_joints;
  std::vector<bool> final_imposed;
  Discretisation discretisation = Discretisation::taylor;
  int taylor_order = 5;  // one of planner::kTaylorOrders
  Hessian hessian = Hessian::limited_memory;
  std::vector<std::pair<std::string, SolverOption>> solver_options;  // passed to IPOPT as given

  int joint_count() const { return robot.model.joint_count(); }
  int coordinate_count() const { return 6 + joint_count(); }
  // Whether placement p is active in phase k.
  bool active(int placement, int phase) const;
  // Height of the ground under a point: the highest horizontal plane (z = 0 without any) and the
  // tops of the boxes whose footprint holds (x, y) and whose bottom is below the point (a platform
  // under a foot, a table under a hand — not a table over the point).
  double ground_height(const Eigen::Vector3d& p_world) const;
};

// How far an imposed final joint position may be from its `final_posture` value, rad.
inline constexpr double kFinalPostureTolerance_rad = 1e-3;

// Taylor orders the build compiles (the scenario's taylor_order must be one of them).
inline constexpr std::array<int, 3> kTaylorOrders = {4, 5, 6};

// Reads a scenario. Relative paths (the robot YAML) are relative to the scenario file. Every error
// is a model::ConfigError whose message names the file, the line, the field path (e.g.
// `phases[3].placements[1]`) and what was expected.
Scenario load_scenario(const std::string& path);
// The same from text already read (plan.json's embedded copy); `file` names it in messages and
// anchors relative paths.
Scenario load_scenario_text(const std::string& text, const std::string& file);

}  // namespace mcpc::planner
