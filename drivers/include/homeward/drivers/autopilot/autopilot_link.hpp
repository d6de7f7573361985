#pragma once
// The offboard protocol that PX4 and ArduPilot accept, as pure logic: it consumes decoded
// frames and the time, and produces the frames to send. No I/O and no clock of its own, so tests
// drive it frame by frame; AutopilotDriver is the thread and serial port around it.
//
// What it does (PROTOCOLS.md, "Offboard semantics"):
// - a companion HEARTBEAT (MAV_TYPE_ONBOARD_CONTROLLER, component 191) at 1 Hz;
// - a SET_ATTITUDE_TARGET stream at the setpoint rate while the control loop's setpoint is
//   fresh; it stops when the setpoint goes stale, so the autopilot's own loss-of-offboard
//   failsafe takes over if control dies;
// - vertical speed carried as the profile wants it: ArduPilot (GUID_OPTIONS bit 3 clear) reads
//   thrust 0..1 as a climb rate with 0.5 holding altitude; PX4 reads normalised thrust, so the
//   PX4 profile closes the vertical-speed loop itself (PI around the hover thrust, divided by
//   the tilt's cosine);
// - mode switches with COMMAND_LONG (MAV_CMD_DO_SET_MODE), retried until COMMAND_ACK; a switch
//   to offboard waits, on PX4, until the stream has run for the configured lead (PX4 requires
//   > 2 Hz for > 1 s before OFFBOARD is accepted; ArduPilot needs none, see stream_lead_s), then
//   for a HEARTBEAT newer than that (asked for with
//   MAV_CMD_REQUEST_MESSAGE), held heartbeat_hold_s so that control judges it first: a pilot's
//   switch in the meantime withdraws the request instead of being overridden;
// - telemetry (HEARTBEAT, ATTITUDE, LOCAL_POSITION_NED, VFR_HUD, GPS_RAW_INT, SYS_STATUS) into
//   AutopilotTelemetry in FLU/ENU, and link loss when heartbeats stop; each message requested
//   at its rate at link-up and after a reboot, and named when it does not come
//   (telemetry_streams.hpp);
// - the firmware parameters homeward's thrust mapping and safety rules depend on, read at
//   link-up and after a reboot (firmware_parameters.hpp); the thrust mapping uses them;
// - a waypoint mission from the ground station uploaded with the MAVLink mission protocol
//   (mission_protocol.hpp), its items answered as the autopilot requests them.

#include <array>
#include <cstddef>
#include <cstdint>
#include <limits>
#include <optional>
#include <string>

#include "homeward/common/config.hpp"
#include "homeward/drivers/autopilot/autopilot_types.hpp"
#include "homeward/drivers/autopilot/firmware_parameters.hpp"
#include "homeward/drivers/autopilot/telemetry_streams.hpp"
#include "homeward/drivers/mavlink/frame.hpp"
#include "homeward/drivers/mission/mission_protocol.hpp"

