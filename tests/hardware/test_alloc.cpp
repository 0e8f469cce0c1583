// The servo cycle allocates nothing: tests/support/alloc_counter.hpp counts the heap allocations
// of this thread in the span under test (the drive simulator's own thread is not counted).
#include <gtest/gtest.h>

#include <atomic>
#include <cstdlib>
#include <new>
#include <vector>

#include "alloc_counter.hpp"
#include "can_rig.hpp"
#if defined(MCPC_HARDWARE_HAS_MOCK)
#include "mcpc/hardware/estimation/base_estimator.hpp"
#include "mcpc/hardware/mock/mujoco_robot.hpp"
#include "mcpc/model/robot.hpp"
#endif

namespace mcpc::hardware {
namespace {

using ::mcpc::testing::CountAllocations;

TEST(Allocation, CounterWorks) {
  MCPC_SKIP_WITHOUT_ALLOCATION_COUNTING();
  std::uint64_t counted = 0;
  {
    CountAllocations counter;
    std::vector<int>* volatile p = new std::vector<int>(3);
    counted = counter.allocations();
    delete p;
  }
  EXPECT_EQ(counted, 2u);  // the vector and its buffer
}

TEST(Allocation, CanServoCycleAllocatesNothing) {
  MCPC_SKIP_WITHOUT_ALLOCATION_COUNTING();
  testing::CanRig rig(testing::test_config(0.05), /*threaded=*/true);
  rig.bring_up();
  ASSERT_EQ(rig.iface->state(), LifecycleState::active);
  long cycles = 0;
  std::uint64_t in_cycles = 0;
  for (int k = 0; k < 200; ++k) {
    CountAllocations counter;  // only this thread, only the cycle (not the drive simulator)
    const Result waited = rig.iface->wait_for_period();
    const Result read = rig.iface->read(rig.state);
    rig.command.position_rad[3] = rig.state.position_rad[3];
    const Result written = rig.iface->write(rig.command);
    in_cycles += counter.allocations();
    (void)waited;
    (void)read;
    (void)written;
    ++cycles;
  }
  EXPECT_EQ(cycles, 200);
  EXPECT_EQ(in_cycles, 0u) << "allocations in 200 servo cycles";
  // The error path allocates nothing either.
  CountAllocations stop_counter;
  rig.iface->request_stop();
  for (int k = 0; k < 50; ++k) {
    (void)rig.iface->wait_for_period();
    (void)rig.iface->read(rig.state);
    (void)rig.iface->write(rig.command);
  }
  EXPECT_EQ(stop_counter.allocations(), 0u) << "allocations on the controlled-stop path";
}

#if defined(MCPC_HARDWARE_HAS_MOCK)
TEST(Allocation, MockServoCycleAllocatesNothing) {
  MCPC_SKIP_WITHOUT_ALLOCATION_COUNTING();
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
  std::uint64_t counted = 0;
  {
    CountAllocations counter;
    for (int k = 0; k < 200; ++k) {
      (void)hw.wait_for_period();  // 5 physics steps with the PD servos
      (void)hw.read(state);
      (void)hw.write(command);
    }
    counted = counter.allocations();
  }
  EXPECT_EQ(hw.state(), LifecycleState::active);
  EXPECT_EQ(counted, 0u) << "allocations in 200 mock servo cycles";
}

// The robot side's sensor reads and the base estimator on the servo thread: nothing allocated,
// through the crane's release, the noise generator and the contact changes of touch-down.
TEST(Allocation, SensorReadsAndTheEstimatorAllocateNothing) {
  MCPC_SKIP_WITHOUT_ALLOCATION_COUNTING();
  mock::MockOptions options =
      mock::load_mock_options(std::string(MCPC_CONFIG_DIR) + "/hardware/mock.yaml");
  options.crane_release_after_s = 0.3;
  options.crane_lower_s = 0.2;
  const model::Robot robot = model::load_robot(options.robot_yaml);
  auto backend = std::make_unique<mock::MockBackend>(options);
  SafetyConfig safety = backend->robot().servo_map().safety;
  safety.servo_on_ramp_s = 0.2;
  const auto gains = backend->robot().gains();
  HardwareInterface hw(std::move(backend), safety);
  hw.set_gains(gains);
  hw.configure();
  BaseEstimator estimator(robot, hw.joint_names(), *hw.sensors());
  JointState state = hw.make_state();
  SensorState sensors = hw.make_sensor_state();
  BaseSample truth;
  (void)hw.wait_for_period();
  ASSERT_EQ(hw.read(state), Result::ok);
  ASSERT_TRUE(hw.base_truth(truth));  // sizes the sample
  ASSERT_EQ(hw.activate(), Result::ok);
  std::uint64_t counted = 0;
  int ok = 0;
  {
    CountAllocations counter;
    for (int k = 0; k < 300; ++k) {
      (void)hw.wait_for_period();
      (void)hw.read(state);
      if (hw.read_sensors(sensors) == Result::ok &&
          estimator.update(state, sensors, hw.period_s()) == Result::ok) {
        ++ok;
      }
      (void)hw.base_truth(truth);
    }
    counted = counter.allocations();
  }
  EXPECT_EQ(ok, 300);
  EXPECT_TRUE(estimator.estimate().contacts[0].in_contact);
  EXPECT_EQ(counted, 0u) << "allocations in 300 cycles of sensor reads and estimates";
}
#endif

}  // namespace
}  // namespace mcpc::hardware
