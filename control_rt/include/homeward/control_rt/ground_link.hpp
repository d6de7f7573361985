#pragma once
// The companion's end of the ground link (ground_protocol.hpp), as pure logic: signed MAVLink
// in, operator commands and acknowledgements out; the status and the state changes out at a
// rate that fits a 900 MHz telemetry radio. No I/O and no clock: homeward-control's helper
// thread (never the RT loop) and the bench's lockstep runner feed it bytes and the time.

#include <cstddef>
#include <cstdint>
#include <deque>
#include <string>
#include <vector>

#include "homeward/common/config.hpp"
#include "homeward/control_rt/transition.hpp"
#include "homeward/drivers/mavlink/frame.hpp"
#include "homeward/drivers/mission/mission_protocol.hpp"
#include "homeward/ipc/control_status.hpp"
#include "homeward/ipc/localization_snapshot.hpp"
#include "homeward/ipc/operator_command.hpp"

namespace homeward::control {

struct GroundLinkConfig {
  std::string bind = "0.0.0.0:14551";  // where the companion listens
  std::string ground = "";             // where status goes; empty: whoever sent last
  std::string key_file;                // 64 hex digits, mode 0600 or stricter; empty: no link
  double status_rate_hz = 2.0;
  double heartbeat_rate_hz = 1.0;
  uint8_t system_id = 1;
  uint8_t component_id = 191;

  void read(const ConfigNode& node);
  void validate(const ConfigNode& node) const;
};

/// Reads a signing key file; throws std::runtime_error naming the file when it is missing,
/// malformed, or readable by anyone but its owner.
drivers::mavlink::SecretKey read_key_file(const std::string& path);

struct GroundLinkStats {
  uint64_t commands_accepted = 0;
  uint64_t commands_unsupported = 0;
  uint64_t rejected = 0;  // unsigned, badly signed or replayed frames (the parser's counts)
  uint64_t unsigned_rejected = 0;
  uint64_t bad_signatures = 0;
  uint64_t replays = 0;
  uint64_t bytes_out = 0;
  uint64_t missions_received = 0;  // complete waypoint missions from the ground
  int64_t last_heard_ns = 0;       // the last accepted frame from the ground
};

struct GroundStatus {
  ipc::ControlStatus control;
  ipc::Phase phase = ipc::Phase::kIdle;
  bool localized = false;
  uint32_t inliers = 0;
};

class GroundLink {
 public:
  GroundLink(const GroundLinkConfig& config, const drivers::mavlink::SecretKey& key);

  /// Received bytes (one or more datagrams' worth).
  void on_bytes(const uint8_t* data, std::size_t n, int64_t now_ns);
  /// The next operator command that arrived, oldest first.
  bool take_command(ipc::OperatorCommand& out);
  void set_status(const GroundStatus& status) { status_ = status; }
  void on_transition(const Transition& t, int64_t now_ns);
  /// A waypoint mission the ground uploaded (the mission protocol), once, for the autopilot.
  bool take_mission(drivers::mission::Mission& out);
  /// What the autopilot made of it (MAV_MISSION_RESULT), reported to the ground.
  void on_mission_result(uint8_t result, uint16_t items);
  /// Frames due at now_ns, appended to out.
  void produce(int64_t now_ns, std::vector<uint8_t>& out);
  const GroundLinkStats& stats() const;

 private:
  void handle(const drivers::mavlink::Frame& f, int64_t now_ns);
  void queue_ack(uint16_t command, uint8_t result, const drivers::mavlink::Frame& f);
  void text(uint8_t severity, const std::string& s);
  /// The end of an upload from the ground: counted, or its failure reported to the ground.
  void report_ground_mission();

  GroundLinkConfig config_;
  drivers::mavlink::Parser parser_;
  drivers::mavlink::Encoder encoder_;
  drivers::mission::MissionReceiver mission_;
  GroundStatus status_;
  std::deque<ipc::OperatorCommand> commands_;
  std::vector<uint8_t> pending_;  // acks and texts, sent at the next produce()
  int64_t next_heartbeat_ns_ = 0;
  int64_t next_status_ns_ = 0;
  int64_t boot_ns_ = -1;
  uint64_t accepted_window_ = 0;
  uint64_t accepted_last_second_ = 0;
  int64_t window_start_ns_ = 0;
  uint64_t reported_rejected_ = 0;
  mutable GroundLinkStats stats_;
};

}  // namespace homeward::control
