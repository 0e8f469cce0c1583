// Test rig: the simulated HRP-2 CAN chain (can::make_simulated_bus: the CAN backend, one socket
// pair per bus, the drive simulator on the other ends) with the backend behind a
// HardwareInterface; the drives are pumped from the test's thread (deterministic) unless
// `threaded`.
#pragma once

#include <memory>
#include <stdexcept>
#include <string>
#include <vector>

#include "mcpc/hardware/can/can_backend.hpp"
#include "mcpc/hardware/can/can_config.hpp"
#include "mcpc/hardware/can/drive_simulator.hpp"
#include "mcpc/hardware/can/simulated_bus.hpp"
#include "mcpc/hardware/hardware_interface.hpp"

namespace mcpc::hardware::testing {

inline can::CanConfig test_config(double ramp_s = 0.05) {
  can::CanConfig config =
      can::load_can_config(std::string(MCPC_CONFIG_DIR) + "/hardware/hrp2.yaml");
  config.safety.servo_on_ramp_s = ramp_s;
  return config;
}

// Half-sitting, in the configuration's joint order (docs/architecture.md, "The robot").
inline std::vector<double> half_sitting() {
  return {0,         0,        -0.453786, 0.872665,  -0.418879, 0,  0,   0,
          -0.453786, 0.872665, -0.418879, 0,         0,         0,  0,   0,
          0.261799,  -0.17453, 0,         -0.523599, 0,         0,  0.1, 0.261799,
          0.17453,   0,        -0.523599, 0,         0,         0.1};
}

struct CanRig {
  explicit CanRig(can::CanConfig config, bool threaded = false, bool check_bus_load = true)
      : config_(config) {
    can::SimulatedBus bus = can::make_simulated_bus(config, nullptr, half_sitting());
    master_fds = bus.backend_fds;
    simulator = std::move(bus.drives);
    std::unique_ptr<can::CanBackend> backend = std::move(bus.backend);
    can_backend = backend.get();
    can_backend->set_bus_load_check(check_bus_load);
    iface = std::make_unique<HardwareInterface>(std::move(backend), config.safety);
    iface->set_gains(config.joint_gains());
    iface->configure();
    state = iface->make_state();
    command = iface->make_command();
    if (threaded) simulator->start();
    threaded_ = threaded;
  }
  ~CanRig() { simulator->stop(); }

  // One servo cycle without a caller command.
  Result cycle() {
    const Result waited = iface->wait_for_period();
    if (!threaded_) simulator->process();
    const Result r = iface->read(state);
    if (!threaded_) simulator->process();  // heartbeats, late frames due
    return r != Result::ok ? r : (waited == Result::deadline_missed ? Result::ok : waited);
  }
  // One cycle writing `command` after reading.
  Result cycle_write() {
    const Result r = cycle();
    if (r != Result::ok) return r;
    return iface->write(command);
  }
  // Powers up, reads a state, servos on and runs until the gain ramp is complete.
  void bring_up() {
    for (int i = 0; i < 3; ++i) (void)cycle();
    if (iface->activate() != Result::ok) throw std::runtime_error("activate failed");
    command.position_rad = state.position_rad;
    const int cycles = static_cast<int>(config_.safety.servo_on_ramp_s * config_.rate_hz) + 10;
    for (int i = 0; i < cycles; ++i) (void)cycle_write();
  }

  can::CanConfig config_;
  std::vector<int> master_fds;
  std::unique_ptr<can::DriveSimulator> simulator;
  can::CanBackend* can_backend = nullptr;
  std::unique_ptr<HardwareInterface> iface;
  JointState state;
  JointCommand command;
  bool threaded_ = false;
};

}  // namespace mcpc::hardware::testing
