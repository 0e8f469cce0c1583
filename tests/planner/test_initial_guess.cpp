// The quasi-static initial guess on HRP-2: contacts exactly on their placements at every control
// point, the CoM over the support, swing feet above the floor, C² continuity, joint limits, and a
// clear error for an unreachable placement.
#include <gtest/gtest.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <iostream>
#include <limits>
#include <stdexcept>
#include <string>
#include <vector>

#include <Eigen/Geometry>

#include "mcpc/model/algorithms.hpp"
#include "mcpc/model/robot.hpp"
#include "mcpc/planner/base_coordinates.hpp"
#include "mcpc/planner/bspline.hpp"
#include "mcpc/planner/initial_guess.hpp"
#include "mcpc/planner/scenario.hpp"

namespace mcpc::planner {
namespace {

using Vector6d = Eigen::Matrix<double, 6, 1>;

constexpr double kTolerance = 1e-6;  // what quasi_static_guess promises for every placement

const model::Robot& hrp2() {
  static const model::Robot robot = model::load_robot(MCPC_CONFIG_DIR "/robots/hrp2/hrp2.yaml");
  return robot;
}

// Forward kinematics of a coordinate vector (base x y z roll pitch yaw, joints).
struct Kinematics {
  const model::Model& model;
  model::Data data;
  explicit Kinematics(const model::Model& m) : model(m), data(m) {}
  void at(const Eigen::VectorXd& x) {
    const Eigen::VectorXd zero = Eigen::VectorXd::Zero(kBaseCoordinates);
    const model::BaseState base = base_state_from_coordinates<double>(
        Eigen::VectorXd(x.head<kBaseCoordinates>()), zero, zero);
    model::forward_kinematics<double>(model, data, base, x.tail(model.joint_count()));
  }
  Vector6d pose(int frame) const {
    Eigen::Matrix3d R;
    Eigen::Vector3d p;
    model::frame_pose(model, data, frame, R, p);
    Vector6d out;
    out << p, model::rpy_from_matrix(R);
    return out;
  }
  Eigen::Vector3d position(int frame) const { return pose(frame).head<3>(); }
  Eigen::Vector3d com() { return model::center_of_mass(model, data); }
};

// Sole poses (x y z roll pitch yaw) in half-sitting.
Vector6d half_sitting_sole(const std::string& contact) {
  const model::Robot& robot = hrp2();
  Kinematics kin(robot.model);
  model::Data& data = kin.data;
  model::forward_kinematics<double>(robot.model, data, robot.half_sitting_base, robot.half_sitting);
  return kin.pose(robot.contact(contact).frame);
}

ContactBody contact_body(const std::string& name) {
  const model::ContactSurface& surface = hrp2().contact(name);
  ContactBody body;
  body.name = surface.name;
  body.link = surface.link;
  body.frame = surface.frame;
  body.points = surface.points;
  body.planar = surface.type == model::ContactType::planar;
  body.friction = surface.friction;
  return body;
}

// A scenario with both feet (contacts 0: right_foot, 1: left_foot); placements and phases are
// added by the caller, then finish() derives first/last phases.
Scenario feet_scenario() {
  Scenario s;
  s.name = "test";
  s.robot = hrp2();
  s.initial_joints = s.robot.half_sitting;
  s.locked.assign(static_cast<std::size_t>(s.joint_count()), false);
  s.contacts = {contact_body("right_foot"), contact_body("left_foot")};
  return s;
}

int add_placement(Scenario& s, const std::string& name, int body, double dx) {
  Placement p;
  p.name = name;
  p.body = body;
  p.target = half_sitting_sole(body == 0 ? "right_foot" : "left_foot");
  p.target(0) += dx;
  s.placements.push_back(p);
  return static_cast<int>(s.placements.size()) - 1;
}

void add_phase(Scenario& s, std::vector<int> placements, double duration_s = 1.0) {
  Phase phase;
  phase.placements = std::move(placements);
  phase.duration_initial_s = duration_s;
  s.phases.push_back(phase);
  // The contiguous run of phases of every placement (what the scenario reader derives).
  for (Placement& placement : s.placements) {
    placement.first_phase = -1;
    placement.last_phase = -1;
  }
  for (int k = 0; k < static_cast<int>(s.phases.size()); ++k)
    for (int p : s.phases[static_cast<std::size_t>(k)].placements) {
      Placement& placement = s.placements[static_cast<std::size_t>(p)];
      if (placement.first_phase < 0) placement.first_phase = k;
      placement.last_phase = k;
    }
}

// Both feet, then the left foot alone (the right foot lifted off).
Scenario weight_shift() {
  Scenario s = feet_scenario();
  const int rf0 = add_placement(s, "rf0", 0, 0.0);
  const int lf0 = add_placement(s, "lf0", 1, 0.0);
  add_phase(s, {rf0, lf0});
  add_phase(s, {lf0});
  return s;
}

// DS, SS (right foot swings 0.15 m forward), DS, SS (left foot 0.15 m past it), DS, … with
// `steps` steps (2 steps: 5 phases; 4 steps: 9 phases).
Scenario walk(int steps, double step_m = 0.15) {
  Scenario s = feet_scenario();
  int right = add_placement(s, "rf0", 0, 0.0);
  int left = add_placement(s, "lf0", 1, 0.0);
  add_phase(s, {right, left});
  double ahead = 0.0;
  for (int step = 0; step < steps; ++step) {
    const bool right_moves = step % 2 == 0;
    ahead += step_m;
    add_phase(s, {right_moves ? left : right}, 0.8);
    const std::string name = (right_moves ? "rf" : "lf") + std::to_string(step / 2 + 1);
    const int next = add_placement(s, name, right_moves ? 0 : 1, ahead);
    (right_moves ? right : left) = next;
    add_phase(s, {right, left});
  }
  return s;
}

// The support polygon of placements, in the ground plane, from the contact points at x.
bool inside_support(Kinematics& kin, const Scenario& s, const std::vector<int>& placements,
                    const Eigen::Vector2d& point) {
  std::vector<Eigen::Vector2d> corners;
  for (int p : placements)
    for (int frame : s.contacts[static_cast<std::size_t>(s.placements[p].body)].points)
      corners.push_back(kin.position(frame).head<2>());
  // Convex (the corners of at most two rectangles): inside iff on the inner side of every hull
  // edge; test against every pair's line that has all corners on one side.
  for (std::size_t a = 0; a < corners.size(); ++a)
    for (std::size_t b = 0; b < corners.size(); ++b) {
      if (a == b) continue;
      const Eigen::Vector2d edge = corners[b] - corners[a];
      const auto side = [&](const Eigen::Vector2d& q) {
        return edge.x() * (q - corners[a]).y() - edge.y() * (q - corners[a]).x();
      };
      bool hull_edge = true;
      for (const auto& c : corners)
        if (side(c) < -1e-12) hull_edge = false;
      if (hull_edge && side(point) < 0.0) return false;
    }
  return true;
}

double orientation_distance(const Vector6d& a, const Vector6d& b) {
  const Eigen::Matrix3d Ra = model::rpy_to_matrix(a(3), a(4), a(5));
  const Eigen::Matrix3d Rb = model::rpy_to_matrix(b(3), b(4), b(5));
  return Eigen::AngleAxisd(Ra * Rb.transpose()).angle();
}

// Every control point of every phase: its active placements (and for p_6..p_8 the next phase's)
// within kTolerance of their targets.
void expect_placements_kept(const Scenario& s, const InitialGuess& guess) {
  Kinematics kin(s.robot.model);
  const int phases = static_cast<int>(s.phases.size());
  for (int k = 0; k < phases; ++k)
    for (int j = 0; j < kControlPointsPerPhase; ++j) {
      kin.at(guess.control_points[static_cast<std::size_t>(k)].col(j));
      std::vector<int> imposed = s.phases[static_cast<std::size_t>(k)].placements;
      if (j >= 6 && k + 1 < phases)
        for (int p : s.phases[static_cast<std::size_t>(k + 1)].placements) imposed.push_back(p);
      if (j < 3 && k > 0)
        for (int p : s.phases[static_cast<std::size_t>(k - 1)].placements) imposed.push_back(p);
      for (int p : imposed) {
        const Vector6d pose =
            kin.pose(s.contacts[static_cast<std::size_t>(s.placements[p].body)].frame);
        const Vector6d& target = guess.placements[static_cast<std::size_t>(p)];
        EXPECT_LT((pose.head<3>() - target.head<3>()).norm(), kTolerance)
            << "phase " << k << ", control point " << j << ", placement " << s.placements[p].name;
        EXPECT_LT(orientation_distance(pose, target), kTolerance)
            << "phase " << k << ", control point " << j << ", placement " << s.placements[p].name;
      }
    }
}

// p_0..p_2 of phase k+1 are the continuity map of p_6..p_8 of phase k, and with p_6 = p_7 = p_8
// they are all equal (at rest at the transition).
void expect_continuity_and_rest(const Scenario& s, const InitialGuess& guess) {
  for (std::size_t k = 0; k < s.phases.size(); ++k) {
    const Eigen::MatrixXd& points = guess.control_points[k];
    ASSERT_EQ(points.rows(), s.coordinate_count());
    ASSERT_EQ(points.cols(), kControlPointsPerPhase);
    EXPECT_LT((points.col(7) - points.col(6)).norm(), 1e-15) << "phase " << k;
    EXPECT_LT((points.col(8) - points.col(6)).norm(), 1e-15) << "phase " << k;
    if (k == 0) {
      for (int j = 0; j < 3; ++j)
        EXPECT_LT((points.col(j) - guess.initial_coordinates).norm(), 1e-15);
      continue;
    }
    const Eigen::MatrixXd& before = guess.control_points[k - 1];
    const Eigen::Matrix3d C = continuity_map(guess.durations_s[k - 1], guess.durations_s[k]).C;
    const Eigen::MatrixXd expected = before.rightCols<3>() * C.transpose();
    EXPECT_LT((points.leftCols<3>() - expected).norm(), 1e-12) << "phase " << k;
    for (int j = 0; j < 3; ++j)
      EXPECT_LT((points.col(j) - before.col(8)).norm(), 1e-12) << "phase " << k << ", p" << j;
  }
  // The same trajectory as SplineTrajectory builds it from the free control points.
  std::vector<Eigen::MatrixXd> free;
  for (std::size_t k = 0; k < guess.control_points.size(); ++k)
    free.push_back(k == 0 ? guess.control_points[k] : guess.control_points[k].rightCols<6>());
  const SplineTrajectory trajectory(s.coordinate_count(), guess.durations_s, free);
  for (std::size_t k = 0; k < guess.control_points.size(); ++k)
    EXPECT_LT((trajectory.control_points(static_cast<int>(k)) - guess.control_points[k]).norm(),
              1e-12);
}

void expect_joint_limits(const Scenario& s, const InitialGuess& guess) {
  const model::Model& model = s.robot.model;
  for (std::size_t k = 0; k < guess.control_points.size(); ++k)
    for (int j = 0; j < kControlPointsPerPhase; ++j)
      for (int q = 0; q < s.joint_count(); ++q) {
        const double value = guess.control_points[k](kBaseCoordinates + q, j);
        const model::JointLimits& limits = model.limits[static_cast<std::size_t>(q)];
        // The guess keeps 0.05 rad from each limit (unless the initial posture is closer).
        const double margin = 0.05 - 1e-12;
        EXPECT_GE(value, std::min(limits.position_min + margin, s.initial_joints(q)))
            << model.bodies[static_cast<std::size_t>(q) + 1].joint_name;
        EXPECT_LE(value, std::max(limits.position_max - margin, s.initial_joints(q)))
            << model.bodies[static_cast<std::size_t>(q) + 1].joint_name;
        if (s.locked[static_cast<std::size_t>(q)]) {
          EXPECT_NEAR(value, s.initial_joints(q), 1e-14);  // shared points: C rounds
        }
      }
}

// Lowest contact point of a body at x.
double lowest_point(Kinematics& kin, const ContactBody& body, const Eigen::VectorXd& x) {
  kin.at(x);
  double z = std::numeric_limits<double>::infinity();
  for (int frame : body.points) z = std::min(z, kin.position(frame).z());
  return z;
}

TEST(InitialBase, PutsTheFirstPlanarPlacementOnItsTarget) {
  Scenario s = weight_shift();
  // Move and turn the stance: the base follows.
  s.placements[0].target(0) += 1.0;
  s.placements[0].target(5) = 0.3;
  const Vector6d base = initial_base_coordinates(s);
  Eigen::VectorXd x(s.coordinate_count());
  for (int i = 0; i < kBaseCoordinates; ++i) x(i) = base(i);
  x.tail(s.joint_count()) = s.initial_joints;
  Kinematics kin(s.robot.model);
  kin.at(x);
  const Vector6d pose = kin.pose(s.contacts[0].frame);
  EXPECT_LT((pose.head<3>() - s.placements[0].target.head<3>()).norm(), 1e-12);
  EXPECT_LT(orientation_distance(pose, s.placements[0].target), 1e-12);
  // With the half-sitting targets it is the half-sitting base.
  const Vector6d standing = initial_base_coordinates(weight_shift());
  EXPECT_LT((standing.head<3>() - s.robot.half_sitting_base.p).norm(), 1e-9);
  EXPECT_LT(standing.tail<3>().norm(), 1e-9);
}

TEST(QuasiStaticGuess, WeightShiftKeepsTheFeetAndEndsOverTheLeftFoot) {
  const Scenario s = weight_shift();
  const InitialGuess guess = quasi_static_guess(s);
  ASSERT_EQ(guess.control_points.size(), 2u);
  expect_placements_kept(s, guess);
  expect_continuity_and_rest(s, guess);
  expect_joint_limits(s, guess);
  Kinematics kin(s.robot.model);
  // At rest at the end of phase 0 and throughout phase 1, the CoM is over the left foot.
  for (std::size_t k = 0; k < 2; ++k)
    for (int j = k == 0 ? 6 : 0; j < kControlPointsPerPhase; ++j) {
      kin.at(guess.control_points[k].col(j));
      EXPECT_TRUE(inside_support(kin, s, {1}, kin.com().head<2>()))
          << "phase " << k << ", control point " << j << ": CoM " << kin.com().transpose();
    }
  // The right foot is lifted off in phase 1.
  for (int j = 4; j < kControlPointsPerPhase; ++j)
    EXPECT_GE(lowest_point(kin, s.contacts[0], guess.control_points[1].col(j)), s.swing_clearance_m)
        << "control point " << j;
}

TEST(QuasiStaticGuess, TwoStepWalk) {
  Scenario s = walk(2);
  // A locked joint (the right gripper) stays where it starts.
  s.locked[static_cast<std::size_t>(s.robot.model.joint_index("RARM_JOINT6"))] = true;
  const InitialGuess guess = quasi_static_guess(s);
  ASSERT_EQ(guess.control_points.size(), 5u);
  expect_placements_kept(s, guess);
  expect_continuity_and_rest(s, guess);
  expect_joint_limits(s, guess);

  Kinematics kin(s.robot.model);
  // In single support (phases 1 and 3) the CoM is over the stance foot at every control point,
  // and also at the end of the double support before it.
  for (int k : {1, 3}) {
    const std::vector<int>& stance = s.phases[static_cast<std::size_t>(k)].placements;
    for (int j = 0; j < kControlPointsPerPhase; ++j) {
      kin.at(guess.control_points[static_cast<std::size_t>(k)].col(j));
      EXPECT_TRUE(inside_support(kin, s, stance, kin.com().head<2>()))
          << "phase " << k << ", control point " << j << ": CoM " << kin.com().transpose();
    }
    kin.at(guess.control_points[static_cast<std::size_t>(k - 1)].col(8));
    EXPECT_TRUE(inside_support(kin, s, stance, kin.com().head<2>())) << "end of phase " << k - 1;
  }
  // In every phase, the CoM stays over that phase's support.
  for (std::size_t k = 0; k < s.phases.size(); ++k)
    for (int j = 0; j < kControlPointsPerPhase; ++j) {
      kin.at(guess.control_points[k].col(j));
      EXPECT_TRUE(inside_support(kin, s, s.phases[k].placements, kin.com().head<2>()))
          << "phase " << k << ", control point " << j;
    }

  // The swing foot is above the clearance at mid-phase, on the control points j = 4, 5 and on the
  // spline itself at t = T/2.
  std::vector<Eigen::MatrixXd> free;
  for (std::size_t k = 0; k < guess.control_points.size(); ++k)
    free.push_back(k == 0 ? guess.control_points[k] : guess.control_points[k].rightCols<6>());
  const SplineTrajectory trajectory(s.coordinate_count(), guess.durations_s, free);
  for (const auto& [k, swing] : {std::pair{1, 0}, std::pair{3, 1}}) {
    const ContactBody& body = s.contacts[static_cast<std::size_t>(swing)];
    for (int j : {4, 5})
      EXPECT_GE(lowest_point(kin, body, guess.control_points[static_cast<std::size_t>(k)].col(j)),
                s.swing_clearance_m)
          << "phase " << k << ", control point " << j;
    Eigen::VectorXd q, dq, ddq;
    trajectory.evaluate(trajectory.start_time(k) + 0.5 * trajectory.duration(k), q, dq, ddq);
    const double z = lowest_point(kin, body, q);
    EXPECT_GE(z, s.swing_clearance_m) << "phase " << k << " at mid-phase";
    std::cout << "phase " << k << ": " << body.name << " lowest point " << z << " m at mid-phase\n";
  }
  // Fully imposed placements are returned unchanged.
  for (std::size_t p = 0; p < s.placements.size(); ++p)
    EXPECT_EQ(guess.placements[p], s.placements[p].target) << s.placements[p].name;
}

TEST(QuasiStaticGuess, FreeComponentsAreChosenOnceAndHeld) {
  Scenario s = walk(2);
  // rf1 anywhere along x and in yaw: the guess chooses them at the landing, then holds them.
  Placement& rf1 = s.placements[2];
  ASSERT_EQ(rf1.name, "rf1");
  rf1.kappa[px] = false;
  rf1.kappa[yaw] = false;
  const InitialGuess guess = quasi_static_guess(s);
  const Vector6d& chosen = guess.placements[2];
  for (int i : {py, pz, roll, pitch}) EXPECT_EQ(chosen(i), rf1.target(i));
  // Near the values the scenario gives as their guess (reachable here).
  EXPECT_NEAR(chosen(px), rf1.target(px), 1e-3);
  EXPECT_NEAR(chosen(yaw), rf1.target(yaw), 1e-3);
  expect_placements_kept(s, guess);  // against the chosen pose, in all of rf1's phases
  std::cout << "rf1 chosen at x = " << chosen(px) << " m (given " << rf1.target(px)
            << "), yaw = " << chosen(yaw) << " rad\n";
}

TEST(QuasiStaticGuess, HandOnATableWherever) {
  // Both feet; the right hand (a point contact) rests on a table 0.1 m in front of where it hangs,
  // anywhere in x and y (κ = 0; a point contact imposes no orientation), then lets go.
  Scenario s = feet_scenario();
  s.contacts.push_back(contact_body("right_hand"));
  const int rf0 = add_placement(s, "rf0", 0, 0.0);
  const int lf0 = add_placement(s, "lf0", 1, 0.0);
  Placement hand;
  hand.name = "table";
  hand.body = 2;
  {
    Kinematics kin(s.robot.model);
    model::forward_kinematics<double>(s.robot.model, kin.data, s.robot.half_sitting_base,
                                      s.robot.half_sitting);
    hand.target.head<3>() = kin.position(s.contacts[2].frame) + Eigen::Vector3d(0.15, 0.0, 0.05);
  }
  hand.kappa = {false, false, true, false, false, false};
  s.placements.push_back(hand);
  add_phase(s, {rf0, lf0});
  add_phase(s, {rf0, lf0, 2});
  add_phase(s, {rf0, lf0});
  const InitialGuess guess = quasi_static_guess(s);
  expect_placements_kept(s, guess);
  expect_continuity_and_rest(s, guess);
  expect_joint_limits(s, guess);
  const Vector6d& chosen = guess.placements[2];
  EXPECT_EQ(chosen(pz), hand.target(pz));
  EXPECT_NEAR(chosen(px), hand.target(px), 1e-3);  // the scenario's guess, reachable
  EXPECT_NEAR(chosen(py), hand.target(py), 1e-3);
}

TEST(QuasiStaticGuess, TurningStep) {
  // The right foot steps 0.1 m forward turned 0.3 rad outwards: the swing foot turns on the way.
  Scenario s = walk(2, 0.1);
  s.placements[2].target(yaw) = -0.3;
  s.placements[3].target(yaw) = -0.3;  // the left foot follows, parallel
  const InitialGuess guess = quasi_static_guess(s);
  expect_placements_kept(s, guess);
  expect_continuity_and_rest(s, guess);
  expect_joint_limits(s, guess);
  // Halfway through its swing (control point 4) the right foot has turned about halfway.
  Kinematics kin(s.robot.model);
  kin.at(guess.control_points[1].col(4));
  EXPECT_NEAR(kin.pose(s.contacts[0].frame)(yaw), -0.15, 0.02);
}

TEST(QuasiStaticGuess, UnreachablePlacementIsNamed) {
  Scenario s = walk(2);
  s.placements[3].target(0) += 1.0;  // lf1, 1 m further
  ASSERT_EQ(s.placements[3].name, "lf1");
  try {
    (void)quasi_static_guess(s);
    FAIL() << "expected an error";
  } catch (const std::runtime_error& error) {
    const std::string message = error.what();
    std::cout << message << "\n";
    EXPECT_NE(message.find("placement lf1"), std::string::npos) << message;
    EXPECT_NE(message.find("left_foot"), std::string::npos) << message;
    EXPECT_NE(message.find("phase 3, control point 6"), std::string::npos) << message;  // landing
    EXPECT_NE(message.find("out of reach"), std::string::npos) << message;
  }
}

TEST(QuasiStaticGuess, InitialPostureOffAPlacementIsNamed) {
  Scenario s = weight_shift();
  s.placements[1].target(1) += 0.05;  // lf0 5 cm off where the initial posture puts the foot
  try {
    (void)quasi_static_guess(s);
    FAIL() << "expected an error";
  } catch (const std::runtime_error& error) {
    const std::string message = error.what();
    EXPECT_NE(message.find("placement lf0"), std::string::npos) << message;
    EXPECT_NE(message.find("initial posture"), std::string::npos) << message;
  }
}

TEST(QuasiStaticGuess, NinePhaseWalkTime) {
  const Scenario s = walk(4);
  ASSERT_EQ(s.phases.size(), 9u);
  const auto start = std::chrono::steady_clock::now();
  const InitialGuess guess = quasi_static_guess(s);
  const double ms =
      std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start).count();
  std::cout << "quasi_static_guess, 9-phase walk (4 steps of 0.15 m): " << ms << " ms\n";
  expect_placements_kept(s, guess);
  expect_continuity_and_rest(s, guess);
  expect_joint_limits(s, guess);
}

}  // namespace
}  // namespace mcpc::planner
