#include "homeward/drivers/can/can_transport.hpp"

#include <cstdio>
#include <stdexcept>

#include "homeward/drivers/can/socketcan_transport.hpp"
#include "homeward/drivers/can/userspace_can_bus.hpp"

namespace homeward::drivers {

std::unique_ptr<CanTransport> open_can_transport(const std::string& spec) {
  if (spec.rfind("ucan:", 0) == 0) {
    return std::make_unique<UserspaceCanTransport>(spec.substr(5));
  }
  if (spec.rfind("socketcan:", 0) == 0) {
    return std::make_unique<SocketCanTransport>(spec.substr(10));
  }
  if (spec.empty() || spec.find('/') != std::string::npos) {
    throw std::runtime_error("CAN bus '" + spec +
                             "': expected socketcan:IFACE, ucan:PATH or an interface name");
  }
  return std::make_unique<SocketCanTransport>(spec);
}

std::string candump_line(const can_frame& frame, int64_t unix_time_us, const std::string& iface) {
  char buf[96];
  int n = std::snprintf(buf, sizeof(buf), "(%lld.%06lld) %s ",
                        static_cast<long long>(unix_time_us / 1000000),
                        static_cast<long long>(unix_time_us % 1000000), iface.c_str());
  if ((frame.can_id & CAN_EFF_FLAG) != 0) {
    n += std::snprintf(buf + n, sizeof(buf) - static_cast<std::size_t>(n), "%08X#",
                       frame.can_id & CAN_EFF_MASK);
  } else {
    n += std::snprintf(buf + n, sizeof(buf) - static_cast<std::size_t>(n), "%03X#",
                       frame.can_id & CAN_SFF_MASK);
  }
  for (int i = 0; i < frame.can_dlc && i < CAN_MAX_DLEN; ++i) {
    n += std::snprintf(buf + n, sizeof(buf) - static_cast<std::size_t>(n), "%02X", frame.data[i]);
  }
  return std::string(buf, static_cast<std::size_t>(n));
}

}  // namespace homeward::drivers
