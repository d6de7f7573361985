#pragma once
// Asking the autopilot for the telemetry homeward flies on, and checking that it comes.
//
// ArduPilot streams a message on a port only when asked (its SRn_* parameters, or a request
// from the companion); a flight controller with default parameters sends HEARTBEAT and little
// else. So at link-up, and again after every autopilot reboot (a HEARTBEAT gap longer than the
// link timeout, or ATTITUDE's time_boot_ms going back), each message is requested at its rate
// with MAV_CMD_SET_MESSAGE_INTERVAL (common.xml: param1 the message id, param2 the interval in
// microseconds), one command at a time because COMMAND_ACK names only the command. A message
// whose command is refused (DENIED, UNSUPPORTED, FAILED) or never acknowledged is asked for the
// older way, REQUEST_DATA_STREAM for the stream group that carries it (ArduPilot's
// GCS_MAVLINK stream lists: EXTENDED_STATUS has SYS_STATUS and GPS_RAW_INT, POSITION has
// LOCAL_POSITION_NED, EXTRA1 ATTITUDE, EXTRA2 VFR_HUD).
//
// Each message's rate is then measured over one-second windows once a grace period after its
// request has passed; below min_fraction of the requested rate it is missing, named in
// missing_mask() (the safety monitor and the ground station report "telemetry missing:
// ATTITUDE"), and requested again. LOCAL_POSITION_NED is expected only while GPS has a fix:
// both firmwares stop it without a horizontal position estimate.
//
// Pure logic: frames and the time in, request frames out.

#include <array>
#include <cstddef>
#include <cstdint>

#include "homeward/common/config.hpp"
#include "homeward/drivers/mavlink/frame.hpp"

namespace homeward::drivers {

enum class TelemetryStream : uint8_t {
  kAttitude = 0,
  kLocalPosition,
  kGpsRaw,
  kSysStatus,
  kVfrHud,
};
constexpr std::size_t kTelemetryStreamCount = 5;

/// The MAVLink name of a stream's message ("ATTITUDE").
const char* to_string(TelemetryStream stream);
/// The message id of a stream.
uint32_t message_id(TelemetryStream stream);
/// The MAV_DATA_STREAM group that carries it in ArduPilot (REQUEST_DATA_STREAM's req_stream_id).
uint8_t data_stream(TelemetryStream stream);
/// The streams named by a missing_mask(), as "ATTITUDE, VFR_HUD", into buf; returns buf.
const char* describe_missing(uint8_t mask, char* buf, std::size_t size);

struct TelemetryStreamsConfig {
  bool request = true;  // false: rely on the autopilot's own stream parameters (SRn_*)
  double attitude_hz = 50.0;
  double local_position_hz = 30.0;
  double gps_raw_hz = 5.0;
  double sys_status_hz = 2.0;
  double vfr_hud_hz = 4.0;
  double grace_s = 2.0;        // after a request, before its rate is judged
  double min_fraction = 0.5;   // of the requested rate, measured over one second
  double ack_timeout_s = 0.5;  // per SET_MESSAGE_INTERVAL before it is sent again
  int attempts = 3;            // then REQUEST_DATA_STREAM
  double rerequest_s = 5.0;    // a missing stream is asked for again this often

  void read(const ConfigNode& node);
  void validate(const ConfigNode& node) const;
  double rate_hz(TelemetryStream stream) const;
};

class TelemetryStreams {
 public:
  TelemetryStreams(const TelemetryStreamsConfig& config, uint8_t target_system,
                   uint8_t target_component);

  /// A HEARTBEAT from the autopilot: the first one, or one after a gap longer than reboot_gap,
  /// starts the requests from the beginning.
  void on_heartbeat(int64_t now_ns, int64_t reboot_gap_ns);
  /// Any other frame from the autopilot (counts its message; ATTITUDE's boot time is watched).
  void on_frame(const mavlink::Frame& frame, int64_t now_ns);
  /// COMMAND_ACK for MAV_CMD_SET_MESSAGE_INTERVAL.
  void on_ack(uint8_t result, int64_t now_ns);
  /// Whether GPS has a fix (LOCAL_POSITION_NED is expected only then).
  void set_gps_ok(bool ok) { gps_ok_ = ok; }
  /// Updates the rate windows; writes at most one request frame into out (kMaxFrameLength
  /// bytes). Returns its length.
  std::size_t produce(int64_t now_ns, mavlink::Encoder& encoder, uint8_t* out);

  /// Bit i: stream i is missing (below its rate after its grace period).
  uint8_t missing_mask() const { return missing_; }
  /// How many times the requests started from the beginning (link-up and reboots).
  uint32_t restarts() const { return restarts_; }
  /// The rate measured over the last window, Hz.
  double measured_hz(TelemetryStream stream) const {
    return streams_[static_cast<std::size_t>(stream)].measured_hz;
  }

 private:
  enum class Step : uint8_t { kToRequest, kAwaitingAck, kFallback, kRequested };
  struct Stream {
    Step step = Step::kToRequest;
    int attempts = 0;
    int64_t sent_ns = 0;
    int64_t requested_ns = -1;  // when the last request (or fallback) went out
    uint32_t count = 0;         // in the current window
    double measured_hz = 0.0;
  };

  void restart(int64_t now_ns);
  void judge_window(int64_t now_ns);
  std::size_t send_next(int64_t now_ns, mavlink::Encoder& encoder, uint8_t* out);
  bool expected(std::size_t i) const;

  TelemetryStreamsConfig config_;
  uint8_t target_system_;
  uint8_t target_component_;
  std::array<Stream, kTelemetryStreamCount> streams_{};
  int awaiting_ = -1;  // the stream whose SET_MESSAGE_INTERVAL awaits its COMMAND_ACK
  int64_t last_heartbeat_ns_ = -1;
  int64_t reboot_gap_ns_ = 0;
  uint32_t last_boot_ms_ = 0;
  int64_t window_start_ns_ = -1;
  uint8_t missing_ = 0;
  uint32_t restarts_ = 0;
  bool gps_ok_ = false;
};

}  // namespace homeward::drivers
