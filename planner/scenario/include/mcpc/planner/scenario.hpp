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
// (MotionProblem::lagrangian_hessian, docs/convergence.md), or the Lagrangian's Hessian by
// finite differences of its analytic gradient (FiniteDifferenceHessian: a reference and
// measurement tool, tens to hundreds of Jacobian evaluations per iteration), or Gauss–Newton for
// the cost plus finite differences for the constraints' curvature alone. These two: `mcpc plan
// --hessian` and SolveSettings only, not a scenario's `hessian` (the preview controller's solver
// plans with a scenario's too).
enum class Hessian {
  limited_memory,
  gauss_newton,
  partitioned_quasi_newton,
  finite_difference,
  finite_difference_constraints
};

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

// One collision pair of the scenario (`collisions:`, docs/scenarios.md): two robot links
// (self-collision) or a robot link and an obstacle, and the distance they keep.
struct CollisionPair {
  std::string link;     // a robot link with collision primitives
  std::string other;    // a robot link (self-collision) or an obstacle's name
  int body = -1;        // model body of `link`
  int other_body = -1;  // model body of `other` (self-collision), −1 for an obstacle
  int obstacle = -1;    // Scenario::obstacles index (robot–environment), −1 for self-collision
  double safety_distance_m = 0.0;
  // Per phase: `link` touches the obstacle in that phase (one of its contact bodies has an active
  // placement on the obstacle's surface). The pair is dropped for such a phase, and its bound is 0
  // in the interval before the contact is made and in the one after it is broken.
  std::vector<bool> touching;

  bool self() const { return obstacle < 0; }
};

// The distance the pair must keep at fraction `tau` in [0, 1] of phase `phase`: the safety
// distance, 0 in the last interval (1/intervals_per_phase of the phase) before a phase where it
// touches and in the first one after, NaN in a phase where it touches (not checked).
double collision_bound(const CollisionPair& pair, int phase, double tau, int intervals_per_phase);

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
  // Bounds of the free components (κ = 0; the imposed ones ignore them): the scenario's
  // `bounds:` (x, y, z in m, roll, pitch, yaw in rad), or a window's footstep region around the
  // target (WindowOptions::footstep_region_m). Unbounded by default.
  Eigen::Matrix<double, 6, 1> free_lower =
      Eigen::Matrix<double, 6, 1>::Constant(-std::numeric_limits<double>::infinity());
  Eigen::Matrix<double, 6, 1> free_upper =
      Eigen::Matrix<double, 6, 1>::Constant(std::numeric_limits<double>::infinity());
  double friction = 0.5;  // μ
  int first_phase = 0;    // the contiguous run of phases it is active in (derived by the reader)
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

// Where a scenario was cut out of a longer one: a window of the preview controller
// (docs/windows.md, planner/scenario/window_cut.hpp). Unset (`active` false) for a scenario read
// from a file.
struct ScenarioCut {
  bool active = false;
  int first_phase = 0;  // the full scenario's index of phase 0
  int phase_count = 0;  // phases kept
  double start_time_s =
      0.0;  // the full scenario's time at phase 0's start (executing plan's clock)
  // Time already spent in the full scenario's phase `first_phase` when phase 0 starts (0: the cut
  // is at that phase's boundary). > 0: the contacts of phase 0 are made already, their force
  // shares at its start free.
  double elapsed_s = 0.0;
  // This scenario's placements → the full scenario's (placement indices).
  std::vector<int> source_placements;
  // Placements (this scenario's indices) active just before phase 0: the full scenario's phase
  // before the cut; those of them active in no phase here are kept for the swing rows' ground.
  std::vector<int> before;
  // The state at phase 0's start: every coordinate (6 base, joints), its first and second time
  // derivatives. Phase 0's first three control points follow from it (window_start_map).
  Eigen::VectorXd x, dx, ddx;
  double footstep_region_m = 0.0;  // CutRequest::footstep_region_m (0: footsteps as given)
};

struct Scenario {
  std::string name;
  std::string file;    // the YAML it was read from
  std::string text;    // its full text (plan.json embeds it so a plan can be resampled alone)
  model::Robot robot;  // with the scenario's limit overrides applied and contact frames added
  Eigen::VectorXd initial_joints;  // joint positions in model order at t = 0 (at rest)
  std::vector<bool> locked;        // per joint: held at its initial value over the whole motion
  std::vector<Obstacle> obstacles;
  // The collision pairs (`collisions:`): self-collision pairs first, then robot–environment.
  std::vector<CollisionPair> collision_pairs;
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
  ScenarioCut cut;  // set for a window cut out of a longer scenario (window_cut.hpp)

  int joint_count() const { return robot.model.joint_count(); }
  int coordinate_count() const { return 6 + joint_count(); }
  // Whether placement p is active in phase k.
  bool active(int placement, int phase) const;
  // The contact rule at phase boundaries, the one place it is written (the layout, the problem's
  // bounds, the swing rows and the verifier use it): placement p active in phase k is *made* at
  // k's start when it was not active in the phase before (phase 0 of a file's scenario starts
  // standing, nothing made; a window cut at a boundary knows the phase before it, one cut inside
  // a phase has its contacts made already), and *broken* at k's end when it is not active in the
  // phase after (the last phase ends at rest: nothing broken). Its force share is 0 there.
  bool made_at_start(int placement, int phase) const;
  bool broken_at_end(int placement, int phase) const;
  // The placement contact body `body` stays on in the phase before phase k (the one it left),
  // and in the phase after it (the one it lands on); −1 when it is in the air there or there is
  // no such phase (a window's phase 0 knows the phase before it through cut.before).
  int placement_before(int body, int phase) const;
  int placement_after(int body, int phase) const;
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
