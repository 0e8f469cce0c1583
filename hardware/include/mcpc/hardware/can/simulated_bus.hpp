// The HRP-2 CAN chain without CAN hardware: one SOCK_SEQPACKET socket pair per bus of the map,
// the CAN backend (the servo layer, as on the robot) on one end and simulated CiA 402 drives
// moving `plant` on the other. Used by the hrp2-sim backend, `mcpc replay --backend hrp2-sim`,
// the tests and the bridge benchmark.
#pragma once

#include <memory>
#include <vector>

#include "mcpc/hardware/can/can_backend.hpp"
#include "mcpc/hardware/can/can_config.hpp"
#include "mcpc/hardware/can/drive_simulator.hpp"

namespace mcpc::hardware::can {

struct SimulatedBus {
  std::unique_ptr<DriveSimulator> drives;  // pumped by the caller, or start()ed on a thread
  std::unique_ptr<CanBackend> backend;
  // The backend's ends of the socket pairs, one per bus in the map's order. The backend owns
  // them; they are here for tests that tune a socket (e.g. a small send buffer).
  std::vector<int> backend_fds;
};

// Opens the socket pairs (closing every descriptor again if one cannot be opened, then throwing
// std::runtime_error) and builds both ends; the drives start at `positions_rad` (joint order of
// the map; empty: zero). Each end owns and closes its descriptors.
SimulatedBus make_simulated_bus(const CanConfig& config, DrivePlant* plant,
                                const std::vector<double>& positions_rad = {});

}  // namespace mcpc::hardware::can
