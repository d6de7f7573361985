#pragma once
// The MAVLink 2 messages homeward speaks, from the official common.xml and minimal.xml. Each
// struct's fields carry common.xml's names and units; kFields is the wire order (see
// message_codec.hpp), checked at compile time against kCrcExtra.

#include <cstdint>
#include <string_view>
#include <tuple>

#include "homeward/drivers/mavlink/message_codec.hpp"
#include "homeward/drivers/mavlink/simulator_messages.hpp"

namespace homeward::drivers::mavlink {

/// HEARTBEAT (0): Vehicle or component presence, type and mode, at 1 Hz or more.
struct Heartbeat {
  static constexpr uint32_t kId = 0;
  static constexpr std::string_view kName = "HEARTBEAT";
  static constexpr uint8_t kCrcExtra = 50;
  static constexpr FieldSpec kFields[] = {
      {"uint32_t", "custom_mode", 0, false},  {"uint8_t", "type", 0, false},
      {"uint8_t", "autopilot", 0, false},     {"uint8_t", "base_mode", 0, false},
      {"uint8_t", "system_status", 0, false}, {"uint8_t", "mavlink_version", 0, false},
  };
  uint32_t custom_mode = 0;
  uint8_t type = 0;
  uint8_t autopilot = 0;
  uint8_t base_mode = 0;
  uint8_t system_status = 0;
  uint8_t mavlink_version = 3;
  template <class S>
  static auto tie(S& s) {
    return std::tie(s.custom_mode, s.type, s.autopilot, s.base_mode, s.system_status,
                    s.mavlink_version);
  }
};
static_assert(message_definition_ok<Heartbeat>());

/// SYS_STATUS (1): Onboard sensors' health, battery and link errors.
struct SysStatus {
  static constexpr uint32_t kId = 1;
  static constexpr std::string_view kName = "SYS_STATUS";
  static constexpr uint8_t kCrcExtra = 124;
  static constexpr FieldSpec kFields[] = {
      {"uint32_t", "onboard_control_sensors_present", 0, false},
      {"uint32_t", "onboard_control_sensors_enabled", 0, false},
      {"uint32_t", "onboard_control_sensors_health", 0, false},
      {"uint16_t", "load", 0, false},
      {"uint16_t", "voltage_battery", 0, false},
      {"int16_t", "current_battery", 0, false},
      {"uint16_t", "drop_rate_comm", 0, false},
      {"uint16_t", "errors_comm", 0, false},
      {"uint16_t", "errors_count1", 0, false},
      {"uint16_t", "errors_count2", 0, false},
      {"uint16_t", "errors_count3", 0, false},
      {"uint16_t", "errors_count4", 0, false},
      {"int8_t", "battery_remaining", 0, false},
      {"uint32_t", "onboard_control_sensors_present_extended", 0, true},
      {"uint32_t", "onboard_control_sensors_enabled_extended", 0, true},
      {"uint32_t", "onboard_control_sensors_health_extended", 0, true},
  };
  uint32_t onboard_control_sensors_present = 0;
  uint32_t onboard_control_sensors_enabled = 0;
  uint32_t onboard_control_sensors_health = 0;
  uint16_t load = 0;
  uint16_t voltage_battery = 0;
  int16_t current_battery = 0;
  uint16_t drop_rate_comm = 0;
  uint16_t errors_comm = 0;
  uint16_t errors_count1 = 0;
  uint16_t errors_count2 = 0;
  uint16_t errors_count3 = 0;
  uint16_t errors_count4 = 0;
  int8_t battery_remaining = 0;
  uint32_t onboard_control_sensors_present_extended = 0;
  uint32_t onboard_control_sensors_enabled_extended = 0;
  uint32_t onboard_control_sensors_health_extended = 0;
  template <class S>
  static auto tie(S& s) {
    return std::tie(
        s.onboard_control_sensors_present, s.onboard_control_sensors_enabled,
        s.onboard_control_sensors_health, s.load, s.voltage_battery, s.current_battery,
        s.drop_rate_comm, s.errors_comm, s.errors_count1, s.errors_count2, s.errors_count3,
        s.errors_count4, s.battery_remaining, s.onboard_control_sensors_present_extended,
        s.onboard_control_sensors_enabled_extended, s.onboard_control_sensors_health_extended);
  }
};
static_assert(message_definition_ok<SysStatus>());

/// GPS_RAW_INT (24): Raw GPS fix: lat/lon in degE7, alt in mm, fix_type (0-1 none, 3 3D).
struct GpsRawInt {
  static constexpr uint32_t kId = 24;
  static constexpr std::string_view kName = "GPS_RAW_INT";
  static constexpr uint8_t kCrcExtra = 24;
  static constexpr FieldSpec kFields[] = {
      {"uint64_t", "time_usec", 0, false},   {"int32_t", "lat", 0, false},
      {"int32_t", "lon", 0, false},          {"int32_t", "alt", 0, false},
      {"uint16_t", "eph", 0, false},         {"uint16_t", "epv", 0, false},
      {"uint16_t", "vel", 0, false},         {"uint16_t", "cog", 0, false},
      {"uint8_t", "fix_type", 0, false},     {"uint8_t", "satellites_visible", 0, false},
      {"int32_t", "alt_ellipsoid", 0, true}, {"uint32_t", "h_acc", 0, true},
      {"uint32_t", "v_acc", 0, true},        {"uint32_t", "vel_acc", 0, true},
      {"uint32_t", "hdg_acc", 0, true},      {"uint16_t", "yaw", 0, true},
  };
  uint64_t time_usec = 0;
  int32_t lat = 0;
  int32_t lon = 0;
  int32_t alt = 0;
  uint16_t eph = 0;
  uint16_t epv = 0;
  uint16_t vel = 0;
  uint16_t cog = 0;
  uint8_t fix_type = 0;
  uint8_t satellites_visible = 0;
  int32_t alt_ellipsoid = 0;
  uint32_t h_acc = 0;
  uint32_t v_acc = 0;
  uint32_t vel_acc = 0;
  uint32_t hdg_acc = 0;
  uint16_t yaw = 0;
  template <class S>
  static auto tie(S& s) {
    return std::tie(s.time_usec, s.lat, s.lon, s.alt, s.eph, s.epv, s.vel, s.cog, s.fix_type,
                    s.satellites_visible, s.alt_ellipsoid, s.h_acc, s.v_acc, s.vel_acc, s.hdg_acc,
                    s.yaw);
  }
};
static_assert(message_definition_ok<GpsRawInt>());

/// ATTITUDE (30): Attitude in the NED frame (roll, pitch, yaw of FRD body), radians.
struct Attitude {
  static constexpr uint32_t kId = 30;
  static constexpr std::string_view kName = "ATTITUDE";
  static constexpr uint8_t kCrcExtra = 39;
  static constexpr FieldSpec kFields[] = {
      {"uint32_t", "time_boot_ms", 0, false}, {"float", "roll", 0, false},
      {"float", "pitch", 0, false},           {"float", "yaw", 0, false},
      {"float", "rollspeed", 0, false},       {"float", "pitchspeed", 0, false},
      {"float", "yawspeed", 0, false},
  };
  uint32_t time_boot_ms = 0;
  float roll = 0;
  float pitch = 0;
  float yaw = 0;
  float rollspeed = 0;
  float pitchspeed = 0;
  float yawspeed = 0;
  template <class S>
  static auto tie(S& s) {
    return std::tie(s.time_boot_ms, s.roll, s.pitch, s.yaw, s.rollspeed, s.pitchspeed, s.yawspeed);
  }
};
static_assert(message_definition_ok<Attitude>());

/// LOCAL_POSITION_NED (32): Local position and velocity, NED, metres.
struct LocalPositionNed {
  static constexpr uint32_t kId = 32;
  static constexpr std::string_view kName = "LOCAL_POSITION_NED";
  static constexpr uint8_t kCrcExtra = 185;
  static constexpr FieldSpec kFields[] = {
      {"uint32_t", "time_boot_ms", 0, false},
      {"float", "x", 0, false},
      {"float", "y", 0, false},
      {"float", "z", 0, false},
      {"float", "vx", 0, false},
      {"float", "vy", 0, false},
      {"float", "vz", 0, false},
  };
  uint32_t time_boot_ms = 0;
  float x = 0;
  float y = 0;
  float z = 0;
  float vx = 0;
  float vy = 0;
  float vz = 0;
  template <class S>
  static auto tie(S& s) {
    return std::tie(s.time_boot_ms, s.x, s.y, s.z, s.vx, s.vy, s.vz);
  }
};
static_assert(message_definition_ok<LocalPositionNed>());

/// VFR_HUD (74): the HUD's metrics. homeward reads `climb`, the autopilot's estimate of the
/// vertical speed (m/s, up), which a baro-aided EKF keeps valid after GPS is lost, when PX4 no
/// longer sends LOCAL_POSITION_NED (it needs a valid horizontal estimate).
struct VfrHud {
  static constexpr uint32_t kId = 74;
  static constexpr std::string_view kName = "VFR_HUD";
  static constexpr uint8_t kCrcExtra = 20;
  static constexpr FieldSpec kFields[] = {
      {"float", "airspeed", 0, false},  {"float", "groundspeed", 0, false},
      {"float", "alt", 0, false},       {"float", "climb", 0, false},
      {"int16_t", "heading", 0, false}, {"uint16_t", "throttle", 0, false},
  };
  float airspeed = 0;
  float groundspeed = 0;
  float alt = 0;
  float climb = 0;
  int16_t heading = 0;
  uint16_t throttle = 0;
  template <class S>
  static auto tie(S& s) {
    return std::tie(s.airspeed, s.groundspeed, s.alt, s.climb, s.heading, s.throttle);
  }
};
static_assert(message_definition_ok<VfrHud>());

/// PARAM_REQUEST_READ (20): asks for one parameter's value, by name (param_index -1) or by
/// index; answered by PARAM_VALUE.
struct ParamRequestRead {
  static constexpr uint32_t kId = 20;
  static constexpr std::string_view kName = "PARAM_REQUEST_READ";
  static constexpr uint8_t kCrcExtra = 214;
  static constexpr FieldSpec kFields[] = {
      {"int16_t", "param_index", 0, false},
      {"uint8_t", "target_system", 0, false},
      {"uint8_t", "target_component", 0, false},
      {"char", "param_id", 16, false},
  };
  int16_t param_index = -1;  // -1: look the parameter up by param_id
  uint8_t target_system = 0;
  uint8_t target_component = 0;
  char param_id[16] = {};  // NUL-terminated only when shorter than 16
  template <class S>
  static auto tie(S& s) {
    return std::tie(s.param_index, s.target_system, s.target_component, s.param_id);
  }
};
static_assert(message_definition_ok<ParamRequestRead>());

/// PARAM_VALUE (22): one parameter's value, sent on request, on a change and in a list.
struct ParamValue {
  static constexpr uint32_t kId = 22;
  static constexpr std::string_view kName = "PARAM_VALUE";
  static constexpr uint8_t kCrcExtra = 220;
  static constexpr FieldSpec kFields[] = {
      {"float", "param_value", 0, false},    {"uint16_t", "param_count", 0, false},
      {"uint16_t", "param_index", 0, false}, {"char", "param_id", 16, false},
      {"uint8_t", "param_type", 0, false},
  };
  // ArduPilot casts every type to this float (MAV_PROTOCOL_CAPABILITY_PARAM_ENCODE_C_CAST);
  // PX4 puts an integer parameter's bytes in it (PARAM_ENCODE_BYTEWISE).
  float param_value = 0;
  uint16_t param_count = 0;
  uint16_t param_index = 0;
  char param_id[16] = {};
  uint8_t param_type = 0;  // MAV_PARAM_TYPE: 6 INT32, 9 REAL32
  template <class S>
  static auto tie(S& s) {
    return std::tie(s.param_value, s.param_count, s.param_index, s.param_id, s.param_type);
  }
};
static_assert(message_definition_ok<ParamValue>());

/// PARAM_SET (23): sets an onboard parameter (the bench sets SITL's SIM_* parameters with it).
struct ParamSet {
  static constexpr uint32_t kId = 23;
  static constexpr std::string_view kName = "PARAM_SET";
  static constexpr uint8_t kCrcExtra = 168;
  static constexpr FieldSpec kFields[] = {
      {"float", "param_value", 0, false},        {"uint8_t", "target_system", 0, false},
      {"uint8_t", "target_component", 0, false}, {"char", "param_id", 16, false},
      {"uint8_t", "param_type", 0, false},
  };
  float param_value = 0;
  uint8_t target_system = 0;
  uint8_t target_component = 0;
  char param_id[16] = {};
  uint8_t param_type = 0;  // MAV_PARAM_TYPE; 9 REAL32
  template <class S>
  static auto tie(S& s) {
    return std::tie(s.param_value, s.target_system, s.target_component, s.param_id, s.param_type);
  }
};
static_assert(message_definition_ok<ParamSet>());

/// MISSION_ITEM_REACHED (46): the vehicle reached mission item seq.
struct MissionItemReached {
  static constexpr uint32_t kId = 46;
  static constexpr std::string_view kName = "MISSION_ITEM_REACHED";
  static constexpr uint8_t kCrcExtra = 11;
  static constexpr FieldSpec kFields[] = {
      {"uint16_t", "seq", 0, false},
  };
  uint16_t seq = 0;
  template <class S>
  static auto tie(S& s) {
    return std::tie(s.seq);
  }
};
static_assert(message_definition_ok<MissionItemReached>());

/// REQUEST_DATA_STREAM (66): the older way to ask for telemetry, by stream group
/// (MAV_DATA_STREAM), for an autopilot that refuses MAV_CMD_SET_MESSAGE_INTERVAL. Deprecated in
/// common.xml but still served by ArduPilot (GCS_MAVLINK::handle_request_data_stream).
struct RequestDataStream {
  static constexpr uint32_t kId = 66;
  static constexpr std::string_view kName = "REQUEST_DATA_STREAM";
  static constexpr uint8_t kCrcExtra = 148;
  static constexpr FieldSpec kFields[] = {
      {"uint16_t", "req_message_rate", 0, false}, {"uint8_t", "target_system", 0, false},
      {"uint8_t", "target_component", 0, false},  {"uint8_t", "req_stream_id", 0, false},
      {"uint8_t", "start_stop", 0, false},
  };
  uint16_t req_message_rate = 0;
  uint8_t target_system = 0;
  uint8_t target_component = 0;
  uint8_t req_stream_id = 0;
  uint8_t start_stop = 0;
  template <class S>
  static auto tie(S& s) {
    return std::tie(s.req_message_rate, s.target_system, s.target_component, s.req_stream_id,
                    s.start_stop);
  }
};
static_assert(message_definition_ok<RequestDataStream>());

/// COMMAND_LONG (76): A command (MAV_CMD) with seven float parameters.
struct CommandLong {
  static constexpr uint32_t kId = 76;
  static constexpr std::string_view kName = "COMMAND_LONG";
  static constexpr uint8_t kCrcExtra = 152;
  static constexpr FieldSpec kFields[] = {
      {"float", "param1", 0, false},          {"float", "param2", 0, false},
      {"float", "param3", 0, false},          {"float", "param4", 0, false},
      {"float", "param5", 0, false},          {"float", "param6", 0, false},
      {"float", "param7", 0, false},          {"uint16_t", "command", 0, false},
      {"uint8_t", "target_system", 0, false}, {"uint8_t", "target_component", 0, false},
      {"uint8_t", "confirmation", 0, false},
  };
  float param1 = 0;
  float param2 = 0;
  float param3 = 0;
  float param4 = 0;
  float param5 = 0;
  float param6 = 0;
  float param7 = 0;
  uint16_t command = 0;
  uint8_t target_system = 0;
  uint8_t target_component = 0;
  uint8_t confirmation = 0;
  template <class S>
  static auto tie(S& s) {
    return std::tie(s.param1, s.param2, s.param3, s.param4, s.param5, s.param6, s.param7, s.command,
                    s.target_system, s.target_component, s.confirmation);
  }
};
static_assert(message_definition_ok<CommandLong>());

/// MANUAL_CONTROL (69): a pilot's sticks (joystick or RC through the ground station), each axis
/// in [-1000, 1000], z (thrust) in [0, 1000] with 500 centred for the altitude modes.
struct ManualControl {
  static constexpr uint32_t kId = 69;
  static constexpr std::string_view kName = "MANUAL_CONTROL";
  static constexpr uint8_t kCrcExtra = 243;
  static constexpr FieldSpec kFields[] = {
      {"int16_t", "x", 0, false},        {"int16_t", "y", 0, false},
      {"int16_t", "z", 0, false},        {"int16_t", "r", 0, false},
      {"uint16_t", "buttons", 0, false}, {"uint8_t", "target", 0, false},
  };
  int16_t x = 0;
  int16_t y = 0;
  int16_t z = 0;
  int16_t r = 0;
  uint16_t buttons = 0;
  uint8_t target = 0;
  template <class S>
  static auto tie(S& s) {
    return std::tie(s.x, s.y, s.z, s.r, s.buttons, s.target);
  }
};
static_assert(message_definition_ok<ManualControl>());

/// COMMAND_ACK (77): The result of a command (MAV_RESULT).
struct CommandAck {
  static constexpr uint32_t kId = 77;
  static constexpr std::string_view kName = "COMMAND_ACK";
  static constexpr uint8_t kCrcExtra = 143;
  static constexpr FieldSpec kFields[] = {
      {"uint16_t", "command", 0, false},     {"uint8_t", "result", 0, false},
      {"uint8_t", "progress", 0, true},      {"int32_t", "result_param2", 0, true},
      {"uint8_t", "target_system", 0, true}, {"uint8_t", "target_component", 0, true},
  };
  uint16_t command = 0;
  uint8_t result = 0;
  uint8_t progress = 0;
  int32_t result_param2 = 0;
  uint8_t target_system = 0;
  uint8_t target_component = 0;
  template <class S>
  static auto tie(S& s) {
    return std::tie(s.command, s.result, s.progress, s.result_param2, s.target_system,
                    s.target_component);
  }
};
static_assert(message_definition_ok<CommandAck>());

/// SET_ATTITUDE_TARGET (82): Offboard attitude setpoint: q (w, x, y, z) of FRD body in NED, body
/// rates, thrust.
struct SetAttitudeTarget {
  static constexpr uint32_t kId = 82;
  static constexpr std::string_view kName = "SET_ATTITUDE_TARGET";
  static constexpr uint8_t kCrcExtra = 49;
  static constexpr FieldSpec kFields[] = {
      {"uint32_t", "time_boot_ms", 0, false}, {"float", "q", 4, false},
      {"float", "body_roll_rate", 0, false},  {"float", "body_pitch_rate", 0, false},
      {"float", "body_yaw_rate", 0, false},   {"float", "thrust", 0, false},
      {"uint8_t", "target_system", 0, false}, {"uint8_t", "target_component", 0, false},
      {"uint8_t", "type_mask", 0, false},     {"float", "thrust_body", 3, true},
  };
  uint32_t time_boot_ms = 0;
  float q[4] = {};
  float body_roll_rate = 0;
  float body_pitch_rate = 0;
  float body_yaw_rate = 0;
  float thrust = 0;
  uint8_t target_system = 0;
  uint8_t target_component = 0;
  uint8_t type_mask = 0;
  float thrust_body[3] = {};
  template <class S>
  static auto tie(S& s) {
    return std::tie(s.time_boot_ms, s.q, s.body_roll_rate, s.body_pitch_rate, s.body_yaw_rate,
                    s.thrust, s.target_system, s.target_component, s.type_mask, s.thrust_body);
  }
};
static_assert(message_definition_ok<SetAttitudeTarget>());

/// ATTITUDE_TARGET (83): The attitude setpoint the autopilot is following.
struct AttitudeTarget {
  static constexpr uint32_t kId = 83;
  static constexpr std::string_view kName = "ATTITUDE_TARGET";
  static constexpr uint8_t kCrcExtra = 22;
  static constexpr FieldSpec kFields[] = {
      {"uint32_t", "time_boot_ms", 0, false}, {"float", "q", 4, false},
      {"float", "body_roll_rate", 0, false},  {"float", "body_pitch_rate", 0, false},
      {"float", "body_yaw_rate", 0, false},   {"float", "thrust", 0, false},
      {"uint8_t", "type_mask", 0, false},
  };
  uint32_t time_boot_ms = 0;
  float q[4] = {};
  float body_roll_rate = 0;
  float body_pitch_rate = 0;
  float body_yaw_rate = 0;
  float thrust = 0;
  uint8_t type_mask = 0;
  template <class S>
  static auto tie(S& s) {
    return std::tie(s.time_boot_ms, s.q, s.body_roll_rate, s.body_pitch_rate, s.body_yaw_rate,
                    s.thrust, s.type_mask);
  }
};
static_assert(message_definition_ok<AttitudeTarget>());

/// SET_POSITION_TARGET_LOCAL_NED (84): Offboard position/velocity/acceleration setpoint, local NED.
struct SetPositionTargetLocalNed {
  static constexpr uint32_t kId = 84;
  static constexpr std::string_view kName = "SET_POSITION_TARGET_LOCAL_NED";
  static constexpr uint8_t kCrcExtra = 143;
  static constexpr FieldSpec kFields[] = {
      {"uint32_t", "time_boot_ms", 0, false},
      {"float", "x", 0, false},
      {"float", "y", 0, false},
      {"float", "z", 0, false},
      {"float", "vx", 0, false},
      {"float", "vy", 0, false},
      {"float", "vz", 0, false},
      {"float", "afx", 0, false},
      {"float", "afy", 0, false},
      {"float", "afz", 0, false},
      {"float", "yaw", 0, false},
      {"float", "yaw_rate", 0, false},
      {"uint16_t", "type_mask", 0, false},
      {"uint8_t", "target_system", 0, false},
      {"uint8_t", "target_component", 0, false},
      {"uint8_t", "coordinate_frame", 0, false},
  };
  uint32_t time_boot_ms = 0;
  float x = 0;
  float y = 0;
  float z = 0;
  float vx = 0;
  float vy = 0;
  float vz = 0;
  float afx = 0;
  float afy = 0;
  float afz = 0;
  float yaw = 0;
  float yaw_rate = 0;
  uint16_t type_mask = 0;
  uint8_t target_system = 0;
  uint8_t target_component = 0;
  uint8_t coordinate_frame = 0;
  template <class S>
  static auto tie(S& s) {
    return std::tie(s.time_boot_ms, s.x, s.y, s.z, s.vx, s.vy, s.vz, s.afx, s.afy, s.afz, s.yaw,
                    s.yaw_rate, s.type_mask, s.target_system, s.target_component,
                    s.coordinate_frame);
  }
};
static_assert(message_definition_ok<SetPositionTargetLocalNed>());

/// GIMBAL_DEVICE_SET_ATTITUDE (284): Gimbal device attitude command: q (w, x, y, z), rates, flags.
struct GimbalDeviceSetAttitude {
  static constexpr uint32_t kId = 284;
  static constexpr std::string_view kName = "GIMBAL_DEVICE_SET_ATTITUDE";
  static constexpr uint8_t kCrcExtra = 99;
  static constexpr FieldSpec kFields[] = {
      {"float", "q", 4, false},
      {"float", "angular_velocity_x", 0, false},
      {"float", "angular_velocity_y", 0, false},
      {"float", "angular_velocity_z", 0, false},
      {"uint16_t", "flags", 0, false},
      {"uint8_t", "target_system", 0, false},
      {"uint8_t", "target_component", 0, false},
  };
  float q[4] = {};
  float angular_velocity_x = 0;
  float angular_velocity_y = 0;
  float angular_velocity_z = 0;
  uint16_t flags = 0;
  uint8_t target_system = 0;
  uint8_t target_component = 0;
  template <class S>
  static auto tie(S& s) {
    return std::tie(s.q, s.angular_velocity_x, s.angular_velocity_y, s.angular_velocity_z, s.flags,
                    s.target_system, s.target_component);
  }
};
static_assert(message_definition_ok<GimbalDeviceSetAttitude>());

/// GIMBAL_DEVICE_ATTITUDE_STATUS (285): Gimbal device attitude report.
struct GimbalDeviceAttitudeStatus {
  static constexpr uint32_t kId = 285;
  static constexpr std::string_view kName = "GIMBAL_DEVICE_ATTITUDE_STATUS";
  static constexpr uint8_t kCrcExtra = 137;
  static constexpr FieldSpec kFields[] = {
      {"uint32_t", "time_boot_ms", 0, false},    {"float", "q", 4, false},
      {"float", "angular_velocity_x", 0, false}, {"float", "angular_velocity_y", 0, false},
      {"float", "angular_velocity_z", 0, false}, {"uint32_t", "failure_flags", 0, false},
      {"uint16_t", "flags", 0, false},           {"uint8_t", "target_system", 0, false},
      {"uint8_t", "target_component", 0, false}, {"float", "delta_yaw", 0, true},
      {"float", "delta_yaw_velocity", 0, true},  {"uint8_t", "gimbal_device_id", 0, true},
  };
  uint32_t time_boot_ms = 0;
  float q[4] = {};
  float angular_velocity_x = 0;
  float angular_velocity_y = 0;
  float angular_velocity_z = 0;
  uint32_t failure_flags = 0;
  uint16_t flags = 0;
  uint8_t target_system = 0;
  uint8_t target_component = 0;
  float delta_yaw = 0;
  float delta_yaw_velocity = 0;
  uint8_t gimbal_device_id = 0;
  template <class S>
  static auto tie(S& s) {
    return std::tie(s.time_boot_ms, s.q, s.angular_velocity_x, s.angular_velocity_y,
                    s.angular_velocity_z, s.failure_flags, s.flags, s.target_system,
                    s.target_component, s.delta_yaw, s.delta_yaw_velocity, s.gimbal_device_id);
  }
};
static_assert(message_definition_ok<GimbalDeviceAttitudeStatus>());

/// MISSION_CURRENT (42): The mission item being flown.
struct MissionCurrent {
  static constexpr uint32_t kId = 42;
  static constexpr std::string_view kName = "MISSION_CURRENT";
  static constexpr uint8_t kCrcExtra = 28;
  static constexpr FieldSpec kFields[] = {
      {"uint16_t", "seq", 0, false},
      {"uint16_t", "total", 0, true},
      {"uint8_t", "mission_state", 0, true},
      {"uint8_t", "mission_mode", 0, true},
      {"uint32_t", "mission_id", 0, true},
      {"uint32_t", "fence_id", 0, true},
      {"uint32_t", "rally_points_id", 0, true},
  };
  uint16_t seq = 0;
  uint16_t total = 0;
  uint8_t mission_state = 0;
  uint8_t mission_mode = 0;
  uint32_t mission_id = 0;
  uint32_t fence_id = 0;
  uint32_t rally_points_id = 0;
  template <class S>
  static auto tie(S& s) {
    return std::tie(s.seq, s.total, s.mission_state, s.mission_mode, s.mission_id, s.fence_id,
                    s.rally_points_id);
  }
};
static_assert(message_definition_ok<MissionCurrent>());

/// MISSION_COUNT (44): Starts a mission upload: the number of items to follow.
struct MissionCount {
  static constexpr uint32_t kId = 44;
  static constexpr std::string_view kName = "MISSION_COUNT";
  static constexpr uint8_t kCrcExtra = 221;
  static constexpr FieldSpec kFields[] = {
      {"uint16_t", "count", 0, false},           {"uint8_t", "target_system", 0, false},
      {"uint8_t", "target_component", 0, false}, {"uint8_t", "mission_type", 0, true},
      {"uint32_t", "opaque_id", 0, true},
  };
  uint16_t count = 0;
  uint8_t target_system = 0;
  uint8_t target_component = 0;
  uint8_t mission_type = 0;
  uint32_t opaque_id = 0;
  template <class S>
  static auto tie(S& s) {
    return std::tie(s.count, s.target_system, s.target_component, s.mission_type, s.opaque_id);
  }
};
static_assert(message_definition_ok<MissionCount>());

/// MISSION_ACK (47): Ends a mission transfer with its result (MAV_MISSION_RESULT).
struct MissionAck {
  static constexpr uint32_t kId = 47;
  static constexpr std::string_view kName = "MISSION_ACK";
  static constexpr uint8_t kCrcExtra = 153;
  static constexpr FieldSpec kFields[] = {
      {"uint8_t", "target_system", 0, false}, {"uint8_t", "target_component", 0, false},
      {"uint8_t", "type", 0, false},          {"uint8_t", "mission_type", 0, true},
      {"uint32_t", "opaque_id", 0, true},
  };
  uint8_t target_system = 0;
  uint8_t target_component = 0;
  uint8_t type = 0;
  uint8_t mission_type = 0;
  uint32_t opaque_id = 0;
  template <class S>
  static auto tie(S& s) {
    return std::tie(s.target_system, s.target_component, s.type, s.mission_type, s.opaque_id);
  }
};
static_assert(message_definition_ok<MissionAck>());

/// MISSION_REQUEST (40): the older request for a mission item, which ArduPilot still sends
/// during an upload (MissionItemProtocol) and answers with MISSION_ITEM_INT all the same.
/// Deprecated in common.xml in favour of MISSION_REQUEST_INT; same fields.
struct MissionRequest {
  static constexpr uint32_t kId = 40;
  static constexpr std::string_view kName = "MISSION_REQUEST";
  static constexpr uint8_t kCrcExtra = 230;
  static constexpr FieldSpec kFields[] = {
      {"uint16_t", "seq", 0, false},
      {"uint8_t", "target_system", 0, false},
      {"uint8_t", "target_component", 0, false},
      {"uint8_t", "mission_type", 0, true},
  };
  uint16_t seq = 0;
  uint8_t target_system = 0;
  uint8_t target_component = 0;
  uint8_t mission_type = 0;
  template <class S>
  static auto tie(S& s) {
    return std::tie(s.seq, s.target_system, s.target_component, s.mission_type);
  }
};
static_assert(message_definition_ok<MissionRequest>());

/// MISSION_REQUEST_INT (51): Asks for mission item seq (answered with MISSION_ITEM_INT).
struct MissionRequestInt {
  static constexpr uint32_t kId = 51;
  static constexpr std::string_view kName = "MISSION_REQUEST_INT";
  static constexpr uint8_t kCrcExtra = 196;
  static constexpr FieldSpec kFields[] = {
      {"uint16_t", "seq", 0, false},
      {"uint8_t", "target_system", 0, false},
      {"uint8_t", "target_component", 0, false},
      {"uint8_t", "mission_type", 0, true},
  };
  uint16_t seq = 0;
  uint8_t target_system = 0;
  uint8_t target_component = 0;
  uint8_t mission_type = 0;
  template <class S>
  static auto tie(S& s) {
    return std::tie(s.seq, s.target_system, s.target_component, s.mission_type);
  }
};
static_assert(message_definition_ok<MissionRequestInt>());

/// MISSION_ITEM_INT (73): A mission item; x and y are degE7 in global frames.
struct MissionItemInt {
  static constexpr uint32_t kId = 73;
  static constexpr std::string_view kName = "MISSION_ITEM_INT";
  static constexpr uint8_t kCrcExtra = 38;
  static constexpr FieldSpec kFields[] = {
      {"float", "param1", 0, false},
      {"float", "param2", 0, false},
      {"float", "param3", 0, false},
      {"float", "param4", 0, false},
      {"int32_t", "x", 0, false},
      {"int32_t", "y", 0, false},
      {"float", "z", 0, false},
      {"uint16_t", "seq", 0, false},
      {"uint16_t", "command", 0, false},
      {"uint8_t", "target_system", 0, false},
      {"uint8_t", "target_component", 0, false},
      {"uint8_t", "frame", 0, false},
      {"uint8_t", "current", 0, false},
      {"uint8_t", "autocontinue", 0, false},
      {"uint8_t", "mission_type", 0, true},
  };
  float param1 = 0;
  float param2 = 0;
  float param3 = 0;
  float param4 = 0;
  int32_t x = 0;
  int32_t y = 0;
  float z = 0;
  uint16_t seq = 0;
  uint16_t command = 0;
  uint8_t target_system = 0;
  uint8_t target_component = 0;
  uint8_t frame = 0;
  uint8_t current = 0;
  uint8_t autocontinue = 0;
  uint8_t mission_type = 0;
  template <class S>
  static auto tie(S& s) {
    return std::tie(s.param1, s.param2, s.param3, s.param4, s.x, s.y, s.z, s.seq, s.command,
                    s.target_system, s.target_component, s.frame, s.current, s.autocontinue,
                    s.mission_type);
  }
};
static_assert(message_definition_ok<MissionItemInt>());

/// STATUSTEXT (253): A human-readable status line (MAV_SEVERITY), up to 50 characters.
struct StatusText {
  static constexpr uint32_t kId = 253;
  static constexpr std::string_view kName = "STATUSTEXT";
  static constexpr uint8_t kCrcExtra = 83;
  static constexpr FieldSpec kFields[] = {
      {"uint8_t", "severity", 0, false},
      {"char", "text", 50, false},
      {"uint16_t", "id", 0, true},
      {"uint8_t", "chunk_seq", 0, true},
  };
  uint8_t severity = 0;
  char text[50] = {};
  uint16_t id = 0;
  uint8_t chunk_seq = 0;
  template <class S>
  static auto tie(S& s) {
    return std::tie(s.severity, s.text, s.id, s.chunk_seq);
  }
};
static_assert(message_definition_ok<StatusText>());

/// Every message above, for the parser's table and the tests.
/// A named value for the ground station (homeward's VT&R status: see control's
/// ground_link.hpp for the names).
struct NamedValueFloat {
  static constexpr uint32_t kId = 251;
  static constexpr std::string_view kName = "NAMED_VALUE_FLOAT";
  static constexpr uint8_t kCrcExtra = 170;
  // Wire order (by type size), as for every message here.
  static constexpr FieldSpec kFields[] = {
      {"uint32_t", "time_boot_ms", 0, false},
      {"float", "value", 0, false},
      {"char", "name", 10, false},
  };
  uint32_t time_boot_ms = 0;
  float value = 0;
  char name[10] = {};
  template <class S>
  static auto tie(S& s) {
    return std::tie(s.time_boot_ms, s.value, s.name);
  }
};

using AllMessages =
    std::tuple<Heartbeat, SysStatus, GpsRawInt, Attitude, LocalPositionNed, VfrHud,
               RequestDataStream, CommandLong, ManualControl, CommandAck, SetAttitudeTarget,
               AttitudeTarget, SetPositionTargetLocalNed, GimbalDeviceSetAttitude,
               GimbalDeviceAttitudeStatus, MissionCurrent, MissionCount, MissionAck, MissionRequest,
               MissionRequestInt, MissionItemInt, StatusText, NamedValueFloat, ParamRequestRead,
               ParamValue, HilActuatorControls, HilSensor, HilGps>;

}  // namespace homeward::drivers::mavlink
