#include "homeward/hil/link_faults.hpp"

#include <limits>

#include "homeward/drivers/mavlink/constants.hpp"

namespace homeward::hil {

namespace mav = drivers::mavlink;

void LinkFaults::append(int64_t now_ns, std::vector<uint8_t>& out) {
  if (nan_attitude_pending_) {
    uint8_t buf[mav::kMaxFrameLength];
    mav::Attitude att;
    att.yaw = std::numeric_limits<float>::quiet_NaN();
    const std::size_t n = encoder_.encode(att, buf);
    out.insert(out.end(), buf, buf + n);
    nan_attitude_pending_ = false;
  }
  foreign_.transmit(now_ns, out);
}

mav::CommandLong attitude_interval_command(bool silent) {
  mav::CommandLong c;
  c.command = mav::kCmdSetMessageInterval;
  c.target_system = 1;
  c.target_component = 1;
  c.param1 = static_cast<float>(mav::Attitude::kId);
  c.param2 = silent ? -1.0f : 20000.0f;  // -1: stop; else 50 Hz, as homeward asks for it
  return c;
}

}  // namespace homeward::hil