namespace homeward::drivers {

namespace mavlink {
struct CommandAck;
}  // namespace mavlink

struct AutopilotConfig {
  std::string device = "/dev/ttyUSB0";
  int baud = 921600;
  AutopilotProfile profile = AutopilotProfile::kArduPilot;
  uint8_t system_id = 1;  // the companion shares the vehicle's system id
  uint8_t component_id = 191;
  uint8_t target_system = 1;
  uint8_t target_component = 1;
  double setpoint_rate_hz = 50.0;
  // The I/O thread: SCHED_FIFO at this priority (0: the default scheduler), below the control
  // loop's, so that a setpoint goes to the wire as soon as the loop has written it; a CPU.
  int io_priority = 70;
  int io_cpu = -1;
  double heartbeat_rate_hz = 1.0;
  double link_timeout_s = 1.5;
  double setpoint_max_age_s = 0.2;
  // PX4 only (stream_lead_s()): how long the setpoint stream runs before OFFBOARD is asked for.
  double offboard_stream_lead_s = 1.1;
  double command_retry_s = 0.5;
  int command_attempts = 4;
  // An offboard switch goes out only on a HEARTBEAT newer than the stream's lead (asked for
  // with MAV_CMD_REQUEST_MESSAGE; PX4 sends one only at 1 Hz, not on a mode change), this long
  // after it: the control loop sees that HEARTBEAT first, and withdraws the switch if it shows
  // the pilot's mode. Two control periods.
  double heartbeat_hold_s = 0.04;
  // ArduPilot: the climb rates that thrust 1 and thrust 0 stand for. The firmware's
  // WPNAV_SPEED_UP / WPNAV_SPEED_DN replace these once read (firmware_parameters.hpp); these
  // are its defaults, used only where the parameters never arrive.
  double climb_rate_max_up_mps = 2.5;
  double climb_rate_max_down_mps = 1.5;
  // PX4: vertical-speed loop around the hover thrust (MPC_THR_HOVER once read).
  double hover_thrust = 0.5;
  double climb_kp = 0.08;
  double climb_ki = 0.03;
  // The vertical speed the loop runs on (LOCAL_POSITION_NED, else VFR_HUD's climb) is used
  // only while younger than this; older, the integrator freezes at hover thrust.
  double climb_max_age_s = 0.5;
  double thrust_min = 0.1;
  double thrust_max = 0.9;
  // Optional MAVLink signing of the autopilot link (a 64-hex-digit key).
  std::string signing_key_hex;
  // The telemetry requested at link-up and after reboots (telemetry_streams.hpp).
  TelemetryStreamsConfig telemetry;

  void read(const ConfigNode& node);
  void validate(const ConfigNode& node) const;
  /// How long the stream must lead the offboard switch. PX4: offboard_stream_lead_s (its
  /// commander refuses OFFBOARD without a setpoint stream already flowing). ArduPilot: none.
  /// Its GUIDED_NOGPS starts level at zero climb (ModeGuided::angle_control_start) and drops
  /// any target sent before the switch, and SET_ATTITUDE_TARGET is ignored outside the guided
  /// modes. A lead would only let AUTO fly on at cruise speed past the map's end.
  double stream_lead_s() const {
    return profile == AutopilotProfile::kPx4 ? offboard_stream_lead_s : 0.0;
  }
};

/// The autopilot's custom_mode for a FlightMode, and back.
uint32_t encode_custom_mode(AutopilotProfile profile, FlightMode mode);
FlightMode decode_custom_mode(AutopilotProfile profile, uint32_t custom_mode);
/// ArduCopter's own name of its custom_mode ("GUIDED_NOGPS"), for logs and reports.
const char* ardupilot_mode_name(uint32_t custom_mode);
/// PX4's own name of its custom_mode ("AUTO.MISSION", "OFFBOARD"), for logs and reports.
std::string px4_mode_name(uint32_t custom_mode);
/// The command that switches to a mode: MAV_CMD_DO_SET_MODE, or for ArduPilot's AUTO
/// MAV_CMD_MISSION_START (which also starts the mission from the ground).
uint16_t mode_command(AutopilotProfile profile, FlightMode mode);
/// COMMAND_LONG param2/param3 of MAV_CMD_DO_SET_MODE for a mode.
void set_mode_params(AutopilotProfile profile, FlightMode mode, float& param2, float& param3);

class AutopilotLink {
 public:
  static constexpr std::size_t kMissionFrames = 2;
  // Heartbeat, setpoint, mode command, a telemetry request, a parameter request and up to
  // kMissionFrames mission frames in one produce().
  static constexpr std::size_t kOutputCapacity = (6 + kMissionFrames) * mavlink::kMaxFrameLength;

  explicit AutopilotLink(const AutopilotConfig& config);

  void on_frame(const mavlink::Frame& frame, int64_t now_ns);
  /// A new setpoint goes out at the next produce(), then repeats at the setpoint rate.
  void set_setpoint(const AttitudeSetpoint& setpoint) {
    setpoint_ = setpoint;
    setpoint_new_ = true;
  }
  /// A mode switch, retried until acknowledged. A request for kUnknown withdraws the one in
  /// flight (its retries stop; its outcome reports it refused).
  void request_mode(const ModeRequest& request, int64_t now_ns);

