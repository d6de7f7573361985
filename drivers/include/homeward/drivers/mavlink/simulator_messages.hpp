#pragma once
// The MAVLink 2 messages of a flight stack's simulator link (common.xml's HIL messages), as
// PX4's simulator_mavlink speaks them over TCP 4560: the simulator sends HIL_SENSOR and HIL_GPS,
// the flight stack answers each HIL_SENSOR with one HIL_ACTUATOR_CONTROLS (lockstep). Fields
// carry common.xml's names and units, kFields in wire order (by type size, extensions last),
// checked at compile time against kCrcExtra as in messages.hpp.

#include <cstdint>
#include <string_view>
#include <tuple>

#include "homeward/drivers/mavlink/message_codec.hpp"

namespace homeward::drivers::mavlink {

/// HIL_ACTUATOR_CONTROLS (93): the flight stack's outputs, controls in [-1, 1] (motors 0..1);
/// flags bit 0 (HIL_ACTUATOR_CONTROLS_FLAGS_LOCKSTEP): the sender waits for the next sensor
/// step. mode is MAV_MODE_FLAG (bit 7: armed).
struct HilActuatorControls {
  static constexpr uint32_t kId = 93;
  static constexpr std::string_view kName = "HIL_ACTUATOR_CONTROLS";
  static constexpr uint8_t kCrcExtra = 47;
  static constexpr uint64_t kFlagLockstep = 1;
  static constexpr FieldSpec kFields[] = {
      {"uint64_t", "time_usec", 0, false},
      {"uint64_t", "flags", 0, false},
      {"float", "controls", 16, false},
      {"uint8_t", "mode", 0, false},
  };
  uint64_t time_usec = 0;
  uint64_t flags = 0;
  float controls[16] = {};
  uint8_t mode = 0;
  template <class S>
  static auto tie(S& s) {
    return std::tie(s.time_usec, s.flags, s.controls, s.mode);
  }
};
static_assert(message_definition_ok<HilActuatorControls>());

/// HIL_SENSOR (107): the IMU (specific force m/s^2 and rates rad/s, body FRD), magnetometer
/// (gauss), barometer (hPa, its altitude and degC); fields_updated is HIL_SENSOR_UPDATED_FLAGS
/// (bits 0-2 accel, 3-5 gyro, 6-8 mag, 9 abs pressure, 10 diff pressure, 11 pressure alt,
/// 12 temperature).
struct HilSensor {
  static constexpr uint32_t kId = 107;
  static constexpr std::string_view kName = "HIL_SENSOR";
  static constexpr uint8_t kCrcExtra = 108;
  static constexpr uint32_t kImuUpdated = 0x3F;     // accel and gyro, x y z
  static constexpr uint32_t kMagUpdated = 0x1C0;    // mag x y z
  static constexpr uint32_t kBaroUpdated = 0x1A00;  // abs pressure, pressure alt, temperature
  static constexpr FieldSpec kFields[] = {
      {"uint64_t", "time_usec", 0, false},
      {"float", "xacc", 0, false},
      {"float", "yacc", 0, false},
      {"float", "zacc", 0, false},
      {"float", "xgyro", 0, false},
      {"float", "ygyro", 0, false},
      {"float", "zgyro", 0, false},
      {"float", "xmag", 0, false},
      {"float", "ymag", 0, false},
      {"float", "zmag", 0, false},
      {"float", "abs_pressure", 0, false},
      {"float", "diff_pressure", 0, false},
      {"float", "pressure_alt", 0, false},
      {"float", "temperature", 0, false},
      {"uint32_t", "fields_updated", 0, false},
      {"uint8_t", "id", 0, true},
  };
  uint64_t time_usec = 0;
  float xacc = 0, yacc = 0, zacc = 0;
  float xgyro = 0, ygyro = 0, zgyro = 0;
  float xmag = 0, ymag = 0, zmag = 0;
  float abs_pressure = 0;
  float diff_pressure = 0;
  float pressure_alt = 0;
  float temperature = 0;
  uint32_t fields_updated = 0;
  uint8_t id = 0;
  template <class S>
  static auto tie(S& s) {
    return std::tie(s.time_usec, s.xacc, s.yacc, s.zacc, s.xgyro, s.ygyro, s.zgyro, s.xmag, s.ymag,
                    s.zmag, s.abs_pressure, s.diff_pressure, s.pressure_alt, s.temperature,
                    s.fields_updated, s.id);
  }
};
static_assert(message_definition_ok<HilSensor>());

/// HIL_GPS (113): a GPS fix: lat/lon degE7, alt mm (MSL), eph/epv cm (dilution x100 in the
/// spec's words; PX4 reads them as accuracy in cm), vel cm/s, vn/ve/vd cm/s (NED), cog cdeg
/// (65535 unknown), fix_type (0-1 no fix, 3 3D).
struct HilGps {
  static constexpr uint32_t kId = 113;
  static constexpr std::string_view kName = "HIL_GPS";
  static constexpr uint8_t kCrcExtra = 124;
  static constexpr FieldSpec kFields[] = {
      {"uint64_t", "time_usec", 0, false},
      {"int32_t", "lat", 0, false},
      {"int32_t", "lon", 0, false},
      {"int32_t", "alt", 0, false},
      {"uint16_t", "eph", 0, false},
      {"uint16_t", "epv", 0, false},
      {"uint16_t", "vel", 0, false},
      {"int16_t", "vn", 0, false},
      {"int16_t", "ve", 0, false},
      {"int16_t", "vd", 0, false},
      {"uint16_t", "cog", 0, false},
      {"uint8_t", "fix_type", 0, false},
      {"uint8_t", "satellites_visible", 0, false},
      {"uint8_t", "id", 0, true},
      {"uint16_t", "yaw", 0, true},
  };
  uint64_t time_usec = 0;
  int32_t lat = 0;
  int32_t lon = 0;
  int32_t alt = 0;
  uint16_t eph = 0;
  uint16_t epv = 0;
  uint16_t vel = 0;
  int16_t vn = 0;
  int16_t ve = 0;
  int16_t vd = 0;
  uint16_t cog = 65535;
  uint8_t fix_type = 0;
  uint8_t satellites_visible = 0;
  uint8_t id = 0;
  uint16_t yaw = 0;
  template <class S>
  static auto tie(S& s) {
    return std::tie(s.time_usec, s.lat, s.lon, s.alt, s.eph, s.epv, s.vel, s.vn, s.ve, s.vd, s.cog,
                    s.fix_type, s.satellites_visible, s.id, s.yaw);
  }
};
static_assert(message_definition_ok<HilGps>());

using SimulatorMessages = std::tuple<HilActuatorControls, HilSensor, HilGps>;

}  // namespace homeward::drivers::mavlink
