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
#include <functional>
#include <memory>

#include "homeward/drivers/autopilot/autopilot_link.hpp"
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
            mav::Heartbeat h;
            mav::unpack(f.payload.data(), f.len, h);
            heard_ = true;
            sysid_ = f.sysid;
            mode_ = drivers::decode_custom_mode(drivers::AutopilotProfile::kPx4, h.custom_mode);
            custom_mode_ = h.custom_mode;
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
  drivers::FlightMode mode() const { return mode_; }
  uint32_t custom_mode() const { return custom_mode_; }

 private:
  drivers::UdpSocket socket_;
  mav::Encoder encoder_{255, 190};
  mav::Parser parser_;
  uint8_t sysid_ = 1;
  bool heard_ = false;
  drivers::FlightMode mode_ = drivers::FlightMode::kUnknown;
  uint32_t custom_mode_ = 0;
};

// PX4 booted against the bench, the test as its ground station on the companion port.
class Px4Sitl : public ::testing::Test {
 protected:
  void SetUp() override {
    if (find_px4_sitl(Px4SitlConfig{}).empty()) {
      GTEST_SKIP() << "PX4 SITL not found: set HOMEWARD_PX4_SITL to the px4 binary (or place it "
                      "at ../shared/tools/px4-sitl/bin/px4)";
    }
    dir_ = ::testing::TempDir() + "homeward-px4-" +
           ::testing::UnitTest::GetInstance()->current_test_info()->name() + "-" +
           std::to_string(getpid());
    std::filesystem::remove_all(dir_);
    vehicle_.reset(Eigen::Vector3d::Zero(), 0.0);
    px4_ = std::make_unique<Px4SitlPhysics>(Px4SitlConfig{}, VehicleConfig{}, Site{}, dir_);
    gcs_ = std::make_unique<GroundStation>(px4_->companion_port());
  }
  void TearDown() override {
    px4_.reset();
    if (!HasFailure()) {
      std::filesystem::remove_all(dir_);  // kept otherwise: PX4's log and ULog say why
    }
  }
  // Steps for up to `seconds` of simulated time, until an ACK of `command` (its result) or
  // `until` holds (0), else -1.
  int run_for(double seconds, uint16_t command, const std::function<bool()>& until = nullptr) {
    const uint64_t end = px4_->steps() + static_cast<uint64_t>(seconds / px4_->kStepS);
    while (px4_->steps() < end) {
      if (px4_->steps() % 250 == 0) {
        gcs_->heartbeat();
      }
      px4_->step(vehicle_);
      const int result = gcs_->poll(command);
      if (result >= 0) {
        return result;
      }
      if (until && until()) {
        return 0;
      }
    }
    return -1;
  }
  // Boots, arms once the pre-arm checks pass and takes off to MIS_TAKEOFF_ALT.
  void take_off() {
    // PX4's MAVLink threads answer on the wall clock, not in lockstep: on a busy machine the
    // first HEARTBEAT back can come many simulated seconds after PX4's boot.
    run_for(60.0, 0, [this] { return gcs_->heard(); });
    ASSERT_TRUE(px4_->in_lockstep())
        << "PX4 never answered in lockstep (" << px4_->log_path() << ")";
    ASSERT_TRUE(gcs_->heard()) << "no HEARTBEAT on the companion port";
    // Armed is what PX4's outputs say (HIL_ACTUATOR_CONTROLS' mode), not an ACK that its
    // wall-clock MAVLink thread may deliver late.
    int last_ack = -1;
    for (int tries = 0; tries < 30 && !px4_->armed(); ++tries) {
      gcs_->command(kCmdArm, 1.0f, 0.0f);
      last_ack = run_for(2.0, kCmdArm);
      run_for(1.0, 0, [this] { return px4_->armed(); });  // a refusal comes at once
    }
    ASSERT_TRUE(px4_->armed()) << "PX4 refused to arm for 60 s on the bench's sensors (last ACK "
                               << last_ack << "; " << px4_->log_path() << ")";
    gcs_->command(kCmdTakeoff, 0.0f);  // NaN altitude: MIS_TAKEOFF_ALT
    // Its ACK comes from the wall-clock MAVLink thread too.
    EXPECT_EQ(run_for(10.0, kCmdTakeoff), 0) << "takeoff refused";
    run_for(15.0, 0);
  }

  std::string dir_;
  VehicleModel vehicle_{VehicleConfig{}, WindConfig{}, 1};
  std::unique_ptr<Px4SitlPhysics> px4_;
  std::unique_ptr<GroundStation> gcs_;
};

TEST_F(Px4Sitl, BootsOnTheBenchsSensorsArmsAndTakesOffOnItsMotors) {
  take_off();
  const VehicleTruth& t = vehicle_.truth();
  std::printf("after takeoff: up %.2f m, %.2f m from the pad, tilt %.3f rad, %.1f s simulated\n",
              t.p_enu.z(), t.p_enu.head<2>().norm(), std::hypot(t.roll, t.pitch),
              px4_->sim_time_s());
  EXPECT_TRUE(px4_->armed());
  EXPECT_NEAR(t.p_enu.z(), kTakeoffAltM, 0.5) << "the climb to MIS_TAKEOFF_ALT";
  EXPECT_LT(t.p_enu.head<2>().norm(), 1.0) << "a takeoff in place";
  EXPECT_LT(std::hypot(t.roll, t.pitch), 0.1) << "level in the hover";
}

// How long homeward has, on PX4, between the GPS failing (HIL_GPS fix 0) and the firmware's
// own position-loss failsafe taking the vehicle (COM_POS_FS_DELAY after the EKF gives up its
// position, with COM_POSCTL_NAVL's action and no RC: a descent), measured with the firmware.
TEST_F(Px4Sitl, ItsOwnPositionLossFailsafeTakesTheVehicleSecondsAfterTheGpsFails) {
  take_off();
  ASSERT_FALSE(HasFatalFailure());
  run_for(5.0, 0);
  const drivers::FlightMode hover = gcs_->mode();
  const uint32_t hover_custom = gcs_->custom_mode();
  ASSERT_EQ(hover, drivers::FlightMode::kLoiter) << "AUTO.LOITER after the takeoff";
  const double lost_s = px4_->sim_time_s();
  px4_->set_gps(false);
  run_for(30.0, 0, [&] { return gcs_->custom_mode() != hover_custom; });
  const double acted_s = px4_->sim_time_s() - lost_s;
  std::printf("GPS lost in AUTO.LOITER: PX4 left it %.2f s later for custom mode 0x%08x\n", acted_s,
              gcs_->custom_mode());
  EXPECT_NE(gcs_->custom_mode(), hover_custom) << "PX4 flew on without a position for 30 s";
  EXPECT_GT(acted_s, 1.0) << "not before COM_POS_FS_DELAY (1 s)";
}

}  // namespace
}  // namespace homeward::hil
