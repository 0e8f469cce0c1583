#include "mcpc/hardware/can/simulated_bus.hpp"

#include <sys/socket.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <stdexcept>
#include <string>
#include <utility>

namespace mcpc::hardware::can {

SimulatedBus make_simulated_bus(const CanConfig& config, DrivePlant* plant,
                                const std::vector<double>& positions_rad) {
  std::vector<int> master, far_end;
  for (std::size_t b = 0; b < config.buses.size(); ++b) {
    int pair[2];
    if (::socketpair(AF_UNIX, SOCK_SEQPACKET, 0, pair) != 0) {
      const int error = errno;
      for (const int fd : master) ::close(fd);
      for (const int fd : far_end) ::close(fd);
      throw std::runtime_error("simulated CAN bus '" + config.buses[b].name +
                               "': socketpair failed (" + std::strerror(error) + ")");
    }
    master.push_back(pair[0]);
    far_end.push_back(pair[1]);
  }
  SimulatedBus bus;
  bus.drives = std::make_unique<DriveSimulator>(config, far_end, plant);
  if (!positions_rad.empty()) bus.drives->set_positions(positions_rad);
  bus.backend_fds = master;
  bus.backend = std::make_unique<CanBackend>(config, std::move(master));
  return bus;
}

}  // namespace mcpc::hardware::can
