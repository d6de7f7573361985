#include "homeward/drivers/autopilot/frame_conversion.hpp"

#include <algorithm>
#include <cmath>

namespace homeward::drivers {
namespace {

const Eigen::Matrix3d& C_enu_ned() {
  static const Eigen::Matrix3d m = (Eigen::Matrix3d() << 0, 1, 0, 1, 0, 0, 0, 0, -1).finished();
  return m;
}

const Eigen::Matrix3d& C_frd_flu() {
  static const Eigen::Matrix3d m = Eigen::Vector3d(1, -1, -1).asDiagonal();
  return m;
}

}  // namespace

Eigen::Vector3d ned_to_enu(const Eigen::Vector3d& v) { return C_enu_ned() * v; }
Eigen::Vector3d enu_to_ned(const Eigen::Vector3d& v) { return C_enu_ned().transpose() * v; }
Eigen::Vector3d frd_to_flu(const Eigen::Vector3d& v) { return C_frd_flu().transpose() * v; }
Eigen::Vector3d flu_to_frd(const Eigen::Vector3d& v) { return C_frd_flu() * v; }

Eigen::Matrix3d euler_to_rotation(const Euler& e) {
  return (Eigen::AngleAxisd(e.yaw, Eigen::Vector3d::UnitZ()) *
          Eigen::AngleAxisd(e.pitch, Eigen::Vector3d::UnitY()) *
          Eigen::AngleAxisd(e.roll, Eigen::Vector3d::UnitX()))
      .toRotationMatrix();
}

Euler rotation_to_euler(const Eigen::Matrix3d& C) {
  // ZYX: pitch = -asin(C20), clamped so that rounding at +-90 degrees cannot make it NaN.
  Euler e;
  const double s = std::clamp(-C(2, 0), -1.0, 1.0);
  e.pitch = std::asin(s);
  e.roll = std::atan2(C(2, 1), C(2, 2));
  e.yaw = std::atan2(C(1, 0), C(0, 0));
  return e;
}

Eigen::Matrix3d attitude_ned_frd_to_enu_flu(const Euler& ned_frd) {
  return C_enu_ned() * euler_to_rotation(ned_frd) * C_frd_flu();
}

Euler attitude_enu_flu_to_ned_frd(const Eigen::Matrix3d& C_enu_flu) {
  return rotation_to_euler(C_enu_ned().transpose() * C_enu_flu * C_frd_flu().transpose());
}

}  // namespace homeward::drivers
