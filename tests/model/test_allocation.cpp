// The algorithms allocate nothing once the Data exists: a global operator new that counts.
#include <gtest/gtest.h>

#include <atomic>
#include <cstdlib>
#include <new>
#include <random>

#include "mcpc/model/algorithms.hpp"
#include "mcpc/model/robot.hpp"

namespace {
std::atomic<long> allocations{0};
}

void* operator new(std::size_t size) {
  allocations.fetch_add(1, std::memory_order_relaxed);
  if (void* p = std::malloc(size == 0 ? 1 : size)) return p;
  throw std::bad_alloc();
}
void* operator new[](std::size_t size) {
  return operator new(size);
}
void* operator new(std::size_t size, std::align_val_t alignment) {
  allocations.fetch_add(1, std::memory_order_relaxed);
  const std::size_t a = static_cast<std::size_t>(alignment);
  if (void* p = std::aligned_alloc(a, (size + a - 1) / a * a)) return p;
  throw std::bad_alloc();
}
void operator delete(void* p) noexcept {
  std::free(p);
}
void operator delete[](void* p) noexcept {
  std::free(p);
}
void operator delete(void* p, std::size_t) noexcept {
  std::free(p);
}
void operator delete[](void* p, std::size_t) noexcept {
  std::free(p);
}
void operator delete(void* p, std::align_val_t) noexcept {
  std::free(p);
}
void operator delete(void* p, std::size_t, std::align_val_t) noexcept {
  std::free(p);
}

namespace {

using namespace mcpc::model;

TEST(Allocation, AlgorithmsAllocateNothingAfterDataIsMade) {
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

  const long before = allocations.load();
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
  EXPECT_EQ(allocations.load() - before, 0);
}

}  // namespace
