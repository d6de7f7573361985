#pragma once
// One interface for a CAN bus, whatever carries it: the kernel's SocketCAN (real adapters, vcan)
// or homeward's userspace bus for machines without AF_CAN. Both carry the kernel's own
// struct can_frame (linux/can.h), so the DroneCAN code above them cannot tell the difference.

#include <linux/can.h>

#include <cstdint>
#include <memory>
#include <string>

namespace homeward::drivers {

struct CanStats {
  uint64_t frames_in = 0;
  uint64_t frames_out = 0;
  uint64_t errors = 0;
};

class CanTransport {
 public:
  virtual ~CanTransport() = default;
  /// Sends one frame without blocking. False (counted) when the bus is gone or its queue full.
  virtual bool send(const can_frame& frame) = 0;
  /// Waits up to timeout_ms for a frame: 1 when one was read, 0 on timeout, -1 on error.
  virtual int receive(can_frame& frame, int timeout_ms) = 0;
  virtual const std::string& name() const = 0;
  virtual const CanStats& stats() const = 0;
};

/// Opens a bus by name: "socketcan:can0" (or a bare interface name such as "vcan0") for
/// SocketCAN, "ucan:/path/to/bus.sock" for the userspace bus. Throws std::runtime_error with a
/// clear message when it cannot (for example when the kernel has no AF_CAN).
std::unique_ptr<CanTransport> open_can_transport(const std::string& spec);

/// candump's log format, "(seconds.micros) iface ID#DATA" (can-utils' log2long reads it):
/// 3 hex digits for standard identifiers, 8 for extended ones.
std::string candump_line(const can_frame& frame, int64_t unix_time_us, const std::string& iface);

}  // namespace homeward::drivers
