#pragma once
// ZYX Euler angles (aerospace roll, pitch, yaw), the one conversion every frame pair uses:
// C = Rz(yaw) Ry(pitch) Rx(roll), so that C maps body vectors into the level frame the angles
// are measured in (FLU body in ENU here, FRD body in NED for MAVLink: frame_conversion.hpp).

#include <Eigen/Core>

namespace homeward {

/// Roll, pitch, yaw (radians).
struct Euler {
  double roll = 0.0;
  double pitch = 0.0;
  double yaw = 0.0;
};

/// C = Rz(yaw) Ry(pitch) Rx(roll).
Eigen::Matrix3d rotation_from_euler(const Euler& e);
inline Eigen::Matrix3d rotation_from_euler(double roll, double pitch, double yaw) {
  return rotation_from_euler(Euler{roll, pitch, yaw});
}
/// The inverse of rotation_from_euler: pitch = -asin(C20) in [-pi/2, pi/2], clamped so that
/// rounding at +-90 degrees cannot make it NaN.
Euler euler_from_rotation(const Eigen::Matrix3d& C);

}  // namespace homeward
