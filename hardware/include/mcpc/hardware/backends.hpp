// Backends by name, for the bridge's `--backend` option (configuration time; throws
// std::runtime_error naming the file and field on bad configuration).
//
//   "hrp2"      HRP-2 servos over SocketCAN: config = config/hardware/hrp2.yaml; opens one raw CAN
//               socket per bus (fails on a machine without CAN support).
//   "hrp2-sim"  the same CAN backend over socket pairs, with simulated CiA 402 drives on a thread
//               at the far end feeding the mock robot's physics: bridge -> CAN -> drives -> robot.
//               config = config/hardware/mock.yaml (its servo_map is the CAN map).
//   "mock"      the mock robot directly: config = config/hardware/mock.yaml; wait_for_period
//               keeps real time (absolute deadlines) so the bridge runs at the servo rate.
#pragma once

#include <memory>
#include <string>
#include <vector>

#include "mcpc/hardware/hardware_interface.hpp"
#include "mcpc/hardware/world.hpp"

namespace mcpc::hardware {

struct BackendSetup {
  std::unique_ptr<HardwareBackend> backend;
  SafetyConfig safety;         // from the configuration
  std::vector<PdGains> gains;  // configured gains, for HardwareInterface::set_gains
  int servo_cpu = -1;          // the servo map's servo_cpu: where the servo thread belongs
  std::string robot_yaml;      // the robot description (estimator kinematics); "" if unknown
};

// Names accepted by make_backend.
std::vector<std::string> backend_names();

// Builds the named backend from its configuration file ("" = the default file for that name,
// under MCPC_CONFIG_DIR/hardware/). `world`: the scenario's obstacles and contact bodies for the
// simulated backends (mock, hrp2-sim); nullptr: the floor alone, the feet as contact bodies.
// hrp2 refuses a world (the real one is what it is).
BackendSetup make_backend(const std::string& name, const std::string& config_path = "",
                          const World* world = nullptr);

// Convenience: a configured HardwareInterface (gains set, configure() done) for the backend.
std::unique_ptr<HardwareInterface> make_interface(const std::string& name,
                                                  const std::string& config_path = "");

}  // namespace mcpc::hardware
