#pragma once
// Where the camera is on the vehicle: the gimbal's joints, the camera's lever arm, and the
// optical axes. Control uses it to publish T_sensor_vehicle, the bench to render, so both agree.
//
// Frames:
//   body    the vehicle's body, FLU (x forward, y left, z up), tilting with the airframe;
//   vehicle the vehicle's level heading frame: origin at the body's, z up against gravity, x the
//           body's heading. This is the `vehicle` of T_sensor_vehicle in the messages: it is
//           what the path follower and the gimbal controller reason in, since a multirotor tilts
//           its body to accelerate and a tilted frame would turn along-track tilt into apparent
//           height error (DESIGN.md's `vehicle` is the body; see the control README);
//   mount   the gimbal's output frame, equal to body at zero joint angles;
//   sensor  the left camera, optical (x right, y down, z forward).
// Joint angles are ZYX Euler angles of mount in body, FLU convention: positive pitch tilts the
// camera down, positive yaw turns it left.

#include "homeward/common/euler.hpp"
#include "homeward/common/se3.hpp"

namespace homeward {

struct GimbalJoints {
  double roll = 0.0;
  double pitch = 0.0;
  double yaw = 0.0;
};

struct CameraMount {
  /// The camera's optical centre in the mount frame (a lever arm from the joints' centre).
  Eigen::Vector3d p_sensor_in_mount{0.0, 0.0, 0.0};
  /// The gimbal's centre in the body frame.
  Eigen::Vector3d p_mount_in_body{0.15, 0.0, -0.10};
};

/// C_mount_sensor: the optical axes in the mount frame (z forward, x right, y down).
Eigen::Matrix3d C_mount_sensor();

/// T_body_sensor for the given joints.
Transform T_body_sensor(const CameraMount& mount, const GimbalJoints& joints);

/// C_vehicle_body: the body's tilt (roll, pitch) in the level heading frame.
Eigen::Matrix3d C_vehicle_body(double body_roll, double body_pitch);

/// T_sensor_vehicle, the level heading frame as seen from the camera.
Transform T_sensor_vehicle(const CameraMount& mount, const GimbalJoints& joints, double body_roll,
                           double body_pitch);

/// The joints that put the sensor at C_vehicle_sensor (in the level frame) for a body tilted by
/// (body_roll, body_pitch). Joint roll is whatever that rotation needs.
GimbalJoints joints_for(const Eigen::Matrix3d& C_vehicle_sensor, double body_roll,
                        double body_pitch);

}  // namespace homeward
