#pragma once
// Multirotor dynamics for the bench, in the world's ENU frame with the body FLU. Two ways to
// turn it: step() follows roll and pitch setpoints with a first-order lag (the simulated
// autopilot's attitude loop and the motors together) and yaw a rate setpoint; step_rigid()
// integrates a rigid body under the motors' torques (a real autopilot's attitude loop closes
// on it, quad_frame.hpp). Either way collective thrust along the body's z pushes against
// gravity and drag relative to the air, which moves with the wind. Pure: the caller steps it
// with a fixed dt.

#include <Eigen/Core>
#include <array>
#include <random>

#include "homeward/common/config.hpp"
#include "homeward/hil/quad_frame.hpp"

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
  /// A rigid body under the wrench of its motors: Euler's equations in the body frame,
  /// I w' = tau - w x I w - damping w, and the attitude integrated on SO(3).
  void step_rigid(const QuadWrench& wrench, const Eigen::Vector3d& inertia, double damping,
                  double dt_s);
  /// The specific force an accelerometer on the body measures, FLU (at rest: +g up).
  Eigen::Vector3d specific_force_flu() const;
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
  Eigen::Matrix3d C_enu_flu_ = Eigen::Matrix3d::Identity();  // step_rigid's attitude

  void update_wind(double dt_s);
  void translate(double thrust_n, const Eigen::Matrix3d& C_enu_flu, double dt_s);
};

}  // namespace homeward::hil
