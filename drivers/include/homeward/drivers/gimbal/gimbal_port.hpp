#pragma once
// The control loop's side of the gimbal: GimbalDriver on the CAN bus, or the lockstep bench's
// GimbalLink on simulated time (hil/lockstep_ports.hpp). Wait-free and allocation-free.

#include "homeward/drivers/gimbal/gimbal_link.hpp"

namespace homeward::drivers {

class GimbalPort {
 public:
  virtual ~GimbalPort() = default;
  virtual void push_command(const GimbalCommand& command) noexcept = 0;
  /// The gimbal's newest state; false when nothing new since the last call.
  virtual bool latest_state(GimbalState& out) noexcept = 0;
};

}  // namespace homeward::drivers
