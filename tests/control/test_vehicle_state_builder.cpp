// The frames control publishes for perception: T_local_vehicle is the level heading frame and
// T_sensor_vehicle carries the body's tilt, so their composition is the camera in the local
// frame with the tilt counted once. Perception's session-join edge (resume_edge) composes the
// two; with the tilted body as T_local_vehicle (as before) a 5-10 degree bank in a turn counted
// twice in an edge that claims about 3 degrees.

#include <gtest/gtest.h>

#include <Eigen/Geometry>

#include "homeward/common/camera_mount.hpp"
#include "homeward/common/euler.hpp"
#include "homeward/common/so3.hpp"
#include "homeward/control_rt/vehicle_state_builder.hpp"
#include "homeward/ipc/pose_msg.hpp"

namespace homeward::control {
namespace {

// The autopilot's telemetry for a body at p with the given ZYX attitude, and the gimbal.
ipc::VehicleState state_of(const Euler& body, const Eigen::Vector3d& p, const GimbalJoints& j) {
  drivers::AutopilotTelemetry a;
  const Eigen::Quaterniond q(rotation_from_euler(body));
  a.q_enu_flu[0] = q.w();
  a.q_enu_flu[1] = q.x();
  a.q_enu_flu[2] = q.y();
  a.q_enu_flu[3] = q.z();
  a.roll_rad = body.roll;
  a.pitch_rad = body.pitch;
  a.yaw_rad = body.yaw;
  for (int i = 0; i < 3; ++i) {
    a.position_enu_m[i] = p[i];
  }
  a.gps_ok = true;
  drivers::GimbalState g;
  g.roll_rad = j.roll;
  g.pitch_rad = j.pitch;
  g.yaw_rad = j.yaw;
  return make_vehicle_state(ipc::ControlStatus{}, a, g, CameraMount{}, 0);
}

// The camera in the local frame, as the two published frames compose it.
Transform T_sensor_local(const ipc::VehicleState& s) {
  return ipc::from_msg(s.T_sensor_vehicle) * ipc::from_msg(s.T_local_vehicle).inverse();
}

TEST(VehicleStateBuilder, TheTiltCountsOnceInTheCameraInTheLocalFrame) {
  const CameraMount mount;
  const GimbalJoints joints{0.05, 0.9, -0.2};
  const Eigen::Vector3d p(12.0, -4.0, 15.0);
  for (const Euler body : {Euler{0.0, 0.0, 0.7}, Euler{0.15, -0.1, 0.7}, Euler{-0.1, 0.2, -2.0}}) {
    const ipc::VehicleState s = state_of(body, p, joints);
    // The truth: T_local_sensor = T_local_body T_body_sensor.
    const Transform T_local_body(rotation_from_euler(body), p);
    const Transform expected = (T_local_body * T_body_sensor(mount, joints)).inverse();
    const Transform got = T_sensor_local(s);
    EXPECT_LT(so3::log(got.C() * expected.C().transpose()).norm(), 1e-9)
        << "roll " << body.roll << ", pitch " << body.pitch;
    EXPECT_LT((got.r() - expected.r()).norm(), 1e-9);
    // The level frame: the heading alone, and the body's attitude beside it under its own name.
    const Euler level = euler_from_rotation(ipc::from_msg(s.T_local_vehicle).C());
    EXPECT_NEAR(level.roll, 0.0, 1e-9);
    EXPECT_NEAR(level.pitch, 0.0, 1e-9);
    EXPECT_NEAR(level.yaw, body.yaw, 1e-9);
    EXPECT_LT(
        so3::log(ipc::from_msg(s.T_local_body).C() * rotation_from_euler(body).transpose()).norm(),
        1e-9);
  }
}

// So the edge between two camera poses (resume_edge's navigation prior) is the same whether the
// vehicle was tilted or level at them, for the same camera poses.
TEST(VehicleStateBuilder, ATiltedVehicleGivesTheSameEdgeAsALevelOne) {
  const CameraMount mount;
  const Euler tilted{0.12, -0.08, 0.4};
  const GimbalJoints joints{0.0, 0.8, 0.1};
  const Transform T_local_camera =
      Transform(rotation_from_euler(tilted), Eigen::Vector3d(3, 1, 12)) *
      T_body_sensor(mount, joints);
  // The same camera pose from a level body: joints_for gives the gimbal, the body sits where
  // the camera's lever arm puts it.
  const Euler level{0.0, 0.0, 0.4};
  const Eigen::Matrix3d C_vehicle_sensor =
      rotation_from_euler(level).transpose() * T_local_camera.C();
  const GimbalJoints level_joints = joints_for(C_vehicle_sensor, 0.0, 0.0);
  const Transform T_body_sensor_level = T_body_sensor(mount, level_joints);
  const Eigen::Vector3d p_level =
      T_local_camera.r() - rotation_from_euler(level) * T_body_sensor_level.r();
  const ipc::VehicleState a = state_of(tilted, Eigen::Vector3d(3, 1, 12), joints);
  const ipc::VehicleState b = state_of(level, p_level, level_joints);
  const Transform T_a = T_sensor_local(a), T_b = T_sensor_local(b);
  EXPECT_LT(so3::log(T_a.C() * T_b.C().transpose()).norm(), 1e-6);
  EXPECT_LT((T_a.r() - T_b.r()).norm(), 1e-6);
}

}  // namespace
}  // namespace homeward::control
