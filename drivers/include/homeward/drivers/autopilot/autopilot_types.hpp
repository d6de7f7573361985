#pragma once
// What the control loop and the autopilot driver exchange, in homeward's frames (FLU body,
// ENU local). Fixed-size and trivially copyable, so they travel through SpscRings.

#include <cstddef>
#include <cstdint>

#include "homeward/common/flight_mode.hpp"

namespace homeward::drivers {

/// The flight modes homeward asks for or sees (common/flight_mode.hpp: the one enum, shared with
/// the messages), independent of the autopilot's own numbering.
using ::homeward::FlightMode;
using ::homeward::to_string;

/// An attitude setpoint for the offboard stream. Roll and pitch are ZYX Euler angles of the FLU
/// body in ENU (positive pitch tilts the nose down); yaw is commanded as a rate, positive
/// counter-clockwise seen from above; climb rate is positive up.
struct AttitudeSetpoint {
  int64_t t_ns = 0;
  double roll_rad = 0.0;
  double pitch_rad = 0.0;
  double yaw_rate_rad_s = 0.0;
  double climb_rate_mps = 0.0;
};

struct ModeRequest {
  uint32_t id = 0;
  FlightMode mode = FlightMode::kUnknown;
};

/// Acknowledgement of a ModeRequest (or its failure after retries).
struct ModeResult {
  uint32_t id = 0;
  FlightMode mode = FlightMode::kUnknown;
  bool accepted = false;
  uint8_t mav_result = 0;  // MAV_RESULT, 255 when no COMMAND_ACK came
};

enum class AutopilotProfile : uint8_t { kPx4, kArduPilot };

/// Where a firmware parameter's value stands (firmware_parameters.hpp).
enum class ParameterState : uint8_t {
  kPending,   // asked for, no answer yet
  kReceived,  // the firmware's PARAM_VALUE came
  kMissing,   // no answer after every attempt: the configured value stands in
};

/// The firmware parameters homeward depends on, as read from the autopilot.
struct FirmwareParameterTable {
  static constexpr std::size_t kCapacity = 8;
  struct Entry {
    char name[17] = {};  // MAVLink param_id, NUL-terminated
    float value = 0.0f;
    ParameterState state = ParameterState::kPending;
  };
  Entry entries[kCapacity] = {};
  uint8_t count = 0;
  // Every entry received or missing; generation counts the readings (link-up, each reboot), so
  // that a reader applies each once.
  bool complete = false;
  uint32_t generation = 0;
};

struct AutopilotTelemetry {
  int64_t t_ns = 0;  // when this snapshot was made
  int64_t last_heartbeat_ns = 0;
  bool link_ok = false;  // a heartbeat from the autopilot within the link timeout
  bool armed = false;
  FlightMode mode = FlightMode::kUnknown;
  uint32_t custom_mode = 0;  // as the autopilot reported it
  // HEARTBEAT.system_status (MAV_STATE). Both firmwares report MAV_STATE_CRITICAL while one of
  // their failsafes is active (ArduCopter GCS_MAVLINK_Copter::vehicle_system_status(): any
  // failsafe, the EKF's included; PX4 HEARTBEAT.hpp: vehicle_status.failsafe while armed):
  // what corroborates a mode change as the firmware's own.
  uint8_t system_status = 0;
  bool failsafe_active = false;  // system_status CRITICAL or EMERGENCY
  // Attitude: C_enu_flu as a quaternion (w, x, y, z), and its ZYX Euler angles.
  double q_enu_flu[4] = {1.0, 0.0, 0.0, 0.0};
  double roll_rad = 0.0;
  double pitch_rad = 0.0;
  double yaw_rad = 0.0;
  double rates_flu_rad_s[3] = {0.0, 0.0, 0.0};
  int64_t attitude_t_ns = 0;
  // Local position and velocity, ENU.
  double position_enu_m[3] = {0.0, 0.0, 0.0};
  double velocity_enu_mps[3] = {0.0, 0.0, 0.0};
  int64_t position_t_ns = 0;
  // VFR_HUD's climb: the autopilot's vertical speed (baro-aided), up, valid without GPS.
  double climb_rate_mps = 0.0;
  int64_t climb_t_ns = 0;
  // GPS.
  uint8_t gps_fix_type = 0;
  uint8_t gps_satellites = 0;
  bool gps_ok = false;  // 3D fix or better
  int32_t gps_lat_e7 = 0;
  int32_t gps_lon_e7 = 0;
  int32_t gps_alt_mm = 0;
  int64_t gps_t_ns = 0;
  // MISSION_CURRENT: the mission item the autopilot flies to (or flew last), of how many.
  // total is a MAVLink 2 extension: 0 where the autopilot leaves it out, UINT16_MAX for no
  // mission (PX4's mavlink_mission.cpp).
  uint16_t mission_seq = 0;
  uint16_t mission_total = 0;
  int64_t mission_t_ns = 0;
  // Battery.
  double battery_voltage_v = 0.0;
  int8_t battery_remaining_pct = -1;
  // Bit i: TelemetryStream i is below its requested rate (telemetry_streams.hpp).
  uint8_t telemetry_missing = 0;
  // Link health (this driver's counters).
  uint64_t frames_in = 0;
  uint64_t frames_dropped = 0;
  // Frames the driver would not use: a NaN or Inf in a field it reads (the whole message is
  // dropped, the previous value stays), or sent by another component on the vehicle's system
  // (a camera's or an ADS-B receiver's HEARTBEAT is not the autopilot's).
  uint64_t frames_nonfinite = 0;
  uint64_t frames_foreign = 0;
  uint64_t setpoints_out = 0;
  FirmwareParameterTable parameters;
};

}  // namespace homeward::drivers
