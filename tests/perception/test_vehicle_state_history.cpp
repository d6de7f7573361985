// Each image gets the camera mount of its own exposure: with the gimbal slewing at its 1.5 rad/s
// limit, the newest state is 1.5 rad/s x its age off, and the interpolated one is exact for a
// constant rate.

#include <gtest/gtest.h>

#include <cmath>

#include "homeward/ipc/pose_msg.hpp"
#include "homeward/perception/vehicle_state_history.hpp"

namespace homeward::perception {
namespace {

constexpr double kRate = 1.5;  // rad/s, the gimbal's slew limit

Transform mount_at(int64_t t_ns) {
  const double yaw = kRate * static_cast<double>(t_ns) * 1e-9;
  const Eigen::Matrix3d C = Eigen::AngleAxisd(yaw, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  return Transform(C, Eigen::Vector3d(0.1, 0.0, -0.2));
}

ipc::VehicleState state_at(int64_t t_ns, bool position_valid = true) {
  ipc::VehicleState s;
  s.t_ns = t_ns;
  s.T_sensor_vehicle = ipc::to_msg(mount_at(t_ns));
  s.position_valid = position_valid;
  s.T_local_vehicle =
      ipc::to_msg(Transform(Eigen::Matrix3d::Identity(),
                            Eigen::Vector3d(5.0 * static_cast<double>(t_ns) * 1e-9, 0.0, 10.0)));
  return s;
}

double angle_between(const Transform& a, const Transform& b) {
  return (a.inverse() * b).rotation_angle();
}

TEST(VehicleStateHistory, AnImageBetweenTwoStatesGetsTheMountOfItsExposure) {
  VehicleStateHistory h;
  for (int64_t t = 0; t <= 400'000'000; t += 20'000'000) {  // 50 Hz
    h.push(state_at(t));
  }
  const int64_t image_t = 383'000'000;  // 17 ms before the newest state
  const StateAtImage at = h.at(image_t);
  ASSERT_TRUE(at.valid);
  EXPECT_EQ(at.gap_ns, 0);
  EXPECT_LT(angle_between(at.T_sensor_vehicle, mount_at(image_t)), 1e-9);
  ASSERT_TRUE(at.T_local_vehicle.has_value());
  EXPECT_NEAR(at.T_local_vehicle->r().x(), 5.0 * 0.383, 1e-9);
  // What taking the newest state would have cost: 1.5 rad/s x 17 ms, about 1.5 degrees.
  EXPECT_NEAR(angle_between(mount_at(400'000'000), mount_at(image_t)), kRate * 0.017, 1e-9);
}

TEST(VehicleStateHistory, OutsideTheHistoryTheNearestStateIsUsedAndTheGapSaid) {
  VehicleStateHistory h;
  EXPECT_FALSE(h.at(0).valid);
  for (int64_t t = 0; t < 100 * 20'000'000; t += 20'000'000) {
    h.push(state_at(t));
  }
  EXPECT_EQ(h.size(), VehicleStateHistory::kCapacity);
  const int64_t newest = 99 * 20'000'000LL;
  const int64_t oldest = newest - (VehicleStateHistory::kCapacity - 1) * 20'000'000LL;
  const StateAtImage late = h.at(newest + 30'000'000);
  EXPECT_EQ(late.gap_ns, 30'000'000);
  EXPECT_LT(angle_between(late.T_sensor_vehicle, mount_at(newest)), 1e-9);
  const StateAtImage early = h.at(oldest - 5'000'000);
  EXPECT_EQ(early.gap_ns, 5'000'000);
  EXPECT_LT(angle_between(early.T_sensor_vehicle, mount_at(oldest)), 1e-9);
}

TEST(VehicleStateHistory, NavigationIsOnlyGivenWhereBothStatesHaveIt) {
  VehicleStateHistory h;
  h.push(state_at(0, true));
  h.push(state_at(20'000'000, false));
  EXPECT_FALSE(h.at(10'000'000).T_local_vehicle.has_value());
  EXPECT_TRUE(h.at(0).T_local_vehicle.has_value());
}

TEST(VehicleStateHistory, ATimeThatGoesBackRestartsTheHistory) {
  VehicleStateHistory h;
  for (int64_t t = 0; t <= 200'000'000; t += 20'000'000) {
    h.push(state_at(t));
  }
  h.push(state_at(40'000'000));  // a replay started again
  EXPECT_EQ(h.size(), 1u);
  EXPECT_EQ(h.at(100'000'000).gap_ns, 60'000'000);
}

}  // namespace
}  // namespace homeward::perception
