// The airframe and the gimbal: hover holds, tilts accelerate the way the FLU convention says,
// wind carries a level vehicle downwind, the gimbal keeps the camera level and respects its
// limits and rates.

#include <gtest/gtest.h>

#include <cmath>

#include "homeward/common/camera_mount.hpp"
#include "homeward/hil/gimbal_model.hpp"
#include "homeward/hil/vehicle_model.hpp"

namespace homeward::hil {
namespace {

constexpr double kDt = 0.002;

VehicleModel airborne(const WindConfig& wind = {}) {
  VehicleModel v(VehicleConfig{}, wind, 1);
  v.reset(Eigen::Vector3d(0, 0, 10), 0.0);
  return v;
}

ActuatorCommand hover(const VehicleModel& v, double roll = 0.0, double pitch = 0.0) {
  const double g = VehicleModel::kGravity;
  return ActuatorCommand{roll, pitch, 0.0,
                         v.config().mass_kg * g / (std::cos(roll) * std::cos(pitch))};
}

TEST(VehicleModel, HoverThrustHoldsAltitude) {
  VehicleModel v = airborne();
  for (int i = 0; i < 2500; ++i) {
    v.step(hover(v), kDt);
  }
  EXPECT_NEAR(v.truth().p_enu.z(), 10.0, 1e-6);
  EXPECT_FALSE(v.truth().landed);
}

TEST(VehicleModel, PositivePitchAcceleratesForwardAndPositiveRollToTheRight) {
  VehicleModel a = airborne();
  VehicleModel b = airborne();
  for (int i = 0; i < 500; ++i) {
    a.step(hover(a, 0.0, 0.2), kDt);
    b.step(hover(b, 0.2, 0.0), kDt);
  }
  EXPECT_GT(a.truth().v_enu.x(), 1.0);  // yaw 0 faces east
  EXPECT_NEAR(a.truth().v_enu.y(), 0.0, 1e-6);
  EXPECT_LT(b.truth().v_enu.y(), -1.0);  // right of east is south
  EXPECT_NEAR(a.truth().p_enu.z(), 10.0, 0.05);
}

TEST(VehicleModel, WindCarriesALevelVehicleDownwindUpToTheWindSpeed) {
  WindConfig wind;
  wind.mean_mps = {3.0, 0.0, 0.0};
  VehicleModel v = airborne(wind);
  for (int i = 0; i < 30000; ++i) {
    v.step(hover(v), kDt);
  }
  EXPECT_NEAR(v.truth().v_enu.x(), 3.0, 0.05);
}

TEST(VehicleModel, GustsStayWithinTheirSpeed) {
  WindConfig wind;
  wind.gust_mps = 8.0;
  VehicleModel v = airborne(wind);
  double peak = 0.0;
  for (int i = 0; i < 50000; ++i) {
    v.step(hover(v), kDt);
    peak = std::max(peak, v.truth().wind_enu.norm());
  }
  EXPECT_LE(peak, 8.0 + 1e-9);
  EXPECT_GT(peak, 3.0);  // it does gust
}

TEST(GimbalModel, StabilisesTheCameraLevelAtItsPitchWhileTheBodyTilts) {
  GimbalModelConfig config;
  GimbalModel g(config);
  for (int i = 0; i < 2000; ++i) {
    g.step(i * kDt, kDt, 0.2, -0.15, 0.0);
  }
  // The camera's attitude in the level frame: roll level, pitched down by the default.
  const Eigen::Matrix3d C_vehicle_sensor =
      C_vehicle_body(0.2, -0.15) *
      rotation_from_euler(g.joints().roll, g.joints().pitch, g.joints().yaw) * C_mount_sensor();
  const Eigen::Matrix3d C_mount_in_level = C_vehicle_sensor * C_mount_sensor().transpose();
  const Euler e = euler_from_rotation(C_mount_in_level);
  EXPECT_NEAR(e.roll, 0.0, 1e-3);
  EXPECT_NEAR(e.pitch, config.stabilised_pitch_rad, 1e-3);
  EXPECT_NEAR(e.yaw, 0.0, 1e-3);
}

TEST(GimbalModel, FollowsCommandsWithinItsRateAndLimits) {
  GimbalModelConfig config;
  GimbalModel g(config);
  g.command(GimbalJoints{0.0, 0.3, 3.1}, 0.0);  // yaw beyond its limit
  g.step(0.1, 0.1, 0.0, 0.0, 0.0);
  EXPECT_NEAR(std::abs(g.joints().yaw), config.max_rate_rad_s * 0.1, 1e-9);
  for (int i = 0; i < 100; ++i) {
    g.command(GimbalJoints{0.0, 0.3, 3.1}, 0.1 + i * 0.05);
    g.step(0.1 + i * 0.05, 0.05, 0.0, 0.0, 0.0);
  }
  EXPECT_NEAR(g.joints().pitch, 0.3, 1e-9);
  EXPECT_LE(std::abs(g.joints().yaw), config.yaw_limit_rad + 1e-9);
}

}  // namespace
}  // namespace homeward::hil
