// The dynamics against an independent implementation (MuJoCo's inverse dynamics), Jacobians
// against finite differences, the contact-force distribution against its defining equations.
#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <fstream>
#include <iostream>
#include <random>
#include <sstream>

#include "mcpc/model/algorithms.hpp"
#include "mcpc/model/robot.hpp"
#include "mcpc/model/urdf.hpp"
#include "mujoco_reference.hpp"
#include "random_urdf.hpp"

namespace {

using namespace mcpc::model;

std::string read_file(const std::string& path) {
  std::ifstream file(path);
  std::stringstream text;
  text << file.rdbuf();
  return text.str();
}

Eigen::Matrix3d random_rotation(std::mt19937& rng) {
  std::normal_distribution<double> normal;
  return Eigen::Quaterniond(normal(rng), normal(rng), normal(rng), normal(rng))
      .normalized()
      .toRotationMatrix();
}

Eigen::Vector3d random_vector(std::mt19937& rng, double scale) {
  std::uniform_real_distribution<double> u(-scale, scale);
  return {u(rng), u(rng), u(rng)};
}

Eigen::VectorXd random_vector(std::mt19937& rng, int n, double scale) {
  std::uniform_real_distribution<double> u(-scale, scale);
  Eigen::VectorXd x(n);
  for (int i = 0; i < n; ++i) x(i) = u(rng);
  return x;
}

BaseState random_base(std::mt19937& rng) {
  BaseState base;
  base.R = random_rotation(rng);
  base.p = random_vector(rng, 1.0);
  base.v = random_vector(rng, 2.0);
  base.w = random_vector(rng, 3.0);
  base.a = random_vector(rng, 5.0);
  base.dw = random_vector(rng, 10.0);
  return base;
}

// Compares mcpc's RNEA with MuJoCo's on `samples` random states; relative agreement 1e-9 of the
// largest generalised force (both are exact up to rounding; 1e-9 leaves ~1e6 ulps for 40 bodies).
// Returns the largest relative difference seen.
double expect_matches_mujoco(const std::string& urdf, const Model& model, unsigned seed,
                             int samples) {
  if (model.velocity_dimension() == 0) return 0.0;  // a lone fixed body has nothing to compare
  mcpc::test::MujocoReference mujoco(urdf, model);
  Data data(model);
  std::mt19937 rng(seed);
  const int n = model.joint_count();
  double worst = 0.0;
  for (int sample = 0; sample < samples; ++sample) {
    // A fixed base is the world frame itself (MuJoCo's root is welded at the origin).
    const BaseState base = model.floating_base ? random_base(rng) : BaseState{};
    const Eigen::VectorXd q = random_vector(rng, n, 2.5);
    const Eigen::VectorXd dq = random_vector(rng, n, 3.0);
    const Eigen::VectorXd ddq = random_vector(rng, n, 10.0);
    rnea(model, data, base, q, dq, ddq);
    Eigen::VectorXd ours(model.velocity_dimension());
    if (model.floating_base) {
      ours << data.base_force_world, data.base_moment_world, data.tau;
    } else {
      ours = data.tau;
    }
    const Eigen::VectorXd reference = mujoco.inverse_dynamics(base, q, dq, ddq);
    const double scale = std::max(1.0, reference.cwiseAbs().maxCoeff());
    const double error = (ours - reference).cwiseAbs().maxCoeff() / scale;
    worst = std::max(worst, error);
    EXPECT_LT(error, 1e-9) << model.name << " seed " << seed << " sample " << sample
                           << (model.floating_base ? " floating" : " fixed")
                           << "\nours:   " << ours.transpose()
                           << "\nmujoco: " << reference.transpose();
    if (error >= 1e-9) break;  // one failing state printed is enough
  }
  return worst;
}

TEST(DynamicsAgainstMujoco, RandomTreesFixedAndFloatingBase) {
  double worst = 0.0;
  for (unsigned seed = 1; seed <= 40; ++seed) {
    const int bodies = 1 + static_cast<int>(seed - 1) % 40;
    const std::string urdf = mcpc::test::random_urdf(seed, bodies);
    for (bool floating : {false, true}) {
      const Model model = load_urdf_string(urdf, "random" + std::to_string(seed), {floating, {}});
      worst = std::max(worst, expect_matches_mujoco(urdf, model, 1000 + seed, 20));
    }
  }
  std::cout << "random trees (1-40 bodies, 1600 states): largest relative difference to MuJoCo "
            << worst << "\n";
}

TEST(DynamicsAgainstMujoco, Hrp2FixedAndFloatingBase) {
  const std::string path = std::string(MCPC_CONFIG_DIR) + "/robots/hrp2/hrp2.urdf";
  const std::string urdf = read_file(path);
  for (bool floating : {false, true}) {
    RobotLoadOptions options;
    options.floating_base = floating;
    const Robot robot =
        load_robot(std::string(MCPC_CONFIG_DIR) + "/robots/hrp2/hrp2.yaml", options);
    ASSERT_EQ(robot.model.joint_count(), 30);
    const double worst = expect_matches_mujoco(urdf, robot.model, 7, 200);
    std::cout << "HRP-2 " << (floating ? "floating" : "fixed")
              << " base (200 states): largest relative difference to MuJoCo " << worst << "\n";
  }
}

// Position and orientation error (log of R_b R_aᵀ) between two poses, world frame.
Eigen::Matrix<double, 6, 1> pose_difference(const Eigen::Matrix3d& Ra, const Eigen::Vector3d& pa,
                                            const Eigen::Matrix3d& Rb, const Eigen::Vector3d& pb) {
  const Eigen::AngleAxisd rotation(Rb * Ra.transpose());
  Eigen::Matrix<double, 6, 1> d;
  d << pb - pa, rotation.angle() * rotation.axis();
  return d;
}

TEST(FrameJacobian, MatchesFiniteDifferences) {
  for (unsigned seed = 1; seed <= 20; ++seed) {
    const std::string urdf = mcpc::test::random_urdf(seed, 2 + static_cast<int>(seed));
    for (bool floating : {false, true}) {
      const Model model = load_urdf_string(urdf, "random", {floating, {}});
      Data data(model);
      std::mt19937 rng(seed);
      BaseState base = random_base(rng);
      const Eigen::VectorXd q = random_vector(rng, model.joint_count(), 2.5);
      const int nv = model.velocity_dimension();
      // Central differences: error O(h²) + O(ε/h); h = ε^(1/3) balances them at ~1e-10 relative.
      const double h = 6e-6;
      for (int frame = 0; frame < static_cast<int>(model.frames.size()); ++frame) {
        forward_kinematics(model, data, base, q);
        Eigen::MatrixXd J(6, nv);
        frame_jacobian(model, data, frame, J);
        Eigen::Matrix3d R0;
        Eigen::Vector3d p0;
        frame_pose(model, data, frame, R0, p0);
        for (int k = 0; k < nv; ++k) {
          Eigen::Matrix<double, 6, 1> column;
          Eigen::Matrix3d Rp, Rm;
          Eigen::Vector3d pp, pm;
          for (double sign : {1.0, -1.0}) {
            BaseState b = base;
            Eigen::VectorXd qs = q;
            const int offset = floating ? 6 : 0;
            if (floating && k < 3) b.p(k) += sign * h;
            if (floating && k >= 3 && k < 6) {
              b.R = Eigen::AngleAxisd(sign * h, Eigen::Vector3d::Unit(k - 3)).toRotationMatrix() *
                    base.R;
            }
            if (k >= offset) qs(k - offset) += sign * h;
            forward_kinematics(model, data, b, qs);
            frame_pose(model, data, frame, sign > 0 ? Rp : Rm, sign > 0 ? pp : pm);
          }
          column = pose_difference(Rm, pm, Rp, pp) / (2 * h);
          ASSERT_LT((column - J.col(k)).norm(), 1e-7 * std::max(1.0, column.norm()))
              << "seed " << seed << " frame " << model.frames[frame].name << " column " << k
              << "\nfd: " << column.transpose() << "\nJ:  " << J.col(k).transpose();
        }
      }
    }
  }
}

TEST(CenterOfMass, IsTheMassWeightedMeanOfBodyCentres) {
  const Robot robot = load_robot(std::string(MCPC_CONFIG_DIR) + "/robots/hrp2/hrp2.yaml");
  Data data(robot.model);
  forward_kinematics(robot.model, data, robot.half_sitting_base, robot.half_sitting);
  const Eigen::Vector3d com = center_of_mass(robot.model, data);
  // Static balance: with zero motion the base wrench RNEA needs is the weight through the CoM.
  const Eigen::VectorXd zero = Eigen::VectorXd::Zero(robot.model.joint_count());
  rnea(robot.model, data, robot.half_sitting_base, robot.half_sitting, zero, zero);
  const double weight = robot.model.total_mass() * 9.81;
  EXPECT_NEAR(data.base_force_world.z(), weight, 1e-9 * weight);
  const Eigen::Vector3d expected_moment =
      (com - robot.half_sitting_base.p).cross(Eigen::Vector3d(0, 0, weight));
  EXPECT_LT((data.base_moment_world - expected_moment).norm(), 1e-9 * weight);
}

TEST(ContactForces, BalanceTheBaseExactlyWithTheWeightedLeastNorm) {
  std::mt19937 rng(3);
  for (int trial = 0; trial < 200; ++trial) {
    const int count = 3 + trial % 10;
    std::vector<ContactPoint> contacts(count);
    for (auto& contact : contacts) {
      contact.p_world = random_vector(rng, 0.5);
      contact.R_world = random_rotation(rng);
      contact.share = trial % 3 == 0 && count >= 4 && &contact == &contacts.front()
                          ? 0.0  // a contact carrying no force
                          : std::uniform_real_distribution<double>(0.2, 5.0)(rng);
      contact.alpha = trial % 2 ? 1000.0 : 1.0;
    }
    const Eigen::Vector3d reference = random_vector(rng, 0.3);
    const Eigen::Vector3d force = random_vector(rng, 600.0);
    const Eigen::Vector3d moment = random_vector(rng, 100.0);
    std::vector<Eigen::Vector3d> forces(count);
    ASSERT_TRUE(distribute_contact_forces<double>(contacts, reference, force, moment, forces));
    // Balance: Σ Aᵢ Fᵢ = force, Σ rᵢ × Aᵢ Fᵢ = moment.
    Eigen::Vector3d total_force = Eigen::Vector3d::Zero(), total_moment = Eigen::Vector3d::Zero();
    // Optimality (KKT): Wᵢ Fᵢ = Gᵢᵀ λ for one λ: build G and W and solve for λ by least squares.
    Eigen::MatrixXd G(6, 3 * count);
    Eigen::VectorXd WF(3 * count);
    for (int i = 0; i < count; ++i) {
      const Eigen::Vector3d f_world = contacts[i].R_world * forces[i];
      const Eigen::Vector3d r = contacts[i].p_world - reference;
      total_force += f_world;
      total_moment += r.cross(f_world);
      Eigen::Matrix3d skew;
      skew << 0, -r.z(), r.y(), r.z(), 0, -r.x(), -r.y(), r.x(), 0;
      G.block<3, 3>(0, 3 * i) = contacts[i].R_world;
      G.block<3, 3>(3, 3 * i) = skew * contacts[i].R_world;
      // Wᵢ Fᵢ = Gᵢᵀ λ with Wᵢ = diag(α, α, 1)/σᵢ; for σᵢ = 0 the force is zero instead.
      const double s = contacts[i].share, a = contacts[i].alpha;
      if (s == 0.0) {
        EXPECT_EQ(forces[i].norm(), 0.0);
        G.middleCols<3>(3 * i).setZero();
        WF.segment<3>(3 * i).setZero();
        continue;
      }
      WF.segment<3>(3 * i) =
          Eigen::Vector3d(a * forces[i].x() / s, a * forces[i].y() / s, forces[i].z() / s);
    }
    EXPECT_LT((total_force - force).norm(), 1e-9 * force.norm());
    EXPECT_LT((total_moment - moment).norm(), 1e-9 * (force.norm() + moment.norm()));
    const Eigen::VectorXd lambda = G.transpose().colPivHouseholderQr().solve(WF);
    EXPECT_LT((G.transpose() * lambda - WF).norm(), 1e-8 * WF.norm())
        << "not a weighted least norm";
  }
}

TEST(ContactForces, ReportsASingularConfiguration) {
  // All points on one line cannot resist a moment about that line: Ω is singular.
  std::vector<ContactPoint> contacts(3);
  for (int i = 0; i < 3; ++i) contacts[i].p_world = Eigen::Vector3d(0.1 * i, 0.0, 0.0);
  std::vector<Eigen::Vector3d> forces(3, Eigen::Vector3d::Constant(7.0));
  EXPECT_FALSE(distribute_contact_forces<double>(contacts, Eigen::Vector3d::Zero(),
                                                 Eigen::Vector3d(0, 0, 100),
                                                 Eigen::Vector3d(1, 0, 0), forces));
  EXPECT_EQ(forces[0], Eigen::Vector3d::Constant(7.0)) << "nothing written on failure";
}

TEST(Rnea, ExternalContactForcesRemoveTheBaseWrench) {
  const Robot robot = load_robot(std::string(MCPC_CONFIG_DIR) + "/robots/hrp2/hrp2.yaml");
  const Model& model = robot.model;
  Data data(model);
  std::mt19937 rng(11);
  BaseState base = robot.half_sitting_base;
  base.a = random_vector(rng, 1.0);
  base.dw = random_vector(rng, 1.0);
  const Eigen::VectorXd q = robot.half_sitting;
  const Eigen::VectorXd dq = random_vector(rng, model.joint_count(), 0.5);
  const Eigen::VectorXd ddq = random_vector(rng, model.joint_count(), 2.0);
  rnea(model, data, base, q, dq, ddq);
  const Eigen::VectorXd tau_free = data.tau;
  std::vector<ContactPoint> points;
  std::vector<int> frames;
  for (const auto& name : {"right_foot", "left_foot"}) {
    for (int frame : robot.contact(name).points) {
      Eigen::Matrix3d R;
      Eigen::Vector3d p;
      frame_pose(model, data, frame, R, p);
      points.push_back({p, R, 1.0, 1000.0});
      frames.push_back(frame);
    }
  }
  std::vector<Eigen::Vector3d> local(points.size());
  ASSERT_TRUE(distribute_contact_forces<double>(points, base.p, data.base_force_world,
                                                data.base_moment_world, local));
  std::vector<PointForce> external;
  for (std::size_t i = 0; i < points.size(); ++i)
    external.push_back({frames[i], points[i].R_world * local[i]});
  rnea(model, data, base, q, dq, ddq, external);
  EXPECT_LT(data.base_force_world.norm(), 1e-9 * model.total_mass() * 9.81);
  EXPECT_LT(data.base_moment_world.norm(), 1e-9 * model.total_mass() * 9.81);
  // τ = τ_free − Σ J_iᵀ F_i (the joint rows of eq. 3.3).
  Eigen::VectorXd tau_expected = tau_free;
  Eigen::MatrixXd J(6, model.velocity_dimension());
  for (std::size_t i = 0; i < points.size(); ++i) {
    frame_jacobian(model, data, frames[i], J);
    tau_expected -= J.block(0, 6, 3, model.joint_count()).transpose() * external[i].f_world;
  }
  EXPECT_LT((data.tau - tau_expected).cwiseAbs().maxCoeff(), 1e-9 * tau_free.cwiseAbs().maxCoeff());
}

// rpy_from_matrix inverts rpy_to_matrix for pitch inside (−π/2, π/2), over seeded random angles;
// 1e-12 rad is a few hundred ε, what three trigonometric round trips can lose.
TEST(RollPitchYaw, FromMatrixInvertsToMatrix) {
  std::mt19937 rng(12);
  std::uniform_real_distribution<double> angle(-3.1, 3.1), pitch(-1.5, 1.5);
  for (int trial = 0; trial < 1000; ++trial) {
    const Eigen::Vector3d rpy(angle(rng), pitch(rng), angle(rng));
    const Eigen::Vector3d back =
        mcpc::model::rpy_from_matrix(mcpc::model::rpy_to_matrix(rpy(0), rpy(1), rpy(2)));
    ASSERT_LT((back - rpy).cwiseAbs().maxCoeff(), 1e-12)
        << "trial " << trial << ": rpy " << rpy.transpose();
  }
  // Rounding may push |R(2, 0)| just past 1 at pitch = ±π/2: the pitch stays finite.
  Eigen::Matrix3d R = mcpc::model::rpy_to_matrix(0.0, -M_PI / 2, 0.0);
  R(2, 0) = 1.0 + 1e-15;
  EXPECT_DOUBLE_EQ(mcpc::model::rpy_from_matrix(R)(1), -M_PI / 2);
}

}  // namespace
