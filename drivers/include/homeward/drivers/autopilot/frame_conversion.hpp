#pragma once
// The one place where homeward's frames (vehicle FLU: x forward, y left, z up; local ENU: x
// east, y north, z up) meet MAVLink's (body FRD: x forward, y right, z down; local NED: x north,
// y east, z down). Both pairs are related by fixed proper rotations:
//   C_enu_ned = [0 1 0; 1 0 0; 0 0 -1]      C_flu_frd = diag(1, -1, -1)
// so an attitude converts as C_enu_flu = C_enu_ned C_ned_frd C_frd_flu.

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "homeward/common/euler.hpp"

namespace homeward::drivers {

/// Roll, pitch, yaw of a body in its local level frame (euler.hpp).
using homeward::Euler;
using homeward::euler_from_rotation;
using homeward::rotation_from_euler;

Eigen::Vector3d ned_to_enu(const Eigen::Vector3d& v_ned);
Eigen::Vector3d enu_to_ned(const Eigen::Vector3d& v_enu);
/// Body vectors and rates: FRD <-> FLU (negates y and z).
Eigen::Vector3d frd_to_flu(const Eigen::Vector3d& v_frd);
Eigen::Vector3d flu_to_frd(const Eigen::Vector3d& v_flu);

/// MAVLink ATTITUDE (FRD body in NED) to C_enu_flu, and its inverse.
Eigen::Matrix3d attitude_ned_frd_to_enu_flu(const Euler& ned_frd);
Euler attitude_enu_flu_to_ned_frd(const Eigen::Matrix3d& C_enu_flu);

}  // namespace homeward::drivers
