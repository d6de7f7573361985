#pragma once
// A motor-level quadrotor, for flying the bench's airframe on a real autopilot's motor outputs
// (ArduPilot SITL's JSON interface sends PWM, PX4's HIL_ACTUATOR_CONTROLS motor commands, not
// attitude). Four rotors where the autopilot's mixer expects them (ArduPilot's QUAD_X, or PX4's
// CA_ROTOR* geometry: px4_airframe.hpp), each with a first-order lag from its command to its
// thrust, thrust linear in the command (MOT_THST_EXPO 0 in airsim-quadX.parm) and a reaction
// torque proportional to the thrust. The proportions are those of AirSim's generic quad that
// airsim-quadX.parm's gains were tuned for, scaled with the mass so that the angular
// acceleration per unit of motor command, and so the tuning, stays the same.
// Pure: the caller steps it with a fixed dt.

#include <Eigen/Core>
#include <array>

#include "homeward/common/config.hpp"

namespace homeward::hil {

struct QuadFrameConfig {
  double arm_m = 0.2275;                    // centre to motor (AirSim's generic quad)
  double hover_command = 0.5;               // the motor command that holds the mass up
  double motor_tau_s = 0.025;               // command to thrust
  double yaw_torque_per_thrust_m = 0.0133;  // reaction torque / thrust
  // Inertia per kilogram of mass (kg m^2 / kg): the generic quad's 1 kg body.
  std::array<double, 3> inertia_per_kg{0.0066, 0.0079, 0.0121};
  double angular_damping = 0.02;  // N m s / rad, air's resistance to turning
  int pwm_min_us = 1000;          // MOT_PWM_MIN / MAX (RC3_MIN / MAX in copter.parm)
  int pwm_max_us = 2000;

  void read(const ConfigNode& node);
  void validate(const ConfigNode& node) const;
};

/// One rotor: where it pushes from (body FLU, metres from the centre of gravity) and its
/// reaction torque about FLU z per newton of its thrust (negative for a propeller turning
/// counter-clockwise seen from above, whose drag turns the body clockwise).
struct Rotor {
  Eigen::Vector2d p_flu_m{0.0, 0.0};
  double yaw_torque_per_thrust_m = 0.0;
};
/// The rotors in the order of the autopilot's first four motor outputs.
using RotorLayout = std::array<Rotor, 4>;

/// ArduPilot's QUAD_X (AP_MotorsMatrix: 1 front-right CCW, 2 back-left CCW, 3 front-left CW,
/// 4 back-right CW) on arms of config.arm_m at 45 degrees, config's torque per thrust.
RotorLayout ardupilot_quad_x(const QuadFrameConfig& config);

struct QuadWrench {
  double thrust_n = 0.0;                      // along body z (FLU), up
  Eigen::Vector3d torque_flu{0.0, 0.0, 0.0};  // N m
};

class QuadFrame {
 public:
  /// The rotors at `layout` (ArduPilot's QUAD_X unless given).
  QuadFrame(const QuadFrameConfig& config, double mass_kg);
  QuadFrame(const QuadFrameConfig& config, double mass_kg, const RotorLayout& layout);

  /// The motor commands from the autopilot's PWM outputs (the first four channels).
  static std::array<double, 4> commands_from_pwm(const uint16_t* pwm_us,
                                                 const QuadFrameConfig& config);
  /// Advances the motors' lag toward commands (0..1) and returns the wrench they make.
  QuadWrench step(const std::array<double, 4>& commands, double dt_s);
  /// The wrench of motors at the given thrusts (N), without the lag.
  QuadWrench wrench(const std::array<double, 4>& thrusts_n) const;

  const Eigen::Vector3d& inertia() const { return inertia_; }
  double max_thrust_per_motor_n() const { return max_thrust_n_; }
  const std::array<double, 4>& thrusts_n() const { return thrusts_n_; }
  double angular_damping() const { return config_.angular_damping; }

 private:
  QuadFrameConfig config_;
  RotorLayout rotors_;
  double max_thrust_n_;
  Eigen::Vector3d inertia_;
  std::array<double, 4> thrusts_n_{};
};

}  // namespace homeward::hil
