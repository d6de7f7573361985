#include "homeward/hil/vehicle_model.hpp"

#include <algorithm>
#include <cmath>

#include <Eigen/Geometry>

#include "homeward/common/camera_mount.hpp"

namespace homeward::hil {

void VehicleConfig::read(const ConfigNode& n) {
  n.read("mass_kg", mass_kg);
  n.read("attitude_tau_s", attitude_tau_s);
  n.read("yaw_rate_tau_s", yaw_rate_tau_s);
  n.read("max_tilt_rad", max_tilt_rad);
  n.read("max_yaw_rate_rad_s", max_yaw_rate_rad_s);
  n.read("max_thrust_to_weight", max_thrust_to_weight);
  n.read("drag_linear_per_s", drag_linear_per_s);
  n.read("drag_quadratic_per_m", drag_quadratic_per_m);
}

void VehicleConfig::validate(const ConfigNode& n) const {
  n.require(mass_kg > 0.0, "mass_kg", "must be > 0");
  n.require(attitude_tau_s > 0.0 && yaw_rate_tau_s > 0.0, "attitude_tau_s",
            "time constants must be > 0");
  n.require(max_tilt_rad > 0.05 && max_tilt_rad < 1.2, "max_tilt_rad", "must be in (0.05, 1.2)");
  n.require(max_thrust_to_weight > 1.0, "max_thrust_to_weight", "must be > 1");
  n.require(drag_linear_per_s >= 0.0 && drag_quadratic_per_m >= 0.0, "drag_linear_per_s",
            "drag must be >= 0");
}

void WindConfig::read(const ConfigNode& n) {
  n.read("mean_mps", mean_mps);
  n.read("gust_mps", gust_mps);
  n.read("gust_tau_s", gust_tau_s);
}

void WindConfig::validate(const ConfigNode& n) const {
  const Eigen::Vector3d mean(mean_mps[0], mean_mps[1], mean_mps[2]);
  n.require(mean.allFinite() && mean.norm() <= 20.0, "mean_mps",
            "must be finite and at most 20 m/s (no multirotor of this class flies in more)");
  n.require(gust_mps >= 0.0 && gust_mps <= 8.0, "gust_mps", "must be in [0, 8]");
  n.require(gust_tau_s > 0.0, "gust_tau_s", "must be > 0");
}

VehicleModel::VehicleModel(const VehicleConfig& config, const WindConfig& wind, uint32_t seed)
    : config_(config), wind_(wind), rng_(seed * 1103515245u + 12345u) {}

void VehicleModel::reset(const Eigen::Vector3d& p_enu, double yaw) {
  truth_ = VehicleTruth{};
  truth_.p_enu = p_enu;
  truth_.yaw = yaw;
  truth_.landed = p_enu.z() <= 0.0;
  C_enu_flu_ = rotation_from_euler(0.0, 0.0, yaw);
}

void VehicleModel::update_wind(double dt) {
  auto& s = truth_;
  // Gusts: an Ornstein-Uhlenbeck process per axis (horizontal sigma gust/2.5, so the gust
  // speed is reached about 1% of the time; vertical a quarter of that), clamped to gust_mps.
  std::normal_distribution<double> n01(0.0, 1.0);
  const double a = std::exp(-dt / wind_.gust_tau_s);
  const double b = std::sqrt(1.0 - a * a);
  const double sigma = wind_.gust_mps / 2.5;
  gust_ = a * gust_ + b * sigma * Eigen::Vector3d(n01(rng_), n01(rng_), 0.25 * n01(rng_));
  if (gust_.norm() > wind_.gust_mps) {
    gust_ *= wind_.gust_mps / std::max(gust_.norm(), 1e-9);
  }
  s.wind_enu = Eigen::Vector3d(wind_.mean_mps[0], wind_.mean_mps[1], wind_.mean_mps[2]) + gust_ +
               extra_wind_;
}

void VehicleModel::step(const ActuatorCommand& cmd, double dt) {
  auto& s = truth_;
  update_wind(dt);
  // Attitude: first-order lags, tilt limited.
  const double max_tilt = config_.max_tilt_rad;
  const double roll_sp = std::clamp(cmd.roll_rad, -max_tilt, max_tilt);
  const double pitch_sp = std::clamp(cmd.pitch_rad, -max_tilt, max_tilt);
  const double ka = 1.0 - std::exp(-dt / config_.attitude_tau_s);
  const double kr = 1.0 - std::exp(-dt / config_.yaw_rate_tau_s);
  const double droll = ka * (roll_sp - s.roll);
  const double dpitch = ka * (pitch_sp - s.pitch);
  s.roll += droll;
  s.pitch += dpitch;
  const double yaw_rate_sp =
      std::clamp(cmd.yaw_rate_rad_s, -config_.max_yaw_rate_rad_s, config_.max_yaw_rate_rad_s);
  const double yaw_rate = s.rates_flu.z() + kr * (yaw_rate_sp - s.rates_flu.z());
  s.yaw = std::remainder(s.yaw + yaw_rate * dt, 2.0 * M_PI);
  // Body rates (small-angle: Euler rates are close to body rates in hover and cruise).
  s.rates_flu = Eigen::Vector3d(droll / dt, dpitch / dt, yaw_rate);

  const double thrust =
      std::clamp(cmd.thrust_n, 0.0, config_.max_thrust_to_weight * config_.mass_kg * kGravity);
  translate(thrust, rotation_from_euler(s.roll, s.pitch, s.yaw), dt);
}

void VehicleModel::step_rigid(const QuadWrench& wrench, const Eigen::Vector3d& inertia,
                              double damping, double dt) {
  auto& s = truth_;
  update_wind(dt);
  if (s.landed && wrench.thrust_n < config_.mass_kg * kGravity) {
    // On its feet: the ground holds it level, whatever the motors' differential torque.
    C_enu_flu_ = rotation_from_euler(0.0, 0.0, s.yaw);
    s.roll = s.pitch = 0.0;
    s.rates_flu.setZero();
  } else {
    const Eigen::Vector3d& w = s.rates_flu;
    const Eigen::Vector3d Iw = inertia.cwiseProduct(w);
    const Eigen::Vector3d w_dot =
        (wrench.torque_flu - w.cross(Iw) - damping * w).cwiseQuotient(inertia);
    s.rates_flu += w_dot * dt;
    // C <- C exp([w dt]x), kept on SO(3) through the quaternion.
    const Eigen::Vector3d phi = s.rates_flu * dt;
    const double angle = phi.norm();
    Eigen::Quaterniond q(C_enu_flu_);
    if (angle > 1e-12) {
      q = q * Eigen::Quaterniond(Eigen::AngleAxisd(angle, phi / angle));
    }
    C_enu_flu_ = q.normalized().toRotationMatrix();
    const Euler e = euler_from_rotation(C_enu_flu_);
    s.roll = e.roll;
    s.pitch = e.pitch;
    s.yaw = e.yaw;
  }
  translate(std::max(0.0, wrench.thrust_n), C_enu_flu_, dt);
}

Eigen::Vector3d VehicleModel::specific_force_flu() const {
  const Eigen::Matrix3d C = rotation_from_euler(truth_.roll, truth_.pitch, truth_.yaw);
  return C.transpose() * (truth_.a_enu - Eigen::Vector3d(0.0, 0.0, -kGravity));
}

void VehicleModel::translate(double thrust, const Eigen::Matrix3d& C_enu_flu, double dt) {
  auto& s = truth_;
  // Forces: thrust along body z, gravity, drag against the air.
  const Eigen::Vector3d v_air = s.v_enu - s.wind_enu;
  const Eigen::Vector3d drag =
      -(config_.drag_linear_per_s + config_.drag_quadratic_per_m * v_air.norm()) * v_air;
  Eigen::Vector3d acc = C_enu_flu.col(2) * (thrust / config_.mass_kg) +
                        Eigen::Vector3d(0.0, 0.0, -kGravity) +
                        (s.landed ? Eigen::Vector3d::Zero() : drag);
  if (s.landed) {
    if (acc.z() <= 0.0) {
      s.v_enu.setZero();
      s.a_enu.setZero();
      return;  // resting on the ground
    }
    s.landed = false;
  }
  s.a_enu = acc;
  s.v_enu += acc * dt;
  s.p_enu += s.v_enu * dt;
  if (s.p_enu.z() <= 0.0) {
    s.p_enu.z() = 0.0;
    s.landed = true;
    s.touchdown_speed_mps = s.v_enu.norm();
    s.v_enu.setZero();
  }
}

}  // namespace homeward::hil
