#include "homeward/hil/foreign_component.hpp"

#include "homeward/common/clock.hpp"
#include "homeward/drivers/mavlink/messages.hpp"

namespace homeward::hil {

namespace mav = drivers::mavlink;

void ForeignComponent::transmit(int64_t now_ns, std::vector<uint8_t>& out) {
  if (!active_ || now_ns < next_ns_) {
    return;
  }
  mav::Heartbeat hb;
  hb.type = mav::kMavTypeGimbal;
  hb.autopilot = mav::kMavAutopilotGeneric;
  hb.system_status = mav::kMavStateActive;
  uint8_t buf[mav::kMaxFrameLength];
  const std::size_t n = encoder_.encode(hb, buf);
  out.insert(out.end(), buf, buf + n);
  next_ns_ = now_ns + kNsPerSecond / 2;
}

}  // namespace homeward::hil
