#include "homeward/hil/gimbal_model.hpp"

#include <algorithm>
#include <cmath>

namespace homeward::hil {

void GimbalModelConfig::read(const ConfigNode& n) {
  n.read("roll_limit_rad", roll_limit_rad);
  n.read("pitch_min_rad", pitch_min_rad);
  n.read("pitch_max_rad", pitch_max_rad);
  n.read("yaw_limit_rad", yaw_limit_rad);
  n.read("max_rate_rad_s", max_rate_rad_s);
  n.read("stabilised_pitch_rad", stabilised_pitch_rad);
  n.read("follow_tau_s", follow_tau_s);
  n.read("command_timeout_s", command_timeout_s);
}

void GimbalModelConfig::validate(const ConfigNode& n) const {
  n.require(roll_limit_rad > 0.0 && yaw_limit_rad > 0.0, "roll_limit_rad", "limits must be > 0");
  n.require(pitch_min_rad < pitch_max_rad, "pitch_max_rad", "must be > pitch_min_rad");
  n.require(stabilised_pitch_rad >= pitch_min_rad && stabilised_pitch_rad <= pitch_max_rad,
            "stabilised_pitch_rad", "must be within the pitch limits");
  n.require(max_rate_rad_s > 0.0 && follow_tau_s > 0.0 && command_timeout_s > 0.0, "max_rate_rad_s",
            "rates and times must be > 0");
}

void GimbalModel::step(double t_s, double dt, double body_roll, double body_pitch,
                       double vehicle_yaw) {
  if (!heading_init_) {
    camera_heading_ = vehicle_yaw;
    heading_init_ = true;
  }
  GimbalJoints target;
  if (commanded(t_s)) {
    target = commanded_;
    camera_heading_ = vehicle_yaw + joints_.yaw;  // resume following from where it points
  } else {
    // Follow mode: the camera's heading lags the vehicle's; roll level, pitch at its default.
    const double k = 1.0 - std::exp(-dt / config_.follow_tau_s);
    camera_heading_ += k * std::remainder(vehicle_yaw - camera_heading_, 2.0 * M_PI);
    const double yaw_offset = std::remainder(camera_heading_ - vehicle_yaw, 2.0 * M_PI);
    const Eigen::Matrix3d C_vehicle_sensor =
        rotation_from_euler(0.0, config_.stabilised_pitch_rad, yaw_offset) * C_mount_sensor();
    target = joints_for(C_vehicle_sensor, body_roll, body_pitch);
  }
  if (jammed_) {
    return;
  }
  const double step = config_.max_rate_rad_s * dt;
  auto move = [step](double from, double to, double lo, double hi) {
    return std::clamp(from + std::clamp(to - from, -step, step), lo, hi);
  };
  joints_.roll = move(joints_.roll, target.roll, -config_.roll_limit_rad, config_.roll_limit_rad);
  joints_.pitch = move(joints_.pitch, target.pitch, config_.pitch_min_rad, config_.pitch_max_rad);
  joints_.yaw = move(joints_.yaw, std::remainder(target.yaw, 2.0 * M_PI), -config_.yaw_limit_rad,
                     config_.yaw_limit_rad);
}

}  // namespace homeward::hil
