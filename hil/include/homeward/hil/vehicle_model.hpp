#pragma once
// Multirotor dynamics for the bench, in the world's ENU frame with the body FLU: the airframe
// follows roll and pitch setpoints with a first-order lag (the autopilot's attitude loop and the
// motors together), yaw follows a rate setpoint, and collective thrust along the body's z pushes
// against gravity and drag relative to the air, which moves with the wind. Pure: the caller
// steps it with a fixed dt.

#include <Eigen/Core>
#include <array>
#include <random>

#include "homeward/common/config.hpp"

namespace homeward::hil {

struct VehicleConfig {
  double mass_kg = 10.0;
  double attitude_tau_s = 0.12;  // roll and pitch response
  double yaw_rate_tau_s = 0.15;
  double max_tilt_rad = 0.6;
  double max_yaw_rate_rad_s = 1.5;
  double max_thrust_to_weight = 2.0;
  double drag_linear_per_s = 0.10;  // a = -(k1 + k2 |v_air|) v_air
  double drag_quadratic_per_m = 0.010;

  void read(const ConfigNode& node);
  void validate(const ConfigNode& node) const;
};

struct WindConfig {
  std::array<double, 3> mean_mps{0.0, 0.0, 0.0};  // ENU
  double gust_mps = 0.0;                          // gusts reach this speed above the mean
  double gust_tau_s = 4.0;                        // how long a gust lasts

  void read(const ConfigNode& node);
  void validate(const ConfigNode& node) const;
};

/// What the autopilot's inner loops ask of the airframe.
struct ActuatorCommand {
  double roll_rad = 0.0;
  double pitch_rad = 0.0;  // positive: nose down (FLU)
  double yaw_rate_rad_s = 0.0;
  double thrust_n = 0.0;
};

struct VehicleTruth {
  Eigen::Vector3d p_enu{0.0, 0.0, 0.0};
  Eigen::Vector3d v_enu{0.0, 0.0, 0.0};
  Eigen::Vector3d a_enu{0.0, 0.0, 0.0};
  double roll = 0.0;
  double pitch = 0.0;
  double yaw = 0.0;
  Eigen::Vector3d rates_flu{0.0, 0.0, 0.0};
  bool landed = true;
  double touchdown_speed_mps = 0.0;  // at the last touchdown
  Eigen::Vector3d wind_enu{0.0, 0.0, 0.0};
};

class VehicleModel {
 public:
  static constexpr double kGravity = 9.80665;

  VehicleModel(const VehicleConfig& config, const WindConfig& wind, uint32_t seed);
  void step(const ActuatorCommand& command, double dt_s);
  const VehicleTruth& truth() const { return truth_; }
  const VehicleConfig& config() const { return config_; }
  /// Places the vehicle (for tests and scenario starts).
  void reset(const Eigen::Vector3d& p_enu, double yaw);
  /// An extra wind (fault injection: a squall).
  void set_extra_wind(const Eigen::Vector3d& w) { extra_wind_ = w; }

 private:
  VehicleConfig config_;
  WindConfig wind_;
  std::mt19937 rng_;
  Eigen::Vector3d gust_{0.0, 0.0, 0.0};
  Eigen::Vector3d extra_wind_{0.0, 0.0, 0.0};
  VehicleTruth truth_;
};

}  // namespace homeward::hil
