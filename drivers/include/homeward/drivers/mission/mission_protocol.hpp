#pragma once
// The MAVLink mission protocol (https://mavlink.io/en/services/mission.html), upload direction,
// as pure logic with time as an argument: MissionSender is the side that has the mission (the
// ground station, or the companion relaying it to the autopilot), MissionReceiver the side
// that takes it (the companion, or the autopilot).
//
//   sender                      receiver
//   MISSION_COUNT(n)      ->
//                         <-    MISSION_REQUEST_INT(0)
//   MISSION_ITEM_INT(0)   ->
//                         ...
//                         <-    MISSION_REQUEST_INT(n-1)
//   MISSION_ITEM_INT(n-1) ->
//                         <-    MISSION_ACK(MAV_MISSION_ACCEPTED)
//
// Losses are recovered by timeouts on both sides, as the protocol specifies: the sender resends
// MISSION_COUNT until the first request arrives, the receiver re-requests the item it waits
// for, and the sender repeats the last item until its ack arrives (the receiver acks a repeat
// again); an item out of sequence is ignored (the receiver asks again for the one it wants),
// and each side gives up after its retries with MAV_MISSION_OPERATION_CANCELLED. Items are
// MISSION_ITEM_INT only (positions as integer degE7, never the float MISSION_ITEM the
// protocol deprecates). Fixed capacity, no allocation: the autopilot driver's thread runs the
// sender.

#include <array>
#include <cstddef>
#include <cstdint>
#include <functional>
#include <optional>
#include <vector>

#include "homeward/drivers/mavlink/constants.hpp"
#include "homeward/drivers/mavlink/frame.hpp"
#include "homeward/drivers/mavlink/messages.hpp"

namespace homeward::drivers::mission {

constexpr std::size_t kMaxItems = 64;

// MAV_CMD and MAV_MISSION_RESULT values used here (common.xml).
constexpr uint16_t kCmdNavWaypoint = 16;
constexpr uint16_t kCmdNavTakeoff = 22;
constexpr uint8_t kResultAccepted = 0;
constexpr uint8_t kResultError = 1;
constexpr uint8_t kResultUnsupportedFrame = 2;
constexpr uint8_t kResultUnsupported = 3;
constexpr uint8_t kResultNoSpace = 4;
constexpr uint8_t kResultInvalidSequence = 13;
constexpr uint8_t kResultDenied = 14;
constexpr uint8_t kResultCancelled = 15;
const char* result_name(uint8_t result);

/// One mission item as MISSION_ITEM_INT carries it (target ids and seq are set on sending).
struct Item {
  uint16_t command = kCmdNavWaypoint;
  uint8_t frame = mavlink::kFrameGlobalRelativeAltInt;
  uint8_t autocontinue = 1;
  float param1 = 0, param2 = 0, param3 = 0, param4 = 0;
  int32_t x = 0;  // latitude, degE7
  int32_t y = 0;  // longitude, degE7
  float z = 0;    // altitude, m (relative to home in GLOBAL_RELATIVE_ALT_INT)
};

struct Mission {
  uint16_t count = 0;
  std::array<Item, kMaxItems> items{};
};

struct Timing {
  double timeout_s = 1.5;  // the protocol's default for a missing reply
  int retries = 5;
};

/// Where frames go: the caller's encoder and output (a frame at a time).
struct Outbox {
  mavlink::Encoder& encoder;
  uint8_t* out;  // room for `capacity` bytes
  std::size_t capacity;
  std::size_t used = 0;
  template <class M>
  bool put(const M& m) {
    if (capacity - used < mavlink::kMaxFrameLength) {
      return false;
    }
    used += encoder.encode(m, out + used);
    return true;
  }
};

/// Runs fn(Outbox&) and appends the frames it put to out: for the users that are not
/// real-time (the ground link's two ends, the simulated autopilot).
template <class Fn>
void append_frames(mavlink::Encoder& encoder, std::vector<uint8_t>& out, Fn&& fn) {
  uint8_t buf[2 * mavlink::kMaxFrameLength];
  Outbox box{encoder, buf, sizeof(buf)};
  fn(box);
  out.insert(out.end(), buf, buf + box.used);
}

class MissionSender {
 public:
  MissionSender(uint8_t target_system, uint8_t target_component, Timing timing = {})
      : target_system_(target_system), target_component_(target_component), timing_(timing) {}

