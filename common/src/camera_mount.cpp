#include "homeward/common/camera_mount.hpp"

#include <algorithm>
#include <cmath>

#include <Eigen/Geometry>

namespace homeward {

Eigen::Matrix3d C_mount_sensor() {
  // Columns: the sensor's x (right = -y_mount), y (down = -z_mount), z (forward = x_mount).
  Eigen::Matrix3d C;
  C << 0, 0, 1, -1, 0, 0, 0, -1, 0;
  return C;
}

Transform T_body_sensor(const CameraMount& mount, const GimbalJoints& j) {
  const Eigen::Matrix3d C_body_mount = rotation_from_euler(j.roll, j.pitch, j.yaw);
  const Transform T_body_mount(C_body_mount, mount.p_mount_in_body);
  const Transform T_mount_sensor(C_mount_sensor(), mount.p_sensor_in_mount);
  return T_body_mount * T_mount_sensor;
}

Eigen::Matrix3d C_vehicle_body(double body_roll, double body_pitch) {
  return rotation_from_euler(body_roll, body_pitch, 0.0);
}

Transform T_sensor_vehicle(const CameraMount& mount, const GimbalJoints& joints, double body_roll,
                           double body_pitch) {
  const Transform T_vehicle_body(C_vehicle_body(body_roll, body_pitch), Eigen::Vector3d::Zero());
  return (T_vehicle_body * T_body_sensor(mount, joints)).inverse();
}

GimbalJoints joints_for(const Eigen::Matrix3d& C_vehicle_sensor, double body_roll,
                        double body_pitch) {
  const Eigen::Matrix3d C_body_mount = C_vehicle_body(body_roll, body_pitch).transpose() *
                                       C_vehicle_sensor * C_mount_sensor().transpose();
  GimbalJoints j;
  const Euler e = euler_from_rotation(C_body_mount);
  j.roll = e.roll;
  j.pitch = e.pitch;
  j.yaw = e.yaw;
  return j;
}

}  // namespace homeward
