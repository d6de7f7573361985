#include "homeward/common/euler.hpp"

#include <algorithm>
#include <cmath>

#include <Eigen/Geometry>

namespace homeward {

Eigen::Matrix3d rotation_from_euler(const Euler& e) {
  return (Eigen::AngleAxisd(e.yaw, Eigen::Vector3d::UnitZ()) *
          Eigen::AngleAxisd(e.pitch, Eigen::Vector3d::UnitY()) *
          Eigen::AngleAxisd(e.roll, Eigen::Vector3d::UnitX()))
      .toRotationMatrix();
}

Euler euler_from_rotation(const Eigen::Matrix3d& C) {
  Euler e;
  e.pitch = std::asin(std::clamp(-C(2, 0), -1.0, 1.0));
  e.roll = std::atan2(C(2, 1), C(2, 2));
  e.yaw = std::atan2(C(1, 0), C(0, 0));
  return e;
}

}  // namespace homeward
