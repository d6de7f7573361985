#pragma once
// The gimbal controller of the return phase: keep the camera looking the way it looked when the
// trunk vertex was learned, so the live view overlaps the map (Warren et al. 2019, IV-D).
//
// With C_leaf_trunk the rotation of T_leaf_trunk (trunk camera to live camera) and
// C_vehicle_sensor(leaf) = C_sensor_vehicle(leaf)^T the live camera in the level vehicle frame,
// the orientation that zeroes the error is
//   C_vehicle_sensor_desired = C_vehicle_sensor(leaf) C_leaf_trunk,
// which is the rotation part of the paper's T~ = T_sv(leaf) T_leaf_trunk T_sv(trunk)^-1 carried
// to the leaf. It becomes joint angles for the body's current tilt, is clamped to the joint
// limits and moves at most max_rate per second from the last command, from the first step on:
// the controller starts from the gimbal's measured joints (reset()), and until it has them it
// commands nothing (the gimbal keeps its own stabilisation). Pure logic.

#include "homeward/common/camera_mount.hpp"
#include "homeward/common/config.hpp"
#include "homeward/common/se3.hpp"

namespace homeward::control {

struct GimbalControllerConfig {
  double roll_limit_rad = 0.6;
  double pitch_min_rad = -0.5;  // camera up
  double pitch_max_rad = 1.57;  // straight down
  double yaw_limit_rad = 3.0;
  double max_rate_rad_s = 1.5;

  void read(const ConfigNode& node);
  void validate(const ConfigNode& node) const;
};

struct GimbalOutput {
  bool valid = false;  // a command to send: the controller has been reset() to measured joints
  GimbalJoints joints;
  double orientation_error_rad = 0.0;  // angle of the camera's error before this command
  bool limited = false;                // the desired orientation was beyond a limit or rate
};

class GimbalController {
 public:
  explicit GimbalController(const GimbalControllerConfig& config) : config_(config) {}

  /// One control step of dt_s seconds; no command (valid false) before reset().
  GimbalOutput step(const Transform& T_leaf_trunk, const Transform& T_sensor_vehicle_leaf,
                    double body_roll, double body_pitch, double dt_s);
  /// Starts rate limiting from the gimbal's measured joints (entering RETURN, HOLD, HOME_HOVER).
  void reset(const GimbalJoints& measured) {
    last_ = measured;
    initialised_ = true;
  }
  /// The joints are not known (no current Status from the gimbal): command nothing until reset.
  void forget() { initialised_ = false; }
  bool initialised() const { return initialised_; }
  /// The last command, or the measured joints it was reset to; only when initialised().
  const GimbalJoints& last_command() const { return last_; }

 private:
  GimbalControllerConfig config_;
  GimbalJoints last_;
  bool initialised_ = false;
};

}  // namespace homeward::control
