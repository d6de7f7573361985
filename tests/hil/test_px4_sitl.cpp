// PX4's own firmware (../shared/tools/px4-sitl, v1.15.4) boots against the bench's physics,
// passes its pre-arm checks on the bench's sensors (IMU, magnetometer, barometer, GPS), arms and
// takes off on the bench's motor-level quad to MIS_TAKEOFF_ALT, level and in place: the sensor
// model, the rotor layout and the lockstep exchange are what the firmware expects. The test
// plays the ground station on PX4's companion port. Skips without the binary.

#include <gtest/gtest.h>

#include <unistd.h>

#include <cmath>
#include <cstdio>
#include <filesystem>

#include "homeward/drivers/mavlink/frame.hpp"
#include "homeward/drivers/mavlink/messages.hpp"
#include "homeward/drivers/udp/udp_socket.hpp"
#include "homeward/hil/px4_sitl_physics.hpp"

namespace homeward::hil {
namespace {

namespace mav = drivers::mavlink;

constexpr uint16_t kCmdArm = 400;     // MAV_CMD_COMPONENT_ARM_DISARM
constexpr uint16_t kCmdTakeoff = 22;  // MAV_CMD_NAV_TAKEOFF
constexpr double kTakeoffAltM = 2.5;  // MIS_TAKEOFF_ALT's default

class GroundStation {
 public:
  explicit GroundStation(int px4_port) : socket_("127.0.0.1:0") {
    socket_.set_peer("127.0.0.1:" + std::to_string(px4_port));
  }
  // The first packet makes this socket PX4's partner on the link.
  void heartbeat() {
    mav::Heartbeat h;
    h.type = 6;       // MAV_TYPE_GCS
    h.autopilot = 8;  // MAV_AUTOPILOT_INVALID
    uint8_t buf[mav::kMaxFrameLength];
    socket_.send(buf, encoder_.encode(h, buf));
  }
  // Parameters 5-7 are a position (latitude, longitude, altitude) for the commands here: NaN
  // is "the current one" (MAVLink's MAV_CMD_NAV_TAKEOFF; a 0 would be 0 N 0 E).
  void command(uint16_t command, float p1, float p7 = NAN) {
    mav::CommandLong c;
    c.target_system = sysid_;
    c.target_component = 1;
    c.command = command;
    c.param1 = p1;
    c.param5 = NAN;
    c.param6 = NAN;
    c.param7 = p7;
    uint8_t buf[mav::kMaxFrameLength];
    socket_.send(buf, encoder_.encode(c, buf));
  }
  // Reads what PX4 sent; returns the result of an ACK for `command`, or -1.
  int poll(uint16_t command) {
    int result = -1;
    uint8_t buf[4096];
    for (std::size_t n; (n = socket_.receive(buf, sizeof(buf), 0)) > 0;) {
      for (std::size_t off = 0; off < n;) {
        off += parser_.push(buf + off, n - off);
        mav::Frame f;
        while (parser_.next(f)) {
          if (f.msgid == mav::Heartbeat::kId && f.compid == 1) {
            heard_ = true;
            sysid_ = f.sysid;
          } else if (f.msgid == mav::CommandAck::kId) {
            mav::CommandAck a;
            mav::unpack(f.payload.data(), f.len, a);
            if (a.command == command) {
              result = a.result;
            }
          } else if (f.msgid == mav::StatusText::kId) {
            mav::StatusText t;
            mav::unpack(f.payload.data(), f.len, t);
            std::printf("PX4: %.50s\n", t.text);
          }
        }
      }
    }
    return result;
  }
  bool heard() const { return heard_; }

 private:
  drivers::UdpSocket socket_;
  mav::Encoder encoder_{255, 190};
  mav::Parser parser_;
  uint8_t sysid_ = 1;
  bool heard_ = false;
};

TEST(Px4Sitl, BootsOnTheBenchsSensorsArmsAndTakesOffOnItsMotors) {
  Px4SitlConfig config;
  if (find_px4_sitl(config).empty()) {
    GTEST_SKIP() << "PX4 SITL not found: set HOMEWARD_PX4_SITL to the px4 binary (or place it at "
                    "../shared/tools/px4-sitl/bin/px4)";
  }
  const std::string dir = ::testing::TempDir() + "homeward-px4-boot-" + std::to_string(getpid());
  std::filesystem::remove_all(dir);
  VehicleConfig vc;
  VehicleModel vehicle(vc, WindConfig{}, 1);
  vehicle.reset(Eigen::Vector3d::Zero(), 0.0);
  Px4SitlPhysics px4(config, vc, Site{}, dir);
  GroundStation gcs(px4.companion_port());
  auto run_for = [&](double seconds, uint16_t command) {
    int result = -1;
    for (const uint64_t end = px4.steps() + static_cast<uint64_t>(seconds / px4.kStepS);
         px4.steps() < end && result < 0;) {
      if (px4.steps() % 250 == 0) {
        gcs.heartbeat();
      }
      px4.step(vehicle);
      result = gcs.poll(command);
    }
    return result;
  };
  // PX4's MAVLink threads answer on the wall clock, not in lockstep: on a busy machine the first
  // HEARTBEAT back can come many simulated seconds after PX4's boot.
  for (int second = 0; second < 60 && !gcs.heard(); ++second) {
    run_for(1.0, 0);
  }
  ASSERT_TRUE(px4.in_lockstep()) << "PX4 never answered in lockstep (" << px4.log_path() << ")";
  ASSERT_TRUE(gcs.heard()) << "no HEARTBEAT on the companion port";
  // Arm once the pre-arm checks pass (the EKF aligned on the bench's sensors and GPS).
  // Armed is what PX4's outputs say (HIL_ACTUATOR_CONTROLS' mode), not an ACK that its
  // wall-clock MAVLink thread may deliver late.
  int last_ack = -1;
  for (int tries = 0; tries < 30 && !px4.armed(); ++tries) {
    gcs.command(kCmdArm, 1.0f, 0.0f);
    last_ack = run_for(2.0, kCmdArm);
  }
  ASSERT_TRUE(px4.armed()) << "PX4 refused to arm for 60 s on the bench's sensors (last ACK "
                           << last_ack << "; " << px4.log_path() << ")";
  gcs.command(kCmdTakeoff, 0.0f);  // NaN altitude: MIS_TAKEOFF_ALT
  // Its ACK comes from the wall-clock MAVLink thread too: waited for up to 10 simulated seconds.
  EXPECT_EQ(run_for(10.0, kCmdTakeoff), 0) << "takeoff refused";
  run_for(15.0, 0);
  const VehicleTruth& t = vehicle.truth();
  std::printf("after takeoff: up %.2f m, %.2f m from the pad, tilt %.3f rad, %.1f s simulated\n",
              t.p_enu.z(), t.p_enu.head<2>().norm(), std::hypot(t.roll, t.pitch), px4.sim_time_s());
  EXPECT_TRUE(px4.armed());
  EXPECT_NEAR(t.p_enu.z(), kTakeoffAltM, 0.5) << "the climb to MIS_TAKEOFF_ALT";
  EXPECT_LT(t.p_enu.head<2>().norm(), 1.0) << "a takeoff in place";
  EXPECT_LT(std::hypot(t.roll, t.pitch), 0.1) << "level in the hover";
  if (!::testing::Test::HasFailure()) {
    std::filesystem::remove_all(dir);  // kept otherwise: PX4's log and ULog say why
  }
}

}  // namespace
}  // namespace homeward::hil
