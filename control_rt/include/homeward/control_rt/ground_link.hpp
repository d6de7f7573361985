#pragma once
// The companion's end of the ground link (ground_protocol.hpp), as pure logic: signed MAVLink
// in, operator commands and acknowledgements out; the status and the state changes out at a
// rate that fits a 900 MHz telemetry radio. Each command is acknowledged with control's own
// verdict on it (ControlStatus's verdicts), not on arrival. No I/O and no clock: homeward-control's
// helper thread (never the RT loop) and the bench's lockstep runner feed it bytes and the time.

#include <cstddef>
#include <cstdint>
#include <deque>
#include <string>
#include <vector>

#include "homeward/common/config.hpp"
#include "homeward/control_rt/firmware_parameter_check.hpp"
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
  // How long a command waits for control's verdict before it is acknowledged FAILED.
  double ack_timeout_s = 1.0;

  void read(const ConfigNode& node);
  void validate(const ConfigNode& node) const;
};

struct GroundLinkStats {
  uint64_t commands_accepted = 0;  // recognised and passed to control (whatever its verdict)
  uint64_t commands_unsupported = 0;
  uint64_t commands_unanswered = 0;  // control gave no verdict within ack_timeout_s: FAILED
  uint64_t own_frames_ignored = 0;   // frames carrying the companion's own system id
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
  // The firmware's parameters as read, and what they mean: told once per reading.
  drivers::FirmwareParameterTable parameters;
  FirmwareCheck firmware;
};

class GroundLink {
 public:
  GroundLink(const GroundLinkConfig& config, const drivers::mavlink::SecretKey& key);

  /// Received bytes (one or more datagrams' worth).
  void on_bytes(const uint8_t* data, std::size_t n, int64_t now_ns);
  /// The next operator command that arrived, oldest first.
  bool take_command(ipc::OperatorCommand& out);
  /// The latest status; its verdicts acknowledge the commands waiting for them.
  void set_status(const GroundStatus& status);
  void on_transition(const Transition& t, int64_t now_ns);
  /// A waypoint mission the ground uploaded (the mission protocol), once, for the autopilot.
  bool take_mission(drivers::mission::Mission& out);
  /// What the autopilot made of it (MAV_MISSION_RESULT), reported to the ground.
  void on_mission_result(uint8_t result, uint16_t items);
  /// Frames due at now_ns, appended to out.
  void produce(int64_t now_ns, std::vector<uint8_t>& out);
  const GroundLinkStats& stats() const;
  /// The signing timestamp of the last frame sent, to persist (signing_timestamp_file.hpp);
  /// and the restore at start, after which every frame's timestamp is above it.
  uint64_t signing_timestamp() const { return encoder_.last_signing_timestamp(); }
  void restore_signing_timestamp(uint64_t t) { encoder_.set_signing_timestamp_floor(t); }

 private:
  void handle(const drivers::mavlink::Frame& f, int64_t now_ns);
  struct AwaitingVerdict {
    uint32_t sequence = 0;
    uint16_t command = 0;
    uint8_t sysid = 0, compid = 0;
    int64_t t_ns = 0;
  };
  void queue_ack(uint16_t command, uint8_t result, uint8_t sysid, uint8_t compid);
  /// One STATUSTEXT (id 0: the whole line; else one chunk of a long one).
  void text(uint8_t severity, const std::string& s, uint16_t id = 0, uint8_t chunk_seq = 0);
  /// A text of 50 characters or more as one chunked STATUSTEXT (id, chunk_seq).
  void text_lines(uint8_t severity, const std::string& s);
  void report_parameters(const GroundStatus& status);
  /// The end of an upload from the ground: counted, or its failure reported to the ground.
  void report_ground_mission();

  GroundLinkConfig config_;
  drivers::mavlink::Parser parser_;
  drivers::mavlink::Encoder encoder_;
  drivers::mission::MissionReceiver mission_;
  GroundStatus status_;
  std::deque<ipc::OperatorCommand> commands_;
  std::deque<AwaitingVerdict> awaiting_;  // commands passed on, acknowledged on their verdict
  uint32_t next_sequence_ = 1;
  uint16_t next_text_id_ = 0;     // the last chunked STATUSTEXT's id
  std::vector<uint8_t> pending_;  // acks and texts, sent at the next produce()
  int64_t next_heartbeat_ns_ = 0;
  int64_t next_status_ns_ = 0;
  int64_t boot_ns_ = -1;
  uint64_t accepted_window_ = 0;
  uint64_t accepted_last_second_ = 0;
  int64_t window_start_ns_ = 0;
  uint64_t reported_rejected_ = 0;
  uint8_t reported_missing_ = 0;          // the telemetry_missing last told to the ground
  bool reported_storage_failed_ = false;  // the map's storage failure told (once)
  uint32_t reported_parameters_ = 0;      // the generation of the parameters last told
  bool reported_autopilot_lost_ = false;  // the autopilot-lost flag last told to the ground
  mutable GroundLinkStats stats_;
};

}  // namespace homeward::control
