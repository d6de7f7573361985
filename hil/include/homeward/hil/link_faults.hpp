#pragma once
// The telemetry faults a firmware backend plays on the companion's link (fault_injector.hpp:
// telemetry_nan, foreign_heartbeat, attitude_stream_stop), the same for ArduPilot's and PX4's
// SITL: one ATTITUDE with a NaN yaw in among the firmware's, another component's HEARTBEATs,
// and the firmware's own ATTITUDE stream stopped by the request a companion would send.

#include <cstdint>
#include <vector>

#include "homeward/drivers/mavlink/frame.hpp"
#include "homeward/drivers/mavlink/messages.hpp"
#include "homeward/hil/foreign_component.hpp"

namespace homeward::hil {

class LinkFaults {
 public:
  void send_nan_attitude() { nan_attitude_pending_ = true; }
  void set_foreign_component(bool on) { foreign_.set_active(on); }
  /// What is due on the link at now_ns, after the firmware's bytes, appended to out.
  void append(int64_t now_ns, std::vector<uint8_t>& out);

 private:
  drivers::mavlink::Encoder encoder_{1, 1};  // injected as the autopilot's
  bool nan_attitude_pending_ = false;
  ForeignComponent foreign_;
};

/// MAV_CMD_SET_MESSAGE_INTERVAL for the firmware's ATTITUDE on the link it is sent on (both
/// firmwares keep streams per link): stopped, or back at homeward's 50 Hz.
drivers::mavlink::CommandLong attitude_interval_command(bool silent);

}  // namespace homeward::hil
