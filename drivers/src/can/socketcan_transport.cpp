#include "homeward/drivers/can/socketcan_transport.hpp"
#include "frame_io.hpp"

#include <linux/can/raw.h>
#include <net/if.h>
#include <poll.h>
#include <sys/ioctl.h>
#include <sys/socket.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <stdexcept>

namespace homeward::drivers {

bool socketcan_available() {
  const int fd = socket(PF_CAN, SOCK_RAW | SOCK_CLOEXEC, CAN_RAW);
  if (fd < 0) {
    return false;
  }
  close(fd);
  return true;
}

SocketCanTransport::SocketCanTransport(const std::string& interface,
                                       const std::vector<can_filter>& filters)
    : name_("socketcan:" + interface) {
  fd_ = socket(PF_CAN, SOCK_RAW | SOCK_NONBLOCK | SOCK_CLOEXEC, CAN_RAW);
  if (fd_ < 0) {
    const int err = errno;
    throw std::runtime_error(name_ + ": cannot open a CAN socket (" + std::strerror(err) + ")" +
                             (err == EAFNOSUPPORT
                                  ? "; this kernel has no AF_CAN: use the userspace bus (ucan:PATH)"
                                  : ""));
  }
  ifreq ifr{};
  std::strncpy(ifr.ifr_name, interface.c_str(), IFNAMSIZ - 1);
  if (ioctl(fd_, SIOCGIFINDEX, &ifr) < 0) {
    const int err = errno;
    close(fd_);
    throw std::runtime_error(name_ + ": no such CAN interface (" + std::strerror(err) + ")");
  }
  if (!filters.empty() &&
      setsockopt(fd_, SOL_CAN_RAW, CAN_RAW_FILTER, filters.data(),
                 static_cast<socklen_t>(filters.size() * sizeof(can_filter))) < 0) {
    const int err = errno;
    close(fd_);
    throw std::runtime_error(name_ + ": setting filters failed (" + std::strerror(err) + ")");
  }
  sockaddr_can addr{};
  addr.can_family = AF_CAN;
  addr.can_ifindex = ifr.ifr_ifindex;
  if (bind(fd_, reinterpret_cast<sockaddr*>(&addr), sizeof(addr)) < 0) {
    const int err = errno;
    close(fd_);
    throw std::runtime_error(name_ + ": bind failed (" + std::strerror(err) + ")");
  }
}

SocketCanTransport::~SocketCanTransport() {
  if (fd_ >= 0) {
    close(fd_);
  }
}

bool SocketCanTransport::send(const can_frame& frame) {
  return detail::send_frame(fd_, frame, stats_);
}

int SocketCanTransport::receive(can_frame& frame, int timeout_ms) {
  return detail::receive_frame(fd_, frame, timeout_ms, stats_);
}

}  // namespace homeward::drivers
