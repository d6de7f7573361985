// The simulated autopilot and gimbal against homeward's own protocol logic (AutopilotLink,
// GimbalLink), byte for byte and frame for frame through the real codecs: what
// homeward-control would see of a real PX4/ArduPilot and a real DroneCAN gimbal.

#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <optional>
#include <vector>

#include "homeward/common/clock.hpp"
#include "homeward/drivers/autopilot/autopilot_link.hpp"
#include "homeward/drivers/gimbal/gimbal_link.hpp"
#include "homeward/hil/gimbal_model.hpp"
#include "homeward/hil/mission_plan.hpp"
#include "homeward/hil/sim_autopilot.hpp"
#include "homeward/hil/sim_gimbal.hpp"
#include "homeward/hil/vehicle_model.hpp"

namespace homeward::hil {
namespace {

using drivers::FlightMode;

class AutopilotRig {
 public:
  explicit AutopilotRig(const std::string& profile = "ardupilot", FirmwareParams params = {})
      : config_(make_config(profile)),
        vehicle_(VehicleConfig{}, WindConfig{}, 1),
        sim_(sim_config(profile, params), VehicleConfig{}, 1),
        link_(config_) {
    vehicle_.reset(Eigen::Vector3d(0, 0, 0), 0.0);
    sim_.set_mission({{0, 0, 10}, {30, 0, 10}}, 5.0);
  }

  static drivers::AutopilotConfig make_config(const std::string& profile) {
    drivers::AutopilotConfig c;
    c.profile =
        profile == "px4" ? drivers::AutopilotProfile::kPx4 : drivers::AutopilotProfile::kArduPilot;
    return c;
  }
  static SimAutopilotConfig sim_config(const std::string& profile, const FirmwareParams& params) {
    SimAutopilotConfig c;
    c.profile = profile;
    c.params = params;
    return c;
  }

  // Runs for seconds; the companion streams `setpoint` while `stream` is true.
  void run(double seconds, bool stream = false,
           drivers::AttitudeSetpoint setpoint = drivers::AttitudeSetpoint{}) {
    const int64_t end = t_ + seconds_to_ns(seconds);
    for (; t_ < end; t_ += 2 * kNsPerMs) {
      vehicle_.step(sim_.control(t_, vehicle_.truth(), 0.002), 0.002);
      bytes_.clear();
      sim_.transmit(t_, vehicle_.truth(), bytes_);
      for (std::size_t off = 0; off < bytes_.size();) {
        off += parser_.push(bytes_.data() + off, bytes_.size() - off);
        drivers::mavlink::Frame f;
        while (parser_.next(f)) {
          link_.on_frame(f, t_);
        }
      }
      if (stream && t_ % (20 * kNsPerMs) == 0) {
        setpoint.t_ns = t_;
        link_.set_setpoint(setpoint);
      }
      const std::size_t n = link_.produce(t_, out_.data());
      sim_.receive(out_.data(), n, t_);
      drivers::ModeResult r;
      if (link_.take_mode_result(r)) {
        results_.push_back(r);
      }
    }
  }

