#include "homeward/hil/quad_frame.hpp"

#include <algorithm>
#include <cmath>

namespace homeward::hil {

namespace {

constexpr double kGravity = 9.80665;

}  // namespace

// ArduPilot QUAD_X: angles 45, -135, -45, 135 degrees from the nose, clockwise positive (to the
// right), so y_left = -sin(angle); a CCW propeller turns the body CW, negative about FLU z.
RotorLayout ardupilot_quad_x(const QuadFrameConfig& c) {
  const double a = c.arm_m;
  const double k = c.yaw_torque_per_thrust_m;
  return {{
      {Eigen::Vector2d(a * M_SQRT1_2, a * -M_SQRT1_2), -1.0 * k},  // 1 front-right, CCW
      {Eigen::Vector2d(a * -M_SQRT1_2, a * M_SQRT1_2), -1.0 * k},  // 2 back-left, CCW
      {Eigen::Vector2d(a * M_SQRT1_2, a * M_SQRT1_2), 1.0 * k},    // 3 front-left, CW
      {Eigen::Vector2d(a * -M_SQRT1_2, a * -M_SQRT1_2), 1.0 * k},  // 4 back-right, CW
  }};
}

void QuadFrameConfig::read(const ConfigNode& n) {
  n.read("arm_m", arm_m);
  n.read("hover_command", hover_command);
  n.read("motor_tau_s", motor_tau_s);
  n.read("yaw_torque_per_thrust_m", yaw_torque_per_thrust_m);
  n.read("inertia_per_kg", inertia_per_kg);
  n.read("angular_damping", angular_damping);
  n.read("pwm_min_us", pwm_min_us);
  n.read("pwm_max_us", pwm_max_us);
}

void QuadFrameConfig::validate(const ConfigNode& n) const {
  n.require(arm_m > 0.05 && arm_m < 2.0, "arm_m", "must be in (0.05, 2) m");
  n.require(hover_command > 0.1 && hover_command < 0.9, "hover_command", "must be in (0.1, 0.9)");
  n.require(motor_tau_s > 0.0 && motor_tau_s < 0.5, "motor_tau_s", "must be in (0, 0.5) s");
  n.require(yaw_torque_per_thrust_m > 0.0, "yaw_torque_per_thrust_m", "must be > 0");
  n.require(inertia_per_kg[0] > 0.0 && inertia_per_kg[1] > 0.0 && inertia_per_kg[2] > 0.0,
            "inertia_per_kg", "must be > 0 on every axis");
  n.require(angular_damping >= 0.0, "angular_damping", "must be >= 0");
  n.require(pwm_min_us >= 800 && pwm_max_us <= 2200 && pwm_min_us < pwm_max_us, "pwm_min_us",
            "need 800 <= pwm_min_us < pwm_max_us <= 2200");
}

QuadFrame::QuadFrame(const QuadFrameConfig& config, double mass_kg)
    : QuadFrame(config, mass_kg, ardupilot_quad_x(config)) {}

QuadFrame::QuadFrame(const QuadFrameConfig& config, double mass_kg, const RotorLayout& layout)
    : config_(config),
      rotors_(layout),
      max_thrust_n_(mass_kg * kGravity / (4.0 * config.hover_command)),
      inertia_(mass_kg * Eigen::Vector3d(config.inertia_per_kg[0], config.inertia_per_kg[1],
                                         config.inertia_per_kg[2])) {}

std::array<double, 4> QuadFrame::commands_from_pwm(const uint16_t* pwm_us,
                                                   const QuadFrameConfig& config) {
  std::array<double, 4> c{};
  const double span = config.pwm_max_us - config.pwm_min_us;
  for (std::size_t i = 0; i < 4; ++i) {
    c[i] = std::clamp((pwm_us[i] - config.pwm_min_us) / span, 0.0, 1.0);
  }
  return c;
}

QuadWrench QuadFrame::wrench(const std::array<double, 4>& thrusts_n) const {
  QuadWrench w;
  for (std::size_t i = 0; i < 4; ++i) {
    const Rotor& r = rotors_[i];
    const double t = thrusts_n[i];
    w.thrust_n += t;
    // r x F with F = (0, 0, t) at r = (x, y, 0): (y t, -x t, 0).
    w.torque_flu +=
        Eigen::Vector3d(r.p_flu_m.y() * t, -r.p_flu_m.x() * t, r.yaw_torque_per_thrust_m * t);
  }
  return w;
}

QuadWrench QuadFrame::step(const std::array<double, 4>& commands, double dt_s) {
  const double k = 1.0 - std::exp(-dt_s / config_.motor_tau_s);
  for (std::size_t i = 0; i < 4; ++i) {
    thrusts_n_[i] += k * (std::clamp(commands[i], 0.0, 1.0) * max_thrust_n_ - thrusts_n_[i]);
  }
  return wrench(thrusts_n_);
}

}  // namespace homeward::hil
