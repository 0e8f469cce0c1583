// The servo cycle allocates nothing: global operator new is replaced with a counter that counts
// only on the thread and in the span under test (the drive simulator's own work is excluded).
#include <gtest/gtest.h>

#include <atomic>
#include <cstdlib>
#include <new>
#include <vector>

#include "can_rig.hpp"
#if defined(MCPC_HARDWARE_HAS_MOCK)
#include "mcpc/hardware/mock/mujoco_robot.hpp"
#endif

namespace {
thread_local bool counting = false;
std::atomic<long> allocations{0};
}  // namespace

void* operator new(std::size_t size) {
  if (counting) allocations.fetch_add(1);
  if (void* p = std::malloc(size == 0 ? 1 : size)) return p;
  throw std::bad_alloc();
}
void* operator new[](std::size_t size) {
  return operator new(size);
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

namespace mcpc::hardware {
namespace {

TEST(Allocation, CounterWorks) {
  counting = true;
  std::vector<int>* volatile p = new std::vector<int>(3);
  counting = false;
  delete p;
  EXPECT_EQ(allocations.exchange(0), 2);  // the vector and its buffer
}

TEST(Allocation, CanServoCycleAllocatesNothing) {
  testing::CanRig rig(testing::test_config(0.05), /*threaded=*/true);
  rig.bring_up();
  ASSERT_EQ(rig.iface->state(), LifecycleState::active);
  allocations = 0;
  long cycles = 0;
  for (int k = 0; k < 200; ++k) {
    counting = true;
    const Result waited = rig.iface->wait_for_period();
    const Result read = rig.iface->read(rig.state);
    rig.command.position_rad[3] = rig.state.position_rad[3];
    const Result written = rig.iface->write(rig.command);
    counting = false;
    (void)waited;
    (void)read;
    (void)written;
    ++cycles;
  }
  EXPECT_EQ(cycles, 200);
  EXPECT_EQ(allocations.load(), 0) << "allocations in 200 servo cycles";
  // The error path allocates nothing either.
  counting = true;
  rig.iface->request_stop();
  for (int k = 0; k < 50; ++k) {
    (void)rig.iface->wait_for_period();
    (void)rig.iface->read(rig.state);
    (void)rig.iface->write(rig.command);
  }
  counting = false;
  EXPECT_EQ(allocations.load(), 0) << "allocations on the controlled-stop path";
}

#if defined(MCPC_HARDWARE_HAS_MOCK)
TEST(Allocation, MockServoCycleAllocatesNothing) {
  auto options = mock::load_mock_options(std::string(MCPC_CONFIG_DIR) + "/hardware/mock.yaml");
  auto owner = std::make_unique<mock::MockBackend>(options);
  mock::MockBackend& backend = *owner;
  SafetyConfig safety;
  safety.servo_on_ramp_s = 0.1;
  HardwareInterface hw(std::move(owner), safety);
  hw.set_gains(backend.robot().gains());
  hw.configure();
  JointState state = hw.make_state();
  JointCommand command = hw.make_command();
  (void)hw.wait_for_period();
  ASSERT_EQ(hw.read(state), Result::ok);
  ASSERT_EQ(hw.activate(), Result::ok);
  command.position_rad = state.position_rad;
  for (int k = 0; k < 40; ++k) {
    (void)hw.wait_for_period();
    (void)hw.read(state);
    (void)hw.write(command);
  }
  allocations = 0;
  counting = true;
  for (int k = 0; k < 200; ++k) {
    (void)hw.wait_for_period();  // 5 physics steps with the PD servos
    (void)hw.read(state);
    (void)hw.write(command);
  }
  counting = false;
  EXPECT_EQ(hw.state(), LifecycleState::active);
  EXPECT_EQ(allocations.load(), 0) << "allocations in 200 mock servo cycles";
}
#endif

}  // namespace
}  // namespace mcpc::hardware