  drivers::AutopilotConfig config_;
  VehicleModel vehicle_;
  SimAutopilot sim_;
  drivers::AutopilotLink link_;
  drivers::mavlink::Parser parser_;
  std::vector<uint8_t> bytes_;
  std::array<uint8_t, drivers::AutopilotLink::kOutputCapacity> out_{};
  std::vector<drivers::ModeResult> results_;
  int64_t t_ = 0;
};

TEST(SimAutopilot, TelemetryDecodesAsARealAutopilotWould) {
  AutopilotRig rig;
  rig.run(2.0);
  const auto tel = rig.link_.telemetry(rig.t_);
  EXPECT_TRUE(tel.link_ok);
  EXPECT_TRUE(tel.armed);
  EXPECT_EQ(tel.mode, FlightMode::kLoiter);
  EXPECT_TRUE(tel.gps_ok);
  EXPECT_EQ(tel.gps_satellites, 14);
  EXPECT_NEAR(tel.position_enu_m[2], 0.0, 2.0);
  EXPECT_EQ(rig.parser_.stats().dropped_total(), 0u);
}

// What each firmware streams on a companion's port before anyone asks (ArduPilot: HEARTBEAT
// only, as seen from ArduCopter 4.5.7 SITL on SERIAL1; PX4's onboard instance: its default set).
std::vector<uint32_t> unasked_message_ids(const std::string& profile) {
  SimAutopilotConfig c;
  c.profile = profile;
  SimAutopilot sim(c, VehicleConfig{}, 1);
  VehicleModel vehicle(VehicleConfig{}, WindConfig{}, 1);
  std::vector<uint8_t> bytes;
  for (int64_t t = 0; t < 3 * kNsPerSecond; t += 2 * kNsPerMs) {
    sim.transmit(t, vehicle.truth(), bytes);
  }
  drivers::mavlink::Parser parser;
  parser.push(bytes.data(), bytes.size());
  std::vector<uint32_t> ids;
  for (drivers::mavlink::Frame f; parser.next(f);) {
    if (std::find(ids.begin(), ids.end(), f.msgid) == ids.end()) {
      ids.push_back(f.msgid);
    }
  }
  return ids;
}

TEST(SimAutopilot, ArduPilotStreamsOnlyWhatTheCompanionAskedFor) {
  EXPECT_EQ(unasked_message_ids("ardupilot"),
            std::vector<uint32_t>{drivers::mavlink::Heartbeat::kId});
  EXPECT_GE(unasked_message_ids("px4").size(), 5u);

  AutopilotRig rig;  // AutopilotLink asks for each message at link-up
  rig.run(4.0);
  const auto tel = rig.link_.telemetry(rig.t_);
  EXPECT_EQ(tel.telemetry_missing, 0);
  EXPECT_TRUE(tel.gps_ok);
  EXPECT_GT(tel.attitude_t_ns, rig.t_ - 50 * kNsPerMs);
}

// ArduCopter's AUTO entered on the pad by DO_SET_MODE waits for the pilot's throttle; the
// companion's MISSION_START (what AutopilotLink sends for ArduPilot's AUTO) takes off.
TEST(SimAutopilot, ArduPilotsAutoOnThePadWaitsForMissionStart) {
  AutopilotRig rig;
  drivers::mavlink::Encoder companion(1, 191);
  drivers::mavlink::CommandLong set_mode;
  set_mode.command = drivers::mavlink::kCmdDoSetMode;
  set_mode.target_system = 1;
  set_mode.target_component = 1;
  set_mode.param1 = 1;
  set_mode.param2 = 3;  // AUTO
  uint8_t buf[drivers::mavlink::kMaxFrameLength];
  rig.sim_.receive(buf, companion.encode(set_mode, buf), rig.t_);
  rig.run(5.0);
  EXPECT_EQ(rig.sim_.mode(), FlightMode::kMission);
  EXPECT_TRUE(rig.vehicle_.truth().landed) << "no throttle, no MISSION_START: still on the pad";
  rig.link_.request_mode(drivers::ModeRequest{1, FlightMode::kMission}, rig.t_);
  rig.run(5.0);
  EXPECT_FALSE(rig.vehicle_.truth().landed);
  EXPECT_GT(rig.vehicle_.truth().p_enu.z(), 3.0);
}

// PX4 climbs out at MPC_TKO_SPEED, reached over MPC_TKO_RAMP_T, not at MPC_Z_VEL_MAX_UP
// (v1.15.4 SITL: 12.4 s from "Takeoff detected" to 11.5 m); ArduCopter at WPNAV_SPEED_UP.
// What goes wrong otherwise: every PX4 mission on the simulation starts its learn 7 s early.
TEST(SimAutopilot, Px4TakesOffAtItsTakeoffSpeedAndArduPilotAtWpnavSpeedUp) {
  const auto seconds_to_climb = [](const std::string& profile, double height_m) {
    AutopilotRig rig(profile);
    rig.link_.request_mode(drivers::ModeRequest{1, FlightMode::kMission}, 0);
    double t = 0.0;
    while (rig.vehicle_.truth().p_enu.z() < height_m && t < 30.0) {
      rig.run(0.1);
      t += 0.1;
    }
    return t;
  };
  // 9.5 m of the mission's 10: 1.5 m/s after a 3 s ramp is about 7.8 s; 2.5 m/s about 4 s.
  const double px4_s = seconds_to_climb("px4", 9.5);
  const double ardupilot_s = seconds_to_climb("ardupilot", 9.5);
  EXPECT_GT(px4_s, 7.0);
  EXPECT_LT(px4_s, 11.0);
  EXPECT_LT(ardupilot_s, 6.0);
  FirmwareParams fast;
  fast.tko_speed_mps = 3.0;
  fast.tko_ramp_s = 0.0;
  AutopilotRig rig("px4", fast);
  rig.link_.request_mode(drivers::ModeRequest{1, FlightMode::kMission}, 0);
  rig.run(4.5);
  EXPECT_GT(rig.vehicle_.truth().p_enu.z(), 9.0) << "MPC_TKO_SPEED 3 m/s without a ramp";
}

TEST(SimAutopilot, FliesTheMissionWhenAskedAndRejectsItWithoutGps) {
  AutopilotRig rig;
  rig.link_.request_mode(drivers::ModeRequest{1, FlightMode::kMission}, 0);
  rig.run(20.0);
  ASSERT_EQ(rig.results_.size(), 1u);
  EXPECT_TRUE(rig.results_[0].accepted);
  EXPECT_TRUE(rig.sim_.mission_complete());
  EXPECT_NEAR(rig.vehicle_.truth().p_enu.x(), 30.0, 2.5);
  EXPECT_NEAR(rig.vehicle_.truth().p_enu.z(), 10.0, 2.0);

  AutopilotRig no_gps;
  no_gps.sim_.set_gps_available(false, 0);
  no_gps.link_.request_mode(drivers::ModeRequest{2, FlightMode::kMission}, 0);
  no_gps.run(2.0);
  ASSERT_EQ(no_gps.results_.size(), 1u);
  EXPECT_FALSE(no_gps.results_[0].accepted);
  EXPECT_EQ(no_gps.results_[0].mav_result, 2);  // MAV_RESULT_DENIED
}

// A waypoint mission uploaded over the serial link with the mission protocol is the one the
// autopilot flies; one with an item it cannot fly is refused in the ack and changes nothing.
TEST(SimAutopilot, FliesTheMissionTheCompanionUploaded) {
  AutopilotRig rig;
  const auto mission =
      mission_for_route(Site{}, {Eigen::Vector2d(0, 25), Eigen::Vector2d(-15, 25)}, 8.0, 4.0, true);
  rig.link_.upload_mission(mission, 0);
  std::optional<uint8_t> result;
  for (int i = 0; i < 100 && !result; ++i) {
    rig.run(0.02);
    result = rig.link_.take_mission_result();
  }
  ASSERT_EQ(result, std::optional<uint8_t>(drivers::mission::kResultAccepted));
  rig.link_.request_mode(drivers::ModeRequest{1, FlightMode::kMission}, rig.t_);
  rig.run(30.0);
  EXPECT_TRUE(rig.sim_.mission_complete());
  EXPECT_NEAR(rig.vehicle_.truth().p_enu.x(), -15.0, 2.5) << "the uploaded route, not the old";
  EXPECT_NEAR(rig.vehicle_.truth().p_enu.y(), 25.0, 2.5);
  EXPECT_NEAR(rig.vehicle_.truth().p_enu.z(), 8.0, 2.0);

  AutopilotRig refused;
  auto odd = mission;
  odd.items[odd.count - 1].command = 189;  // MAV_CMD_DO_LAND_START: not something it flies
  refused.link_.upload_mission(odd, 0);
  result.reset();
  for (int i = 0; i < 100 && !result; ++i) {
    refused.run(0.02);
    result = refused.link_.take_mission_result();
  }
  EXPECT_EQ(result, std::optional<uint8_t>(drivers::mission::kResultUnsupported));
  refused.link_.request_mode(drivers::ModeRequest{1, FlightMode::kMission}, refused.t_);
  refused.run(20.0);
  EXPECT_NEAR(refused.vehicle_.truth().p_enu.x(), 30.0, 2.5) << "still the mission it had";
}

TEST(SimAutopilot, GpsLossInAutoIsTheEkfFailsafeOfFsEkfAction) {
  // FS_EKF_ACTION: 1 (the default) lands, 2 holds altitude, once the EKF's variance has grown
  // past FS_EKF_THRESH: 8 s after the GPS goes, as ArduCopter 4.5.7 SITL does it.
  for (const auto& [action, expected] :
       {std::pair{1, FlightMode::kLand}, std::pair{2, FlightMode::kAltitude}}) {
    SCOPED_TRACE(action);
    FirmwareParams params;
    params.fs_ekf_action = action;
    AutopilotRig rig("ardupilot", params);
    rig.link_.request_mode(drivers::ModeRequest{1, FlightMode::kMission}, 0);
    rig.run(8.0);
    rig.sim_.set_gps_available(false, rig.t_);
    rig.run(7.8);
    EXPECT_EQ(rig.sim_.mode(), FlightMode::kMission) << "the EKF dead-reckons for a while";
    rig.run(0.5);
    const auto tel = rig.link_.telemetry(rig.t_);
    EXPECT_FALSE(tel.gps_ok);
    EXPECT_EQ(tel.gps_fix_type, 1);
    EXPECT_EQ(tel.mode, expected);
  }
}

// PX4's EKF dead-reckons for EKF2_NOAID_TOUT (5 s) before its position is invalid, and the
// failsafe acts COM_POS_FS_DELAY (1 s) later: PX4 v1.15.4 SITL on the bench left AUTO.LOITER
// 5.92-5.96 s after its GPS lost the fix (tests/hil/test_px4_sitl.cpp); the simulation acted
// after COM_POS_FS_DELAY alone until that was measured.
TEST(SimAutopilot, Px4sPositionFailsafeWaitsForTheEkfsDeadReckoningToEnd) {
  for (const auto& [navl, expected] :
       {std::pair{0, FlightMode::kAltitude}, std::pair{1, FlightMode::kLand}}) {
    SCOPED_TRACE(navl);
    FirmwareParams params;
    params.posctl_navl = navl;
    AutopilotRig rig("px4", params);
    rig.link_.request_mode(drivers::ModeRequest{1, FlightMode::kMission}, 0);
    rig.run(8.0);
    ASSERT_EQ(rig.sim_.mode(), FlightMode::kMission);
    rig.sim_.set_gps_available(false, rig.t_);
    rig.run(5.8);
    EXPECT_EQ(rig.sim_.mode(), FlightMode::kMission) << "EKF2_NOAID_TOUT + COM_POS_FS_DELAY";
    rig.run(0.4);
    EXPECT_EQ(rig.sim_.mode(), expected) << "COM_POSCTL_NAVL";
  }
}

// GUIDED_NOGPS's climb rate goes through the firmware's position controller, which slews it by
// WPNAV_ACCEL_Z (ModeGuided::angle_control_start; 1 m/s^2 by default): a reversal from +1.5 to
// -1.5 m/s takes three seconds. (The bench's SITL runs with airsim-quadX.parm's 2 m/s^2: there
// it took over a second, where homeward's vertical loop tuned on an instant response
// oscillated.)
TEST(SimAutopilot, ArduPilotSlewsTheClimbRateItIsGivenByWpnavAccelZ) {
  AutopilotRig rig("ardupilot");
  rig.link_.request_mode(drivers::ModeRequest{1, FlightMode::kMission}, 0);
  rig.run(6.0);
  rig.link_.request_mode(drivers::ModeRequest{2, FlightMode::kOffboard}, rig.t_);
  drivers::AttitudeSetpoint up;
  up.climb_rate_mps = 1.5;
  rig.run(4.0, true, up);
  ASSERT_EQ(rig.sim_.mode(), FlightMode::kOffboard);
  EXPECT_NEAR(rig.vehicle_.truth().v_enu.z(), 1.5, 0.15);
  drivers::AttitudeSetpoint down;
  down.climb_rate_mps = -1.5;
  rig.run(0.3, true, down);
  EXPECT_GT(rig.vehicle_.truth().v_enu.z(), 1.0) << "still climbing 0.3 s after the reversal";
  rig.run(1.2, true, down);
  // Half way after 1.5 s (the vehicle lags the shaped target by a few tenths of a second); at
  // 2.5 m/s^2 it would be descending at the full 1.5 m/s by now.
  EXPECT_LT(rig.vehicle_.truth().v_enu.z(), 0.6);
  EXPECT_GT(rig.vehicle_.truth().v_enu.z(), -0.5);
  rig.run(2.0, true, down);
  EXPECT_LT(rig.vehicle_.truth().v_enu.z(), -1.3);
}

// A user who raised WPNAV_SPEED_UP to 500 cm/s: homeward reads it from the (simulated) firmware
// at link-up and maps its climb rate by it, so the vehicle climbs at the 2 m/s asked for, not at
// the 4 m/s that the default's mapping would give.
TEST(SimAutopilot, AnswersParameterRequestsAndTheClimbFollowsWpnavSpeedUp) {
  FirmwareParams params;
  params.wpnav_speed_up_cms = 500.0;
  AutopilotRig rig("ardupilot", params);
  rig.link_.request_mode(drivers::ModeRequest{1, FlightMode::kMission}, 0);
  rig.run(6.0);
  const auto table = rig.link_.telemetry(rig.t_).parameters;
  ASSERT_TRUE(table.complete);
  EXPECT_EQ(drivers::parameter_value(table, "WPNAV_SPEED_UP"), 500.0f);
  EXPECT_EQ(drivers::parameter_value(table, "WPNAV_ACCEL_Z"), 100.0f);
  rig.link_.request_mode(drivers::ModeRequest{2, FlightMode::kOffboard}, rig.t_);
  drivers::AttitudeSetpoint up;
  up.climb_rate_mps = 2.0;
  rig.run(5.0, true, up);
  ASSERT_EQ(rig.sim_.mode(), FlightMode::kOffboard);
  EXPECT_NEAR(rig.vehicle_.truth().v_enu.z(), 2.0, 0.2);
}

TEST(SimAutopilot, ArduPilotGuidTimeoutLevelsAndStaysInGuidedNoGps) {
  AutopilotRig rig("ardupilot");
  rig.link_.request_mode(drivers::ModeRequest{1, FlightMode::kMission}, 0);
  rig.run(6.0);  // airborne
  const double z0 = rig.vehicle_.truth().p_enu.z();
  rig.link_.request_mode(drivers::ModeRequest{2, FlightMode::kOffboard}, rig.t_);
  drivers::AttitudeSetpoint sp;
  sp.pitch_rad = 0.1;
  sp.climb_rate_mps = 0.5;
  rig.run(3.0, true, sp);
  ASSERT_EQ(rig.results_.size(), 2u);
  EXPECT_TRUE(rig.results_[1].accepted);
  EXPECT_EQ(rig.sim_.mode(), FlightMode::kOffboard);
  EXPECT_GT(rig.vehicle_.truth().p_enu.z(), z0 + 0.3);  // it climbs as asked
  EXPECT_NEAR(rig.vehicle_.truth().pitch, 0.1, 0.02);
  // The stream stops: the old target is flown until GUID_TIMEOUT (3 s), then level attitude
  // and zero climb, and GUIDED_NOGPS stays the mode (it never lands by itself).
  rig.run(2.5);
  EXPECT_FALSE(rig.sim_.in_failsafe());
  rig.run(1.0);
  EXPECT_TRUE(rig.sim_.in_failsafe());
  rig.run(10.0);
  EXPECT_EQ(rig.sim_.mode(), FlightMode::kOffboard);
  EXPECT_NEAR(rig.vehicle_.truth().pitch, 0.0, 0.02);
  EXPECT_NEAR(rig.vehicle_.truth().v_enu.z(), 0.0, 0.1);
  EXPECT_GT(rig.vehicle_.truth().p_enu.z(), 5.0) << "still flying";
}

TEST(SimAutopilot, Px4OffboardLossSwitchesToComOblRcActAfterComOfLossT) {
  // COM_OBL_RC_ACT 0 (Position) without a position estimate falls back to Altitude; 4 lands.
  for (const auto& [action, expected] :
       {std::pair{0, FlightMode::kAltitude}, std::pair{4, FlightMode::kLand}}) {
    SCOPED_TRACE(action);
    FirmwareParams params;
    params.obl_rc_action = action;
    AutopilotRig rig("px4", params);
    rig.link_.request_mode(drivers::ModeRequest{1, FlightMode::kMission}, 0);
    rig.run(6.0);
    rig.sim_.set_gps_available(false, rig.t_);
    drivers::AttitudeSetpoint sp;
    rig.run(1.5, true, sp);  // the stream runs before OFFBOARD is asked for, as PX4 requires
    rig.link_.request_mode(drivers::ModeRequest{2, FlightMode::kOffboard}, rig.t_);
    rig.run(2.0, true, sp);
    ASSERT_EQ(rig.sim_.mode(), FlightMode::kOffboard);
    rig.run(0.9);
    EXPECT_EQ(rig.sim_.mode(), FlightMode::kOffboard) << "COM_OF_LOSS_T is 1 s";
    rig.run(0.3);
    EXPECT_EQ(rig.sim_.mode(), expected);
  }
}

TEST(SimAutopilot, ThePilotsModeSwitchNeedsThePositionItsModeNeeds) {
  AutopilotRig rig("ardupilot");
  rig.link_.request_mode(drivers::ModeRequest{1, FlightMode::kMission}, 0);
  rig.run(6.0);
  rig.sim_.set_gps_available(false, rig.t_);
  EXPECT_FALSE(rig.sim_.pilot_mode_switch(FlightMode::kLoiter, rig.t_)) << "LOITER without GPS";
  EXPECT_TRUE(rig.sim_.pilot_mode_switch(FlightMode::kAltitude, rig.t_)) << "ALT_HOLD flies";
  rig.run(1.2);
  EXPECT_EQ(rig.link_.telemetry(rig.t_).mode, FlightMode::kAltitude);
  EXPECT_GE(rig.sim_.mode_commands(), 1u);
}

TEST(SimGimbal, ReportsItsJointsOverDroneCanAndFollowsAngularCommands) {
  GimbalModelConfig config;
  GimbalModel model(config);
  SimGimbal node(model);
  drivers::GimbalConfig gc;
  drivers::GimbalLink link(gc);
  std::vector<can_frame> frames;
  std::array<can_frame, drivers::GimbalLink::kMaxFramesOut> out{};
  int64_t t = 0;
  auto run = [&](double seconds) {
    const int64_t end = t + seconds_to_ns(seconds);
    for (; t < end; t += 2 * kNsPerMs) {
      model.step(ns_to_seconds(t), 0.002, 0.0, 0.0, 0.0);
      frames.clear();
      node.transmit(t, frames);
      for (const auto& f : frames) {
        link.on_frame(f, t);
      }
      const std::size_t n = link.produce(t, out.data());
      for (std::size_t i = 0; i < n; ++i) {
        node.receive(out[i], t);
      }
    }
  };
  run(2.0);
  auto state = link.state(t);
  EXPECT_TRUE(state.online);
  EXPECT_EQ(state.gimbal_node_id, 20);
  EXPECT_NEAR(state.pitch_rad, model.joints().pitch, 1e-3);
  for (int i = 0; i < 100; ++i) {
    link.set_command(drivers::GimbalCommand{t, 0.0, 0.4, -0.6});
    run(0.02);
  }
  state = link.state(t);
  EXPECT_GT(node.commands_received(), 50u);
  EXPECT_NEAR(model.joints().pitch, 0.4, 1e-3);
  EXPECT_NEAR(model.joints().yaw, -0.6, 1e-3);
  EXPECT_NEAR(state.yaw_rad, -0.6, 1e-2);
  // Silent (power loss): the link reports it offline after DroneCAN's 3 s timeout.
  node.set_silent(true);
  run(3.5);
  EXPECT_FALSE(link.state(t).online);
}

}  // namespace
}  // namespace homeward::hil
