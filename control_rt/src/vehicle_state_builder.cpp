#include "homeward/control_rt/vehicle_state_builder.hpp"

#include <Eigen/Geometry>

namespace homeward::control {

ipc::VehicleState make_vehicle_state(const ipc::ControlStatus& status,
                                     const drivers::AutopilotTelemetry& a,
                                     const drivers::GimbalState& gimbal, const CameraMount& mount,
                                     int64_t now_ns) {
  ipc::VehicleState v;
  v.t_ns = now_ns;
  v.autopilot_link_ok = a.link_ok;
  v.armed = a.armed;
  v.autopilot_mode = a.mode;
  v.gps_ok = a.gps_ok;
  v.gps_fix_type = a.gps_fix_type;
  v.gps_satellites = a.gps_satellites;
  // Joints from a current Status of the gimbal itself; before the first one they are zeros.
  v.gimbal_ok = gimbal.online && gimbal.status_fresh;
  v.position_valid = a.gps_ok;
  v.control_state = status.state;
  v.resume_state = status.resume_state;
  v.perception_mode = status.perception_mode;
  const GimbalJoints joints{gimbal.roll_rad, gimbal.pitch_rad, gimbal.yaw_rad};
  v.gimbal_joint_rad[0] = joints.roll;
  v.gimbal_joint_rad[1] = joints.pitch;
  v.gimbal_joint_rad[2] = joints.yaw;
  v.T_sensor_vehicle = ipc::to_msg(T_sensor_vehicle(mount, joints, a.roll_rad, a.pitch_rad));
  const Eigen::Quaterniond q(a.q_enu_flu[0], a.q_enu_flu[1], a.q_enu_flu[2], a.q_enu_flu[3]);
  const Eigen::Vector3d p(a.position_enu_m[0], a.position_enu_m[1], a.position_enu_m[2]);
  v.T_local_body = ipc::to_msg(Transform(q, p));
  // C_local_vehicle = C_local_body C_vehicle_body^T, with the same roll and pitch that
  // T_sensor_vehicle was made with: what is left is the heading, and the tilt is counted once.
  const Eigen::Matrix3d C_local_vehicle =
      q.normalized().toRotationMatrix() * C_vehicle_body(a.roll_rad, a.pitch_rad).transpose();
  v.T_local_vehicle = ipc::to_msg(Transform(C_local_vehicle, p));
  for (int i = 0; i < 3; ++i) {
    v.angular_rate_rad_s[i] = a.rates_flu_rad_s[i];
    v.velocity_local_mps[i] = a.velocity_enu_mps[i];
  }
  v.altitude_m = a.position_enu_m[2];
  return v;
}

}  // namespace homeward::control
