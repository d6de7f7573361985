// The pieces between ArduPilot SITL and the bench: the JSON interface's packets both ways, and
// the motor-level airframe its PWM flies. What would go wrong for a user: SITL ignores a reply
// it cannot parse, an IMU at rest that does not read -g makes the EKF diverge, a motor mixed
// the wrong way round flips the vehicle on take-off.

#include <gtest/gtest.h>

#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <string>

#include "homeward/hil/ardupilot_sitl.hpp"
#include "homeward/hil/quad_frame.hpp"
#include "homeward/hil/sitl_config.hpp"
#include "homeward/hil/sitl_json.hpp"
#include "homeward/hil/vehicle_model.hpp"

namespace homeward::hil {
namespace {

// What SITL is given is what control is configured to expect: the scenario's value where it set
// one, else the shipped homeward.parm's (FS_EKF_ACTION 2), else the firmware's default.
TEST(SitlParameters, TheScenarioWinsOverTheShippedFile) {
  FirmwareParams p;
  EXPECT_EQ(sitl_parameter(p, "FS_EKF_ACTION", 1, 1), 2.0);
  EXPECT_EQ(sitl_parameter(p, "NO_SUCH_PARAM", 0, 7), 7.0);
  p.ardupilot_given = {"FS_EKF_ACTION"};
  EXPECT_EQ(sitl_parameter(p, "FS_EKF_ACTION", 3, 1), 3.0);
}

TEST(SitlJson, ParsesTheServoPacketAndRejectsOtherDatagrams) {
  SitlServoPacket p;
  p.frame_rate = 1000;
  p.frame_count = 123456;
  for (int i = 0; i < 16; ++i) {
    p.pwm[i] = static_cast<uint16_t>(1000 + 10 * i);
  }
  uint8_t buf[64];
  ASSERT_EQ(write_servo_packet(p, buf), SitlServoPacket::kSize);
  // Little endian on the wire, as SIM_JSON.cpp's packed struct: magic 18458 = 0x481A.
  EXPECT_EQ(buf[0], 0x1A);
  EXPECT_EQ(buf[1], 0x48);
  SitlServoPacket q;
  ASSERT_TRUE(parse_servo_packet(buf, SitlServoPacket::kSize, q));
  EXPECT_EQ(q.frame_rate, 1000);
  EXPECT_EQ(q.frame_count, 123456u);
  EXPECT_EQ(q.pwm[15], 1150);
  EXPECT_FALSE(parse_servo_packet(buf, 39, q)) << "short";
  buf[0] = 0;
  EXPECT_FALSE(parse_servo_packet(buf, SitlServoPacket::kSize, q)) << "wrong magic";
}

TEST(SitlJson, TheReplyIsCompactJsonInNedAndFrd) {
  VehicleTruth t;
  t.p_enu = Eigen::Vector3d(3.0, 4.0, 10.0);  // 3 m east, 4 m north, 10 m up
  t.v_enu = Eigen::Vector3d(1.0, 0.0, -0.5);
  t.yaw = M_PI / 2;  // facing north
  t.rates_flu = Eigen::Vector3d(0.0, 0.0, 0.1);
  const SitlState s = sitl_state_of(t, Eigen::Vector3d(0.0, 0.0, 9.80665), 12.5);
  EXPECT_NEAR(s.p_ned.x(), 4.0, 1e-9);
  EXPECT_NEAR(s.p_ned.y(), 3.0, 1e-9);
  EXPECT_NEAR(s.p_ned.z(), -10.0, 1e-9);
  EXPECT_NEAR(s.v_ned.y(), 1.0, 1e-9);
  EXPECT_NEAR(s.v_ned.z(), 0.5, 1e-9);
  EXPECT_NEAR(s.yaw, 0.0, 1e-9) << "facing north is heading 0";
  EXPECT_NEAR(s.gyro_frd.z(), -0.1, 1e-9) << "counter-clockwise is negative about z down";
  EXPECT_NEAR(s.accel_frd.z(), -9.80665, 1e-9) << "at rest the accelerometer reads -g in FRD";
  const std::string line = format_state(s);
  EXPECT_EQ(line.back(), '\n');
  EXPECT_EQ(line.find(' '), std::string::npos) << "SITL's parser rejects spaces: " << line;
  for (const char* key :
       {"\"timestamp\":12.5", "\"imu\":{\"gyro\":[", "\"accel_body\":[",
        "\"position\":[4.000000,3.000000,-10.000000]", "\"velocity\":[", "\"attitude\":["}) {
    EXPECT_NE(line.find(key), std::string::npos) << key << " in " << line;
  }
}

TEST(QuadFrame, HoverCommandHoldsTheWeightWithoutTorque) {
  const double mass = 10.0;
  QuadFrame f(QuadFrameConfig{}, mass);
  const QuadWrench w =
      f.wrench({f.max_thrust_per_motor_n() * 0.5, f.max_thrust_per_motor_n() * 0.5,
                f.max_thrust_per_motor_n() * 0.5, f.max_thrust_per_motor_n() * 0.5});
  EXPECT_NEAR(w.thrust_n, mass * 9.80665, 1e-9);
  EXPECT_NEAR(w.torque_flu.norm(), 0.0, 1e-12);
  const uint16_t pwm[4] = {1500, 1000, 2000, 2500};
  const auto c = QuadFrame::commands_from_pwm(pwm, QuadFrameConfig{});
  EXPECT_DOUBLE_EQ(c[0], 0.5);
  EXPECT_DOUBLE_EQ(c[1], 0.0);
  EXPECT_DOUBLE_EQ(c[2], 1.0);
  EXPECT_DOUBLE_EQ(c[3], 1.0) << "clamped";
}

TEST(QuadFrame, MotorsTurnTheBodyTheWayArduPilotsQuadXMixerExpects) {
  QuadFrame f(QuadFrameConfig{}, 1.0);
  const double t = 1.0;
  // Motors 2 (back left) and 3 (front left) harder: roll to the right (FLU x positive).
  EXPECT_GT(f.wrench({0, t, t, 0}).torque_flu.x(), 0.0);
  // Motors 1 (front right) and 3 (front left) harder: nose up (FLU pitch negative).
  EXPECT_LT(f.wrench({t, 0, t, 0}).torque_flu.y(), 0.0);
  // Motors 1 and 2 spin counter-clockwise: their drag turns the body clockwise (FLU yaw
  // negative), which is how ArduPilot yaws right.
  EXPECT_LT(f.wrench({t, t, 0, 0}).torque_flu.z(), 0.0);
  EXPECT_NEAR(f.wrench({t, t, 0, 0}).torque_flu.x(), 0.0, 1e-12);
}

TEST(QuadFrame, ThrustFollowsTheCommandWithTheMotorLag) {
  QuadFrameConfig c;
  QuadFrame f(c, 2.0);
  QuadWrench w;
  for (int i = 0; i < static_cast<int>(c.motor_tau_s / 0.001); ++i) {
    w = f.step({1, 1, 1, 1}, 0.001);
  }
  const double full = 4 * f.max_thrust_per_motor_n();
  EXPECT_NEAR(w.thrust_n / full, 1.0 - std::exp(-1.0), 0.02) << "63% after one time constant";
}

TEST(VehicleModel, TheRigidBodyHoversOnItsWeightAndTurnsUnderTorque) {
  VehicleConfig vc;
  VehicleModel v(vc, WindConfig{}, 1);
  v.reset(Eigen::Vector3d(0, 0, 10), 0.0);
  QuadFrame f(QuadFrameConfig{}, vc.mass_kg);
  QuadWrench hover;
  hover.thrust_n = vc.mass_kg * VehicleModel::kGravity;
  for (int i = 0; i < 1000; ++i) {
    v.step_rigid(hover, f.inertia(), 0.0, 0.001);
  }
  EXPECT_NEAR(v.truth().p_enu.z(), 10.0, 1e-6);
  EXPECT_NEAR(v.specific_force_flu().z(), VehicleModel::kGravity, 1e-9);
  QuadWrench yaw = hover;
  yaw.torque_flu = Eigen::Vector3d(0, 0, 0.01);
  for (int i = 0; i < 1000; ++i) {
    v.step_rigid(yaw, f.inertia(), 0.0, 0.001);
  }
  // w = tau / I t after one second; yaw = tau / I t^2 / 2.
  const double alpha = 0.01 / f.inertia().z();
  EXPECT_NEAR(v.truth().rates_flu.z(), alpha, 1e-3 * alpha);
  EXPECT_NEAR(v.truth().yaw, std::remainder(alpha / 2, 2 * M_PI), 0.02);
  EXPECT_NEAR(v.truth().roll, 0.0, 1e-9);
}

TEST(SitlConfig, TheBinaryIsFoundFromTheVariableOrNotAtAll) {
  SitlConfig c;
  c.binary = "/nonexistent/arducopter";
  EXPECT_EQ(find_ardupilot_sitl(c), "") << "a named binary that is not there is not replaced";
  c.binary.clear();
  const char* before = std::getenv("HOMEWARD_ARDUPILOT_SITL");
  const std::string saved = before != nullptr ? before : "";
  setenv("HOMEWARD_ARDUPILOT_SITL", "/bin/sh", 1);  // any executable stands in
  EXPECT_EQ(find_ardupilot_sitl(c), std::filesystem::weakly_canonical("/bin/sh").string());
  setenv("HOMEWARD_ARDUPILOT_SITL", "/nonexistent/arducopter", 1);
  EXPECT_EQ(find_ardupilot_sitl(c), "") << "a variable that names nothing does not fall back";
  if (before != nullptr) {
    setenv("HOMEWARD_ARDUPILOT_SITL", saved.c_str(), 1);
  } else {
    unsetenv("HOMEWARD_ARDUPILOT_SITL");
  }
}

}  // namespace
}  // namespace homeward::hil
