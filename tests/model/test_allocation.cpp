// The algorithms allocate nothing once the Data exists: a malloc that counts.
#include <gtest/gtest.h>

#include <atomic>
#include <cstdlib>
#include <memory>
#include <new>
#include <random>

#include "mcpc/model/algorithms.hpp"
#include "mcpc/model/robot.hpp"

namespace {
std::atomic<long> allocations{0};
}

// Every heap allocation of the process goes through malloc and its relatives (operator new and
// Eigen's aligned allocator included): interpose them and count, on top of glibc's own.
// AddressSanitizer owns the allocator, so there counting is left to the ordinary build.
#ifndef __SANITIZE_ADDRESS__
extern "C" {
void* __libc_malloc(std::size_t);
void* __libc_calloc(std::size_t, std::size_t);
void* __libc_realloc(void*, std::size_t);
void* __libc_memalign(std::size_t, std::size_t);

void* malloc(std::size_t size) {
  allocations.fetch_add(1, std::memory_order_relaxed);
  return __libc_malloc(size);
}
void* calloc(std::size_t count, std::size_t size) {
  allocations.fetch_add(1, std::memory_order_relaxed);
  return __libc_calloc(count, size);
}
void* realloc(void* pointer, std::size_t size) {
  allocations.fetch_add(1, std::memory_order_relaxed);
  return __libc_realloc(pointer, size);
}
void* aligned_alloc(std::size_t alignment, std::size_t size) {
  allocations.fetch_add(1, std::memory_order_relaxed);
  return __libc_memalign(alignment, size);
}
void* memalign(std::size_t alignment, std::size_t size) {
  allocations.fetch_add(1, std::memory_order_relaxed);
  return __libc_memalign(alignment, size);
}
int posix_memalign(void** out, std::size_t alignment, std::size_t size) {
  allocations.fetch_add(1, std::memory_order_relaxed);
  *out = __libc_memalign(alignment, size);
  return *out ? 0 : 12;  // ENOMEM
}
}
#endif  // __SANITIZE_ADDRESS__

namespace {

using namespace mcpc::model;

TEST(Allocation, AlgorithmsAllocateNothingAfterDataIsMade) {
#ifdef __SANITIZE_ADDRESS__
  GTEST_SKIP() << "allocation counting needs the ordinary allocator (not under AddressSanitizer)";
#endif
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

TEST(Allocation, TheCounterSeesEigenAndOperatorNew) {
#ifdef __SANITIZE_ADDRESS__
  GTEST_SKIP() << "allocation counting needs the ordinary allocator (not under AddressSanitizer)";
#endif
  const long before = allocations.load();
  Eigen::VectorXd x = Eigen::VectorXd::Random(100);
  auto owned = std::make_unique<int>(3);
  EXPECT_GE(allocations.load() - before, 2);
  EXPECT_NE(x.data(), nullptr);
  EXPECT_EQ(*owned, 3);
}

}  // namespace
