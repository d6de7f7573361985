#pragma once
// Reading the autopilot's own configuration instead of assuming it. The parameters that decide
// how the firmware turns homeward's setpoints into flight, and what its failsafes do while
// homeward flies, are asked for by name with PARAM_REQUEST_READ (common.xml; param_index -1) at
// link-up and again after every reboot, each request retried until its PARAM_VALUE comes or
// the attempts run out; an unanswered parameter is then missing, and the configured value
// stands in for it (the reader says which).
//
// ArduCopter 4.5: WPNAV_SPEED_UP and WPNAV_SPEED_DN (cm/s) are the climb rates that
// SET_ATTITUDE_TARGET's thrust 1 and 0 stand for in GUIDED_NOGPS, and WPNAV_ACCEL_Z (cm/s/s)
// slews the climb rate (ModeGuided::angle_control_start sets the position controller's
// vertical limits from AC_WPNav, not from PILOT_*); GUID_TIMEOUT (s), GUID_OPTIONS (bit 3:
// thrust as thrust), ANGLE_MAX (cdeg), FS_EKF_ACTION and FS_EKF_THRESH. PX4 1.15:
// COM_OF_LOSS_T (s), COM_OBL_RC_ACT, COM_POSCTL_NAVL, MPC_THR_HOVER, MPC_Z_VEL_MAX_UP and
// MPC_Z_VEL_MAX_DN (m/s).
//
// PARAM_VALUE's float holds ArduPilot's values cast to float (its PARAM_ENCODE_C_CAST) but PX4's
// integer parameters byte for byte (PARAM_ENCODE_BYTEWISE): the profile says which.
//
// Pure logic, no allocation: frames and the time in, request frames out.

#include <cstddef>
#include <cstdint>
#include <optional>
#include <string_view>

#include "homeward/drivers/autopilot/autopilot_types.hpp"
#include "homeward/drivers/mavlink/frame.hpp"
#include "homeward/drivers/mavlink/messages.hpp"

namespace homeward::drivers {

class FirmwareParameters {
 public:
  FirmwareParameters(AutopilotProfile profile, uint8_t target_system, uint8_t target_component,
                     double retry_s, int attempts);

  /// Link-up or a reboot: every parameter is asked for again.
  void restart(int64_t now_ns);
  /// A PARAM_VALUE from the autopilot; true when it answered one of ours.
  bool on_value(const mavlink::ParamValue& value);
  /// Writes at most one PARAM_REQUEST_READ due at now_ns into out (kMaxFrameLength bytes);
  /// returns its length. An answer not in after the last attempt's retry period is missing.
  std::size_t produce(int64_t now_ns, mavlink::Encoder& encoder, uint8_t* out);
  /// When produce() next has something to do (INT64_MAX: nothing).
  int64_t next_due_ns() const;

  const FirmwareParameterTable& table() const { return table_; }
  /// A received value by name; nothing while it is pending or missing.
  std::optional<float> value(std::string_view name) const;

 private:
  void update_complete();

  // Requests go out one at a time this far apart: eight take 40 ms, and the autopilot's
  // answers do not crowd a 57600-baud telemetry radio.
  static constexpr int64_t kRequestSpacingNs = 5'000'000;

  AutopilotProfile profile_;
  uint8_t target_system_;
  uint8_t target_component_;
  int64_t retry_ns_;
  int attempts_;
  FirmwareParameterTable table_;
  int tries_[FirmwareParameterTable::kCapacity] = {};
  int64_t sent_ns_[FirmwareParameterTable::kCapacity] = {};
  int64_t next_send_ns_ = 0;
  bool started_ = false;
};

/// The value a table holds for name, if received.
std::optional<float> parameter_value(const FirmwareParameterTable& table, std::string_view name);

}  // namespace homeward::drivers
