#pragma once
// Another component on the vehicle's MAVLink system (MAV_COMP_ID_GIMBAL, 154), whose frames the
// autopilot routes to the companion's port: a generic HEARTBEAT with custom_mode 0 twice a
// second, which a driver that listened to the whole system id would decode as STABILIZE. The
// foreign_heartbeat fault puts it on the link of either backend (the simulated autopilot, SITL).

#include <cstdint>
#include <vector>

#include "homeward/drivers/mavlink/constants.hpp"
#include "homeward/drivers/mavlink/frame.hpp"

namespace homeward::hil {

class ForeignComponent {
 public:
  void set_active(bool on) { active_ = on; }
  /// Appends its HEARTBEAT to `out` when one is due.
  void transmit(int64_t now_ns, std::vector<uint8_t>& out);

 private:
  drivers::mavlink::Encoder encoder_{1, drivers::mavlink::kCompGimbal};
  bool active_ = false;
  int64_t next_ns_ = 0;
};

}  // namespace homeward::hil
