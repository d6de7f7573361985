#pragma once
// Control to perception (and to the logs), 50 Hz: what perception needs to know about the
// vehicle at each frame, and what control wants it to do. Frames (common/camera_mount.hpp):
// body is the airframe, FLU (x forward, y left, z up); vehicle is the level heading frame (the
// body's heading, z up against gravity); local is ENU with its origin at the arming point. The
// drivers convert from the autopilot's FRD/NED.

#include <cstdint>

#include "homeward/common/flight_mode.hpp"
#include "homeward/ipc/control_status.hpp"
#include "homeward/ipc/perception_mode.hpp"
#include "homeward/ipc/pose_msg.hpp"

namespace homeward::ipc {

// The autopilot's mode, as the driver decoded it (common/flight_mode.hpp: the one enum).
using ::homeward::FlightMode;

struct VehicleState {
  static constexpr uint16_t kVersion =
      4;  // v4: perception_mode; T_local_vehicle level, T_local_body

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
  PerceptionMode perception_mode = PerceptionMode::kIdle;  // what control wants perception to do
  uint8_t reserved[3] = {};
  int64_t t_ns = 0;
  // Gimbal joints (roll, pitch, yaw), radians, and the camera mount they give. `vehicle` is the
  // level heading frame (camera_mount.hpp): T_sensor_vehicle includes the body's roll and pitch.
  double gimbal_joint_rad[3] = {0.0, 0.0, 0.0};
  PoseMsg T_sensor_vehicle;
  // The level heading frame in local: its rotation is the heading alone, so that composed with
  // T_sensor_vehicle the body's tilt counts once. Translation: the position when position_valid.
  PoseMsg T_local_vehicle;
  // The body (tilted) in local: the autopilot's attitude, for the logs and the bench.
  PoseMsg T_local_body;
  double angular_rate_rad_s[3] = {0.0, 0.0, 0.0};  // body FLU
  double velocity_local_mps[3] = {0.0, 0.0, 0.0};  // ENU
  double altitude_m = 0.0;                         // above the arming point
};

}  // namespace homeward::ipc
