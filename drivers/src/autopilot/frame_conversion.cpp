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

Eigen::Matrix3d attitude_ned_frd_to_enu_flu(const Euler& ned_frd) {
  return C_enu_ned() * rotation_from_euler(ned_frd) * C_frd_flu();
}

Euler attitude_enu_flu_to_ned_frd(const Eigen::Matrix3d& C_enu_flu) {
  return euler_from_rotation(C_enu_ned().transpose() * C_enu_flu * C_frd_flu().transpose());
}

}  // namespace homeward::drivers