  /// Uploads a waypoint mission to the autopilot (replacing one in progress); the outcome
  /// comes from take_mission_result().
  void upload_mission(const mission::Mission& mission, int64_t now_ns);
  /// The MAV_MISSION_RESULT of the last upload, once, when it has ended.
  std::optional<uint8_t> take_mission_result() { return mission_.take_result(); }

  /// Writes the frames due at now_ns into out (kOutputCapacity bytes). Returns the byte count.
  std::size_t produce(int64_t now_ns, uint8_t* out);
  /// When produce() next has something to send.
  int64_t next_due_ns() const;

  AutopilotTelemetry telemetry(int64_t now_ns) const;
  /// The outcome of the last mode request, once, when it is known.
  bool take_mode_result(ModeResult& out);
  /// The thrust the last setpoint frame carried, for tests and logs.
  float last_thrust() const { return last_thrust_; }
  /// PX4: whether the last setpoint's vertical loop ran on a fresh vertical speed.
  bool climb_loop_fresh() const { return climb_loop_fresh_; }

 private:
  struct Pending {
    ModeRequest request;
    int attempts = 0;
    int64_t last_sent_ns = 0;
    uint8_t confirmation = 0;
    int64_t heartbeat_asked_ns = -1;  // offboard: when the fresh HEARTBEAT was requested
  };

  std::size_t encode_setpoint(int64_t now_ns, uint8_t* out);
  std::size_t produce_mode_command(int64_t now_ns, uint8_t* out);
  /// Offboard: true once a HEARTBEAT newer than the stream's lead has been heard, and held for
  /// heartbeat_hold_s; asks for one (written to out, length in n) until then.
  bool fresh_heartbeat_held(int64_t now_ns, uint8_t* out, std::size_t& n);
  float thrust_for(double climb_rate_mps, double dt_s, int64_t now_ns);
  /// The thrust mapping from the firmware's parameters where read, else from the configuration.
  void apply_parameters();
  /// A COMMAND_ACK: the stream requests' and the pending mode request's answer.
  void on_command_ack(const mavlink::CommandAck& ack, int64_t now_ns);

  AutopilotConfig config_;
  mavlink::Encoder encoder_;
  AutopilotTelemetry telemetry_;
  std::optional<AttitudeSetpoint> setpoint_;
  std::optional<Pending> pending_;
  std::optional<ModeResult> result_;
  int64_t next_heartbeat_ns_ = 0;
  int64_t next_setpoint_ns_ = 0;
  int64_t stream_start_ns_ = -1;
  int64_t last_setpoint_sent_ns_ = -1;
  double climb_integral_ = 0.0;
  float last_thrust_ = 0.0f;
  bool climb_loop_fresh_ = false;
  int64_t boot_ns_ = -1;
  bool setpoint_new_ = false;
  bool heard_heartbeat_ = false;
  mission::MissionSender mission_;
  TelemetryStreams streams_;
  FirmwareParameters parameters_;
  uint32_t parameter_restarts_ = 0;  // streams_.restarts() when the parameters were last asked
  double climb_up_mps_;              // the thrust mapping in use (apply_parameters)
  double climb_down_mps_;
  double hover_thrust_;
  // PX4: MPC_Z_VEL_MAX_UP / MPC_Z_VEL_MAX_DN once read (infinite until then).
  double z_vel_max_up_mps_ = std::numeric_limits<double>::infinity();
  double z_vel_max_dn_mps_ = std::numeric_limits<double>::infinity();
  // Mission items answering requests that on_frame() received, sent by the next produce().
  std::array<uint8_t, kMissionFrames * mavlink::kMaxFrameLength> mission_out_{};
  std::size_t mission_out_len_ = 0;
};

}  // namespace homeward::drivers
