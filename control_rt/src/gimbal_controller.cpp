#include "homeward/control_rt/gimbal_controller.hpp"

#include <algorithm>
#include <cmath>

#include "homeward/common/so3.hpp"

namespace homeward::control {

void GimbalControllerConfig::read(const ConfigNode& n) {
  n.read("roll_limit_rad", roll_limit_rad);
  n.read("pitch_min_rad", pitch_min_rad);
  n.read("pitch_max_rad", pitch_max_rad);
  n.read("yaw_limit_rad", yaw_limit_rad);
  n.read("max_rate_rad_s", max_rate_rad_s);
}

void GimbalControllerConfig::validate(const ConfigNode& n) const {
  n.require(roll_limit_rad >= 0.0, "roll_limit_rad", "must be >= 0");
  n.require(pitch_min_rad < pitch_max_rad, "pitch_min_rad", "must be below pitch_max_rad");
  n.require(yaw_limit_rad > 0.0 && yaw_limit_rad <= M_PI, "yaw_limit_rad", "must be in (0, pi]");
  n.require(max_rate_rad_s > 0.0, "max_rate_rad_s", "must be > 0");
}

namespace {
double step_towards(double from, double to, double max_step, bool& limited) {
  const double d = to - from;
  if (std::abs(d) > max_step) {
    limited = true;
    return from + std::copysign(max_step, d);
  }
  return to;
}
}  // namespace

GimbalOutput GimbalController::step(const Transform& T_leaf_trunk,
                                    const Transform& T_sensor_vehicle_leaf, double body_roll,
                                    double body_pitch, double dt_s) {
  GimbalOutput out;
  const Eigen::Matrix3d C_vehicle_sensor = T_sensor_vehicle_leaf.C().transpose();
  const Eigen::Matrix3d C_desired = C_vehicle_sensor * T_leaf_trunk.C();
  out.orientation_error_rad = so3::log(T_leaf_trunk.C()).norm();
  GimbalJoints want = joints_for(C_desired, body_roll, body_pitch);
  const double r0 = want.roll, p0 = want.pitch, y0 = want.yaw;
  want.roll = std::clamp(want.roll, -config_.roll_limit_rad, config_.roll_limit_rad);
  want.pitch = std::clamp(want.pitch, config_.pitch_min_rad, config_.pitch_max_rad);
  want.yaw = std::clamp(want.yaw, -config_.yaw_limit_rad, config_.yaw_limit_rad);
  out.limited = want.roll != r0 || want.pitch != p0 || want.yaw != y0;
  if (!initialised_) {
    return out;  // from where the gimbal is, or not at all: never a snap to the target
  }
  out.valid = true;
  const double max_step = config_.max_rate_rad_s * std::max(dt_s, 0.0);
  last_.roll = step_towards(last_.roll, want.roll, max_step, out.limited);
  last_.pitch = step_towards(last_.pitch, want.pitch, max_step, out.limited);
  last_.yaw = step_towards(last_.yaw, want.yaw, max_step, out.limited);
  out.joints = last_;
  return out;
}

}  // namespace homeward::control