  /// Starts an upload (replacing one in progress). count must be at most kMaxItems.
  void start(const Mission& mission, int64_t now_ns);
  /// A frame from the receiver (requests and the final ack; anything else is ignored).
  void on_frame(const mavlink::Frame& f, int64_t now_ns, Outbox& out);
  /// Retries due at now_ns.
  void poll(int64_t now_ns, Outbox& out);

  bool active() const { return active_; }
  /// When poll() next has something to do.
  int64_t next_due_ns() const {
    return last_activity_ns_ + static_cast<int64_t>(timing_.timeout_s * 1e9);
  }
  /// The outcome (a MAV_MISSION_RESULT), once, when the upload has ended.
  std::optional<uint8_t> take_result();

 private:
  void send_count(Outbox& out);
  void send_item(uint16_t seq, Outbox& out);
  void finish(uint8_t result);

  uint8_t target_system_;
  uint8_t target_component_;
  Timing timing_;
  Mission mission_;
  bool active_ = false;
  bool requested_ = false;  // the receiver has asked for an item (the count got through)
  int attempts_ = 0;
  int64_t last_activity_ns_ = 0;
  uint16_t items_sent_ = 0;
  std::optional<uint8_t> result_;
};

class MissionReceiver {
 public:
  /// Answers uploads from any sender; own ids are the receiver's for filtering targets.
  MissionReceiver(uint8_t own_system, uint8_t own_component, Timing timing = {})
      : own_system_(own_system), own_component_(own_component), timing_(timing) {}

  /// Judges a complete mission before it is acknowledged: MAV_MISSION_ACCEPTED or the reason
  /// for refusing it (an autopilot that cannot fly an item says so in the ack).
  void set_validator(std::function<uint8_t(const Mission&)> validator) {
    validator_ = std::move(validator);
  }

  /// Asks for items with MISSION_REQUEST (40), the older message, as ArduPilot does (seen in
  /// ArduCopter 4.5.7 SITL), instead of MISSION_REQUEST_INT.
  void set_legacy_requests(bool legacy) { legacy_requests_ = legacy; }

  void on_frame(const mavlink::Frame& f, int64_t now_ns, Outbox& out);
  void poll(int64_t now_ns, Outbox& out);

  bool active() const { return active_; }
  /// A complete mission, once, after it was acknowledged as accepted.
  bool take_mission(Mission& out);
  /// The last upload's outcome (MAV_MISSION_RESULT), once.
  std::optional<uint8_t> take_result();

 private:
  void request(Outbox& out, int64_t now_ns);
  void ack(uint8_t result, uint8_t system, uint8_t component, Outbox& out);
  /// The transfer is over with this MAV_MISSION_RESULT, acknowledged to the sender.
  void end(uint8_t result, uint8_t system, uint8_t component, Outbox& out);
  bool for_me(uint8_t system, uint8_t component) const;

  uint8_t own_system_;
  uint8_t own_component_;
  Timing timing_;
  Mission incoming_;
  Mission complete_;
  bool have_complete_ = false;
  bool active_ = false;
  bool legacy_requests_ = false;
  uint16_t next_ = 0;
  uint8_t peer_system_ = 0;
  uint8_t peer_component_ = 0;
  int attempts_ = 0;
  int64_t last_activity_ns_ = 0;
  std::optional<uint8_t> result_;
  std::function<uint8_t(const Mission&)> validator_;
  std::optional<uint8_t> last_verdict_;  // of the last complete transfer, for a repeated item
};

}  // namespace homeward::drivers::mission
