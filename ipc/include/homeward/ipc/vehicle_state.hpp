#pragma once
// Control to perception (and to the logs), 50 Hz: what perception needs to know about the
// vehicle at each frame. Frames: vehicle is FLU (x forward, y left, z up), local is ENU with its
// origin at the arming point; the drivers convert from the autopilot's FRD/NED.

#include <cstdint>

#include "homeward/common/flight_mode.hpp"
#include "homeward/ipc/control_status.hpp"
#include "homeward/ipc/pose_msg.hpp"

namespace homeward::ipc {

// The autopilot's mode, as the driver decoded it (common/flight_mode.hpp: the one enum).
using ::homeward::FlightMode;

struct VehicleState {
  static constexpr uint16_t kVersion = 3;  // v3: the one FlightMode, pilot modes by name

  uint16_t version = kVersion;
  FlightMode autopilot_mode = FlightMode::kUnknown;
  bool armed = false;
  bool autopilot_link_ok = false;
  bool gps_ok = false;       // 3D fix and position valid
  uint8_t gps_fix_type = 0;  // as GPS_RAW_INT.fix_type (0-1 no fix, 3 3D, 6 RTK fixed)
  uint8_t gps_satellites = 0;
  bool gimbal_ok = false;
  bool position_valid = false;                        // position_local_m is trustworthy (GPS-aided)
  ControlState control_state = ControlState::kIdle;   // the mission phase, control's authority
  ControlState resume_state = ControlState::kReturn;  // what a HOLD goes back to
  uint8_t reserved[4] = {};
  int64_t t_ns = 0;
  // Gimbal joints (roll, pitch, yaw), radians, and the camera mount they give. `vehicle` is the
  // level heading frame (camera_mount.hpp): T_sensor_vehicle includes the body's roll and pitch.
  double gimbal_joint_rad[3] = {0.0, 0.0, 0.0};
  PoseMsg T_sensor_vehicle;
  // Attitude of the vehicle in the local level frame, C_local_vehicle as a quaternion.
  PoseMsg T_local_vehicle;  // translation = position_local_m when position_valid
  double angular_rate_rad_s[3] = {0.0, 0.0, 0.0};  // body FLU
  double velocity_local_mps[3] = {0.0, 0.0, 0.0};  // ENU
  double altitude_m = 0.0;                         // above the arming point
};

}  // namespace homeward::ipc
