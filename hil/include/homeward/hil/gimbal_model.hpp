#pragma once
// A 3-axis gimbal's mechanics and its own stabilisation. Joints are ZYX Euler angles of the
// mount in the body (FLU, camera_mount.hpp), each with limits and a rate limit. With no fresh
// command it stabilises: roll level, the camera pitched at its default angle below the horizon,
// and its heading following the vehicle's through a first-order lag (the "follow" mode of
// commercial gimbals, which smooths yaw). With a command it drives the joints to it.

#include "homeward/common/camera_mount.hpp"
#include "homeward/common/config.hpp"

namespace homeward::hil {

struct GimbalModelConfig {
  double roll_limit_rad = 0.6;
  double pitch_min_rad = -0.5;
  double pitch_max_rad = 1.57;
  double yaw_limit_rad = 3.0;
  double max_rate_rad_s = 2.0;
  double stabilised_pitch_rad = 1.05;  // 60 degrees below the horizon
  double follow_tau_s = 1.0;
  double command_timeout_s = 1.0;  // back to stabilisation when commands stop

  void read(const ConfigNode& node);
  void validate(const ConfigNode& node) const;
};

class GimbalModel {
 public:
  explicit GimbalModel(const GimbalModelConfig& config) : config_(config) {}

  void command(const GimbalJoints& joints, double t_s) {
    commanded_ = joints;
    command_t_s_ = t_s;
    has_command_ = true;
  }
  /// Advances by dt; body attitude in the level frame (roll, pitch) and vehicle heading (yaw).
  void step(double t_s, double dt_s, double body_roll, double body_pitch, double vehicle_yaw);
  const GimbalJoints& joints() const { return joints_; }
  bool commanded(double t_s) const {
    return has_command_ && t_s - command_t_s_ <= config_.command_timeout_s;
  }
  /// Freezes the joints (fault injection: a jammed gimbal).
  void set_jammed(bool jammed) { jammed_ = jammed; }

 private:
  GimbalModelConfig config_;
  GimbalJoints joints_{0.0, 1.05, 0.0};
  GimbalJoints commanded_;
  double command_t_s_ = -1e9;
  bool has_command_ = false;
  bool jammed_ = false;
  double camera_heading_ = 0.0;
  bool heading_init_ = false;
};

}  // namespace homeward::hil
