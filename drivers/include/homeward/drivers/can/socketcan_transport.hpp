#pragma once
// SocketCAN raw: socket(PF_CAN, SOCK_RAW, CAN_RAW), bound to an interface, with optional
// receive filters, poll(2) for reads and non-blocking writes of struct can_frame.

#include <vector>

#include "homeward/drivers/can/can_transport.hpp"

namespace homeward::drivers {

/// True when this kernel offers AF_CAN (the module is loaded or built in).
bool socketcan_available();

class SocketCanTransport final : public CanTransport {
 public:
  /// Throws std::runtime_error naming the interface and the reason.
  explicit SocketCanTransport(const std::string& interface,
                              const std::vector<can_filter>& filters = {});
  ~SocketCanTransport() override;
  bool send(const can_frame& frame) override;
  int receive(can_frame& frame, int timeout_ms) override;
  const std::string& name() const override { return name_; }
  const CanStats& stats() const override { return stats_; }

 private:
  int fd_ = -1;
  std::string name_;
  CanStats stats_;
};

}  // namespace homeward::drivers
