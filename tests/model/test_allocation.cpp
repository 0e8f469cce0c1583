// The algorithms allocate nothing once the Data exists (tests/support/alloc_counter.hpp).
#include <gtest/gtest.h>

#include <atomic>
#include <cstdlib>
#include <memory>
#include <new>
#include <random>

#include "alloc_counter.hpp"
#include "mcpc/model/algorithms.hpp"
#include "mcpc/model/robot.hpp"

namespace {

using namespace mcpc::model;

TEST(Allocation, AlgorithmsAllocateNothingAfterDataIsMade) {
  MCPC_SKIP_WITHOUT_ALLOCATION_COUNTING();
  const Robot robot = load_robot(std::string(MCPC_CONFIG_DIR) + "/robots/hrp2/hrp2.yaml");
  const Model& model = robot.model;
  Data data(model);
  const int n = model.joint_count();
  Eigen::VectorXd dq = Eigen::VectorXd::Constant(n, 0.3), ddq = Eigen::VectorXd::Constant(n, -0.2);
  Eigen::MatrixXd J(6, model.velocity_dimension());
  std::vector<ContactPoint> contacts(8);
  std::vector<Eigen::Vector3d> forces(8);
  std::vector<PointForce> external(8);
  const auto& right = robot.contact("right_foot").points;
  const auto& left = robot.contact("left_foot").points;
  BaseState base = robot.half_sitting_base;
  base.w = Eigen::Vector3d(0.1, 0.2, 0.3);

  mcpc::testing::CountAllocations counter;
  for (int repeat = 0; repeat < 10; ++repeat) {
    rnea(model, data, base, robot.half_sitting, dq, ddq);
    for (int k = 0; k < 8; ++k) {
      const int frame = k < 4 ? right[k] : left[k - 4];
      frame_pose(model, data, frame, contacts[k].R_world, contacts[k].p_world);
      frame_jacobian(model, data, frame, J);
      external[k].frame = frame;
    }
    (void)center_of_mass(model, data);
    const bool ok = distribute_contact_forces<double>(contacts, base.p, data.base_force_world,
                                                      data.base_moment_world, forces);
    for (int k = 0; k < 8; ++k) external[k].f_world = contacts[k].R_world * forces[k];
    rnea(model, data, base, robot.half_sitting, dq, ddq, external);
    ASSERT_TRUE(ok);
  }
  EXPECT_EQ(counter.allocations(), 0u);
}

TEST(Allocation, TheCounterSeesEigenAndOperatorNew) {
  MCPC_SKIP_WITHOUT_ALLOCATION_COUNTING();
  mcpc::testing::CountAllocations counter;
  Eigen::VectorXd x = Eigen::VectorXd::Random(100);
  auto owned = std::make_unique<int>(3);
  EXPECT_GE(counter.allocations(), 2u);
  EXPECT_NE(x.data(), nullptr);
  EXPECT_EQ(*owned, 3);
}

}  // namespace
