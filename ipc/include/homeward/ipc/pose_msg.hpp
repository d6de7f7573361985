#pragma once
// A transform on the wire: T_a_b as the origin of b in a (x, y, z) and the unit quaternion of
// C_a_b (qx, qy, qz, qw). Plain data so that it can live in shared memory.

#include "homeward/common/se3.hpp"

namespace homeward::ipc {

struct PoseMsg {
  double x = 0.0;
  double y = 0.0;
  double z = 0.0;
  double qx = 0.0;
  double qy = 0.0;
  double qz = 0.0;
  double qw = 1.0;
};

inline PoseMsg to_msg(const Transform& T) {
  const Eigen::Quaterniond q = T.quaternion();
  return PoseMsg{T.r().x(), T.r().y(), T.r().z(), q.x(), q.y(), q.z(), q.w()};
}

inline Transform from_msg(const PoseMsg& m) {
  return Transform(Eigen::Quaterniond(m.qw, m.qx, m.qy, m.qz), Eigen::Vector3d(m.x, m.y, m.z));
}

}  // namespace homeward::ipc
