// The mock robot behind its HardwareInterface for tests: servo-on with a 1 s ramp, the command
// held at the measured posture, one cycle per servo period (read, optionally the sensors, write).
#pragma once

#include <gtest/gtest.h>

#include <memory>

#include "mcpc/hardware/hardware_interface.hpp"
#include "mcpc/hardware/mock/mujoco_robot.hpp"

namespace mcpc::hardware::mock::test {

struct MockRig {
  // `with_sensors`: every cycle also reads the sensors into `sensors`.
  explicit MockRig(const MockOptions& o, bool with_sensors = false) : read_sensors(with_sensors) {
    auto b = std::make_unique<MockBackend>(o);
    backend = b.get();
    SafetyConfig safety = b->robot().servo_map().safety;
    safety.servo_on_ramp_s = 1.0;
    iface = std::make_unique<HardwareInterface>(std::move(b), safety);
    iface->set_gains(backend->robot().gains());
    iface->configure();
    state = iface->make_state();
    if (read_sensors) sensors = iface->make_sensor_state();
    command = iface->make_command();
    (void)iface->wait_for_period();
    EXPECT_EQ(iface->read(state), Result::ok);
    EXPECT_EQ(iface->activate(), Result::ok);
    command.position_rad = state.position_rad;
  }
  Result cycle() {
    (void)iface->wait_for_period();
    Result r = iface->read(state);
    if (r == Result::ok && read_sensors) r = iface->read_sensors(sensors);
    if (r != Result::ok) return r;
    return iface->write(command);
  }
  Result run(double seconds) {
    for (int k = 0; k < static_cast<int>(seconds / iface->period_s()); ++k) {
      if (const Result r = cycle(); r != Result::ok) return r;
    }
    return Result::ok;
  }
  bool read_sensors = false;
  MockBackend* backend = nullptr;
  std::unique_ptr<HardwareInterface> iface;
  JointState state;
  SensorState sensors;
  JointCommand command;
};

}  // namespace mcpc::hardware::mock::test
