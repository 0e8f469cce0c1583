// The only part of the servo layer that knows it talks to SocketCAN: opening a raw CAN socket.
#include <fcntl.h>
#include <linux/can/raw.h>
#include <net/if.h>
#include <sys/ioctl.h>
#include <sys/socket.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <stdexcept>

#include "mcpc/hardware/can/can_backend.hpp"

namespace mcpc::hardware::can {

int open_can_socket(const std::string& interface) {
  const int fd = ::socket(PF_CAN, SOCK_RAW, CAN_RAW);
  if (fd < 0) {
    throw std::runtime_error(
        "CAN interface '" + interface +
        "': socket(PF_CAN, SOCK_RAW, CAN_RAW) failed: " + std::strerror(errno));
  }
  auto fail = [&](const char* what) {
    const int error = errno;
    ::close(fd);
    throw std::runtime_error("CAN interface '" + interface + "': " + what + ": " +
                             std::strerror(error));
  };
  if (interface.size() >= IFNAMSIZ) {
    errno = ENAMETOOLONG;
    fail("interface name");
  }
  ifreq request{};
  std::strncpy(request.ifr_name, interface.c_str(), IFNAMSIZ - 1);
  if (::ioctl(fd, SIOCGIFINDEX, &request) < 0) fail("SIOCGIFINDEX (is the interface up?)");
  const can_err_mask_t error_mask = CAN_ERR_TX_TIMEOUT | CAN_ERR_CRTL | CAN_ERR_PROT | CAN_ERR_ACK |
                                    CAN_ERR_BUSOFF | CAN_ERR_BUSERROR | CAN_ERR_RESTARTED;
  if (::setsockopt(fd, SOL_CAN_RAW, CAN_RAW_ERR_FILTER, &error_mask, sizeof(error_mask)) < 0) {
    fail("CAN_RAW_ERR_FILTER");
  }
  const int enable = 1;
  if (::setsockopt(fd, SOL_SOCKET, SO_TIMESTAMP, &enable, sizeof(enable)) < 0) fail("SO_TIMESTAMP");
  sockaddr_can address{};
  address.can_family = AF_CAN;
  address.can_ifindex = request.ifr_ifindex;
  if (::bind(fd, reinterpret_cast<sockaddr*>(&address), sizeof(address)) < 0) fail("bind");
  if (::fcntl(fd, F_SETFL, ::fcntl(fd, F_GETFL) | O_NONBLOCK) < 0) fail("O_NONBLOCK");
  return fd;
}

std::unique_ptr<CanBackend> CanBackend::open(CanConfig config) {
  std::vector<int> fds;
  try {
    for (const auto& bus : config.buses) fds.push_back(open_can_socket(bus.interface));
  } catch (...) {
    for (int fd : fds) ::close(fd);
    throw;
  }
  return std::make_unique<CanBackend>(std::move(config), std::move(fds));
}

}  // namespace mcpc::hardware::can
