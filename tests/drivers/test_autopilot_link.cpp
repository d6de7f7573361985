// The offboard protocol as pure logic, driven with a fake clock frame by frame.

#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <vector>

#include "homeward/common/clock.hpp"
#include "homeward/drivers/autopilot/autopilot_link.hpp"
#include "homeward/drivers/autopilot/frame_conversion.hpp"
#include "homeward/drivers/mavlink/constants.hpp"
#include "homeward/drivers/mavlink/messages.hpp"

namespace homeward {
namespace {

using namespace drivers;
using namespace drivers::mavlink;

// The autopilot's side of the line in these tests.
struct FakeAutopilot {
  Encoder encoder{1, 1};
  Parser parser;
  std::vector<Frame> received;

  void take(const uint8_t* data, std::size_t n) {
    parser.push(data, n);
    Frame f;
    while (parser.next(f)) {
      received.push_back(f);
    }
  }
  template <class M>
  Frame frame_of(const M& m) {
    uint8_t buf[kMaxFrameLength];
    const std::size_t n = encoder.encode(m, buf);
    Parser p;
    p.push(buf, n);
    Frame f;
    EXPECT_TRUE(p.next(f));
    return f;
  }
  template <class M>
  std::vector<M> all() const {
    std::vector<M> out;
    for (const auto& f : received) {
      M m;
      if (decode(f, m)) {
        out.push_back(m);
      }
    }
    return out;
  }
};

int64_t ms(int64_t v) { return v * kNsPerMs; }

void run(AutopilotLink& link, FakeAutopilot& ap, int64_t from_ns, int64_t to_ns, int64_t step_ns) {
  uint8_t out[AutopilotLink::kOutputCapacity];
  for (int64_t t = from_ns; t < to_ns; t += step_ns) {
    ap.take(out, link.produce(t, out));
  }
}

TEST(AutopilotLink, SendsACompanionHeartbeatAtOneHertz) {
  AutopilotConfig config;
  AutopilotLink link(config);
  FakeAutopilot ap;
  run(link, ap, 0, ms(3500), ms(10));
  const auto hbs = ap.all<Heartbeat>();
  ASSERT_EQ(hbs.size(), 4u);
  EXPECT_EQ(hbs[0].type, kMavTypeOnboardController);
  EXPECT_EQ(ap.received[0].compid, kCompOnboardComputer);
}

TEST(AutopilotLink, StreamsSetpointsWhileFreshAndStopsWhenStale) {
  AutopilotConfig config;
  config.setpoint_rate_hz = 50;
  config.setpoint_max_age_s = 0.2;
  AutopilotLink link(config);
  FakeAutopilot ap;
  AttitudeSetpoint sp;
  sp.t_ns = 0;
  sp.roll_rad = 0.1;
  link.set_setpoint(sp);
  run(link, ap, 0, ms(1000), ms(1));
  // Fresh for 200 ms at 50 Hz: 11 frames (t = 0, 20, ..., 200 ms), then silence so that the
  // autopilot's loss-of-offboard failsafe takes over.
  EXPECT_EQ(ap.all<SetAttitudeTarget>().size(), 11u);
}

TEST(AutopilotLink, ArduPilotThrustIsAClimbRateAroundOneHalf) {
  AutopilotConfig config;
  config.profile = AutopilotProfile::kArduPilot;
  config.climb_rate_max_up_mps = 2.0;
  config.climb_rate_max_down_mps = 1.0;
  AutopilotLink link(config);
  FakeAutopilot ap;
  const double climbs[] = {0.0, 1.0, 2.0, 5.0, -0.5, -3.0};
  const float expected[] = {0.5f, 0.75f, 1.0f, 1.0f, 0.25f, 0.0f};
  for (int i = 0; i < 6; ++i) {
    AttitudeSetpoint sp;
    sp.t_ns = ms(20 * i);
    sp.climb_rate_mps = climbs[i];
    link.set_setpoint(sp);
    run(link, ap, ms(20 * i), ms(20 * i) + 1, 1);
  }
  const auto sps = ap.all<SetAttitudeTarget>();
  ASSERT_EQ(sps.size(), 6u);
  for (int i = 0; i < 6; ++i) {
    EXPECT_FLOAT_EQ(sps[static_cast<std::size_t>(i)].thrust, expected[i]) << climbs[i];
    EXPECT_EQ(sps[static_cast<std::size_t>(i)].type_mask, 0) << "ArduPilot: rates all or none";
  }
}

TEST(AutopilotLink, Px4ClosesTheVerticalSpeedLoop) {
  AutopilotConfig config;
  config.profile = AutopilotProfile::kPx4;
  config.hover_thrust = 0.5;
  config.climb_kp = 0.1;
  config.climb_ki = 0.0;
  config.climb_max_age_s = 0.5;
  AutopilotLink link(config);
  FakeAutopilot ap;
  AttitudeSetpoint sp;
  sp.climb_rate_mps = 1.0;
  auto send_at = [&](int64_t t) {
    sp.t_ns = t;
    link.set_setpoint(sp);
    run(link, ap, t, t + 1, 1);
  };
  // No vertical speed heard yet: hover thrust, no loop on an error it cannot measure.
  send_at(0);
  EXPECT_FALSE(link.climb_loop_fresh());
  // Level and still: thrust = hover + kp * (climb_cmd - 0).
  LocalPositionNed pos;
  link.on_frame(ap.frame_of(pos), ms(10));
  send_at(ms(20));
  EXPECT_TRUE(link.climb_loop_fresh());
  // Climbing at 1 m/s already: back to hover thrust.
  pos.vz = -1.0f;  // NED: up is negative
  link.on_frame(ap.frame_of(pos), ms(30));
  send_at(ms(40));
  // GPS gone, PX4 no longer sends LOCAL_POSITION_NED: VFR_HUD's climb (still) takes over.
  VfrHud hud;
  hud.climb = 0.0f;
  link.on_frame(ap.frame_of(hud), ms(600));
  send_at(ms(620));
  // Neither fresh: hover thrust again, however large the commanded climb.
  send_at(ms(1200));
  EXPECT_FALSE(link.climb_loop_fresh());
  const auto sps = ap.all<SetAttitudeTarget>();
  ASSERT_EQ(sps.size(), 5u);
  EXPECT_NEAR(sps[0].thrust, 0.5f, 1e-6);
  EXPECT_NEAR(sps[1].thrust, 0.6f, 1e-6);
  EXPECT_NEAR(sps[2].thrust, 0.5f, 1e-6);
  EXPECT_NEAR(sps[3].thrust, 0.6f, 1e-6) << "VFR_HUD's climb, not the 0.6 s old -1 m/s";
  EXPECT_NEAR(sps[4].thrust, 0.5f, 1e-6);
  EXPECT_EQ(sps[0].type_mask, kAttBodyRollRateIgnore | kAttBodyPitchRateIgnore);
}

TEST(AutopilotLink, Px4ClimbIntegratorFreezesWhileItsInputIsStale) {
  AutopilotConfig config;
  config.profile = AutopilotProfile::kPx4;
  config.hover_thrust = 0.5;
  config.climb_kp = 0.0;
  config.climb_ki = 0.1;
  AutopilotLink link(config);
  FakeAutopilot ap;
  AttitudeSetpoint sp;
  sp.climb_rate_mps = 1.0;
  LocalPositionNed pos;
  // One second of a 1 m/s error, measured: the integrator holds 1 m/s * 1 s.
  for (int64_t t = 0; t <= ms(1000); t += ms(20)) {
    link.on_frame(ap.frame_of(pos), t);
    sp.t_ns = t;
    link.set_setpoint(sp);
    run(link, ap, t, t + 1, 1);
  }
  // Then ten seconds with no vertical speed at all: the thrust stays where it was.
  for (int64_t t = ms(1020); t <= ms(11000); t += ms(20)) {
    sp.t_ns = t;
    link.set_setpoint(sp);
    run(link, ap, t, t + 1, 1);
  }
  const auto sps = ap.all<SetAttitudeTarget>();
  ASSERT_GT(sps.size(), 500u);
  // The last measurement stays usable for climb_max_age_s (0.5 s): 1.5 s of error in all.
  const float held = sps[100].thrust;  // t = 2 s
  EXPECT_NEAR(held, 0.5f + 0.1f * 1.5f, 0.01f);
  EXPECT_NEAR(sps.back().thrust, held, 1e-6) << "no wind-up on a frozen error";
}

TEST(AutopilotLink, SetpointCarriesAttitudeInNedAndYawRateInFrd) {
  AutopilotConfig config;
  AutopilotLink link(config);
  FakeAutopilot ap;
  // The vehicle heads north: NED yaw 0, ENU yaw +90 degrees.
  Attitude att;
  link.on_frame(ap.frame_of(att), 0);
  AttitudeSetpoint sp;
  sp.roll_rad = 0.1;
  sp.pitch_rad = 0.2;       // FLU: nose down
  sp.yaw_rate_rad_s = 0.3;  // counter-clockwise from above
  link.set_setpoint(sp);
  run(link, ap, 0, 1, 1);
  const auto sps = ap.all<SetAttitudeTarget>();
  ASSERT_EQ(sps.size(), 1u);
  const Eigen::Quaterniond q(sps[0].q[0], sps[0].q[1], sps[0].q[2], sps[0].q[3]);
  const Euler ned = euler_from_rotation(q.toRotationMatrix());
  EXPECT_NEAR(ned.roll, 0.1, 1e-6);
  EXPECT_NEAR(ned.pitch, -0.2, 1e-6) << "FRD pitch is nose up";
  EXPECT_NEAR(ned.yaw, 0.0, 1e-6) << "keeps the measured heading";
  EXPECT_NEAR(sps[0].body_yaw_rate, -0.3, 1e-6);
}

TEST(AutopilotLink, OffboardSwitchWaitsForTheStreamAndAFreshHeartbeatThenRetriesUntilAcked) {
  AutopilotConfig config;
  config.profile = AutopilotProfile::kPx4;
  config.offboard_stream_lead_s = 1.0;
  config.command_retry_s = 0.5;
  AutopilotLink link(config);
  FakeAutopilot ap;
  Heartbeat hb;
  hb.type = kMavTypeQuadrotor;
  hb.autopilot = kMavAutopilotPx4;
  hb.custom_mode = 4u << 16 | 4u << 24;  // AUTO.MISSION
  link.on_frame(ap.frame_of(hb), 0);
  link.request_mode(ModeRequest{7, FlightMode::kOffboard}, 0);
  uint8_t out[AutopilotLink::kOutputCapacity];
  int64_t asked_ns = -1;
  for (int64_t t = 0; t < ms(1900); t += ms(20)) {
    AttitudeSetpoint sp;
    sp.t_ns = t;
    link.set_setpoint(sp);
    ap.take(out, link.produce(t, out));
    for (const auto& c : ap.all<CommandLong>()) {
      if (c.command == kCmdRequestMessage && asked_ns < 0) {
        asked_ns = t;
        EXPECT_EQ(c.param1, 0.0f) << "HEARTBEAT";
        link.on_frame(ap.frame_of(hb), t + ms(10));  // the autopilot answers at once
      }
    }
  }
  EXPECT_EQ(asked_ns, ms(1000)) << "asked once the stream has run its lead";
  std::vector<CommandLong> cmds;
  for (const auto& c : ap.all<CommandLong>()) {
    if (c.command == kCmdDoSetMode) {
      cmds.push_back(c);
    }
  }
  ASSERT_EQ(cmds.size(), 2u) << "first 40 ms after the fresh HEARTBEAT, a retry 0.5 s later";
  EXPECT_EQ(cmds[0].param1, 1.0f);
  EXPECT_EQ(cmds[0].param2, 6.0f) << "PX4 OFFBOARD main mode";
  EXPECT_EQ(cmds[1].confirmation, 1);
  ModeResult r;
  EXPECT_FALSE(link.take_mode_result(r));
  CommandAck ack;
  ack.command = kCmdDoSetMode;
  ack.result = kResultAccepted;
  link.on_frame(ap.frame_of(ack), ms(1900));
  ASSERT_TRUE(link.take_mode_result(r));
  EXPECT_EQ(r.id, 7u);
  EXPECT_TRUE(r.accepted);
}

// ArduPilot needs no stream ahead of GUIDED_NOGPS (it starts level at zero climb and drops any
// earlier target), so a return handed over from AUTO at cruise speed loses no second to a lead
// (about 6 m past the map's end at 6 m/s): the fresh HEARTBEAT is asked for at once, and the
// switch goes 40 ms after it, whatever offboard_stream_lead_s says.
TEST(AutopilotLink, ArduPilotsSwitchNeedsNoStreamLead) {
  AutopilotConfig config;
  config.profile = AutopilotProfile::kArduPilot;
  config.offboard_stream_lead_s = 1.1;
  AutopilotLink link(config);
  FakeAutopilot ap;
  Heartbeat hb;
  hb.type = kMavTypeQuadrotor;
  hb.autopilot = kMavAutopilotArdupilotmega;
  hb.custom_mode = 3;  // AUTO
  link.on_frame(ap.frame_of(hb), 0);
  link.request_mode(ModeRequest{3, FlightMode::kOffboard}, 0);
  uint8_t out[AutopilotLink::kOutputCapacity];
  int64_t asked_ns = -1, switched_ns = -1;
  for (int64_t t = 0; t < ms(400) && switched_ns < 0; t += ms(20)) {
    AttitudeSetpoint sp;
    sp.t_ns = t;
    link.set_setpoint(sp);
    ap.received.clear();
    ap.take(out, link.produce(t, out));
    for (const auto& c : ap.all<CommandLong>()) {
      if (c.command == kCmdRequestMessage && asked_ns < 0) {
        asked_ns = t;
        link.on_frame(ap.frame_of(hb), t + ms(5));  // answered at once
      }
      if (c.command == kCmdDoSetMode) {
        switched_ns = t;
        EXPECT_EQ(c.param2, 20.0f) << "GUIDED_NOGPS";
      }
    }
  }
  EXPECT_EQ(asked_ns, 0) << "no lead: the HEARTBEAT is asked for with the first setpoint";
  EXPECT_GE(switched_ns, ms(45)) << "the fresh HEARTBEAT held 40 ms for control to judge first";
  EXPECT_LE(switched_ns, ms(60));
}

// An autopilot that does not answer MAV_CMD_REQUEST_MESSAGE: the switch waits for its next
// regular HEARTBEAT (1 Hz), asking again every command_retry_s, and is never due in the past.
TEST(AutopilotLink, WithoutAnAnswerTheSwitchWaitsForTheNextRegularHeartbeat) {
  AutopilotConfig config;
  config.profile = AutopilotProfile::kPx4;
  config.offboard_stream_lead_s = 1.0;
  AutopilotLink link(config);
  FakeAutopilot ap;
  link.request_mode(ModeRequest{9, FlightMode::kOffboard}, 0);
  uint8_t out[AutopilotLink::kOutputCapacity];
  int asks = 0, switches = 0;
  for (int64_t t = 0; t < ms(2200); t += ms(20)) {
    AttitudeSetpoint sp;
    sp.t_ns = t;
    link.set_setpoint(sp);
    if (t == ms(1900)) {
      Heartbeat hb;
      hb.type = kMavTypeQuadrotor;
      hb.autopilot = kMavAutopilotPx4;
      link.on_frame(ap.frame_of(hb), t);
    }
    ap.received.clear();
    ap.take(out, link.produce(t, out));
    EXPECT_GE(link.next_due_ns(), t) << "never due in the past (a spin at SCHED_FIFO)";
    for (const auto& c : ap.all<CommandLong>()) {
      asks += c.command == kCmdRequestMessage;
      if (c.command == kCmdDoSetMode) {
        ++switches;
        EXPECT_GE(t, ms(1940)) << "only after the regular HEARTBEAT, held 40 ms";
      }
    }
  }
  EXPECT_EQ(asks, 2) << "at 1.0 s and again at 1.5 s";
  EXPECT_EQ(switches, 1);
}

// Another companion's COMMAND_ACK (the ACK names the system and component it answers) is not
// the answer to homeward's switch.
TEST(AutopilotLink, AModeAckForAnotherSenderIsNotOurs) {
  AutopilotConfig config;
  AutopilotLink link(config);
  FakeAutopilot ap;
  link.request_mode(ModeRequest{3, FlightMode::kLoiter}, 0);
  uint8_t out[AutopilotLink::kOutputCapacity];
  ap.take(out, link.produce(0, out));
  CommandAck ack;
  ack.command = kCmdDoSetMode;
  ack.result = kResultAccepted;
  ack.target_system = 255;  // a ground station's
  ack.target_component = 190;
  link.on_frame(ap.frame_of(ack), ms(10));
  ModeResult r;
  EXPECT_FALSE(link.take_mode_result(r));
  ack.target_system = config.system_id;
  ack.target_component = config.component_id;
  link.on_frame(ap.frame_of(ack), ms(20));
  ASSERT_TRUE(link.take_mode_result(r));
  EXPECT_EQ(r.id, 3u);
}

// TEMPORARILY_REJECTED (PX4's answer to AUTO.MISSION just after a mission upload) is asked
// again on the retry schedule; the switch succeeds when the autopilot accepts it.
TEST(AutopilotLink, ATemporarilyRejectedModeIsAskedAgain) {
  AutopilotConfig config;
  config.profile = AutopilotProfile::kPx4;
  AutopilotLink link(config);
  FakeAutopilot ap;
  Heartbeat hb;
  hb.type = kMavTypeQuadrotor;
  hb.autopilot = kMavAutopilotPx4;
  link.on_frame(ap.frame_of(hb), 0);
  link.request_mode(ModeRequest{4, FlightMode::kMission}, 0);
  CommandAck ack;
  ack.command = kCmdDoSetMode;
  ack.target_system = config.system_id;
  ack.target_component = config.component_id;
  uint8_t out[AutopilotLink::kOutputCapacity];
  int sent = 0;
  ModeResult r;
  for (int64_t t = 0; t < ms(3000) && !link.take_mode_result(r); t += ms(20)) {
    ap.received.clear();
    ap.take(out, link.produce(t, out));
    for (const auto& c : ap.all<CommandLong>()) {
      if (c.command == kCmdDoSetMode) {
        ++sent;
        ack.result = sent == 1 ? kResultTemporarilyRejected : kResultAccepted;
        link.on_frame(ap.frame_of(ack), t + ms(5));
      }
    }
  }
  EXPECT_EQ(sent, 2);
  EXPECT_EQ(r.id, 4u);
  EXPECT_TRUE(r.accepted);
}

TEST(AutopilotLink, ATemporaryRejectionOnTheLastAttemptIsTheAnswer) {
  AutopilotConfig config;
  config.profile = AutopilotProfile::kPx4;
  AutopilotLink link(config);
  FakeAutopilot ap;
  Heartbeat hb;
  hb.type = kMavTypeQuadrotor;
  hb.autopilot = kMavAutopilotPx4;
  link.on_frame(ap.frame_of(hb), 0);
  link.request_mode(ModeRequest{5, FlightMode::kMission}, 0);
  CommandAck ack;
  ack.command = kCmdDoSetMode;
  ack.target_system = config.system_id;
  ack.target_component = config.component_id;
  ack.result = kResultTemporarilyRejected;
  uint8_t out[AutopilotLink::kOutputCapacity];
  int sent = 0;
  ModeResult r;
  bool answered = false;
  for (int64_t t = 0; t < ms(5000) && !answered; t += ms(20)) {
    ap.received.clear();
    ap.take(out, link.produce(t, out));
    for (const auto& c : ap.all<CommandLong>()) {
      if (c.command == kCmdDoSetMode) {
        ++sent;
        link.on_frame(ap.frame_of(ack), t + ms(5));
      }
    }
    answered = link.take_mode_result(r);
  }
  ASSERT_TRUE(answered);
  EXPECT_EQ(sent, config.command_attempts);
  EXPECT_FALSE(r.accepted);
  EXPECT_EQ(r.mav_result, kResultTemporarilyRejected);
}

// A NaN from the autopilot never reaches control: the message is dropped and counted, and the
// last good value stays (with its age).
TEST(AutopilotLink, NonFiniteTelemetryIsDroppedAndCounted) {
  AutopilotLink link(AutopilotConfig{});
  FakeAutopilot ap;
  Attitude att;
  att.yaw = 0.5f;
  link.on_frame(ap.frame_of(att), ms(10));
  att.yaw = std::numeric_limits<float>::quiet_NaN();
  link.on_frame(ap.frame_of(att), ms(30));
  LocalPositionNed pos;
  pos.vz = std::numeric_limits<float>::infinity();
  link.on_frame(ap.frame_of(pos), ms(40));
  const AutopilotTelemetry t = link.telemetry(ms(50));
  EXPECT_EQ(t.frames_nonfinite, 2u);
  EXPECT_TRUE(std::isfinite(t.yaw_rad));
  EXPECT_EQ(t.attitude_t_ns, ms(10)) << "the good one's time: its age goes on";
  EXPECT_EQ(t.position_t_ns, 0);
}

// A gimbal (component 154) on the vehicle's system id sends a generic HEARTBEAT with
// custom_mode 0, which would decode as STABILIZE: it is not the autopilot.
TEST(AutopilotLink, OnlyTheAutopilotsComponentSpeaksForIt) {
  AutopilotLink link(AutopilotConfig{});
  FakeAutopilot ap;
  Heartbeat hb;
  hb.type = kMavTypeQuadrotor;
  hb.autopilot = kMavAutopilotArdupilotmega;
  hb.custom_mode = 20;  // GUIDED_NOGPS
  hb.system_status = kMavStateActive;
  link.on_frame(ap.frame_of(hb), ms(10));
  FakeAutopilot gimbal;
  gimbal.encoder = Encoder{1, 154};
  Heartbeat other;
  other.type = kMavTypeGimbal;
  other.autopilot = kMavAutopilotGeneric;
  link.on_frame(gimbal.frame_of(other), ms(20));
  AutopilotTelemetry t = link.telemetry(ms(30));
  EXPECT_EQ(t.mode, FlightMode::kOffboard);
  EXPECT_EQ(t.frames_foreign, 1u);
  EXPECT_FALSE(t.failsafe_active);
  // The autopilot's own HEARTBEAT saying MAV_STATE_CRITICAL: one of its failsafes is active.
  hb.custom_mode = 9;  // LAND
  hb.system_status = kMavStateCritical;
  link.on_frame(ap.frame_of(hb), ms(40));
  t = link.telemetry(ms(50));
  EXPECT_EQ(t.mode, FlightMode::kLand);
  EXPECT_TRUE(t.failsafe_active);
}

TEST(AutopilotLink, ThePilotsModesAreDecodedByName) {
  EXPECT_EQ(decode_custom_mode(AutopilotProfile::kArduPilot, 0), FlightMode::kStabilize);
  EXPECT_EQ(decode_custom_mode(AutopilotProfile::kArduPilot, 2), FlightMode::kAltitude);
  EXPECT_EQ(decode_custom_mode(AutopilotProfile::kArduPilot, 16), FlightMode::kPosition);
  EXPECT_EQ(decode_custom_mode(AutopilotProfile::kArduPilot, 4), FlightMode::kOther)
      << "GUIDED is not GUIDED_NOGPS: not a mode homeward asks for";
  auto px4 = [](uint32_t main) { return decode_custom_mode(AutopilotProfile::kPx4, main << 16); };
  EXPECT_EQ(px4(1), FlightMode::kStabilize);  // MANUAL
  EXPECT_EQ(px4(7), FlightMode::kStabilize);  // STABILIZED
  EXPECT_EQ(px4(2), FlightMode::kAltitude);   // ALTCTL
  EXPECT_EQ(px4(3), FlightMode::kPosition);   // POSCTL
  EXPECT_EQ(px4(5), FlightMode::kAcro);
}

// The I/O thread sleeps until next_due_ns(); at SCHED_FIFO a due time in the past is a spin in
// poll(0) that starves every thread below it. An offboard switch that waits for the setpoint
// stream (none yet, or its lead not run) must not make the link due before it can act.
TEST(AutopilotLink, AnOffboardSwitchWaitingForTheStreamIsNeverDueInThePast) {
  AutopilotConfig config;
  config.profile = AutopilotProfile::kPx4;
  config.offboard_stream_lead_s = 1.0;
  AutopilotLink link(config);
  uint8_t out[AutopilotLink::kOutputCapacity];
  link.request_mode(ModeRequest{1, FlightMode::kOffboard}, 0);
  for (int64_t t = 0; t < ms(500); t += ms(10)) {
    link.produce(t, out);
    EXPECT_GT(link.next_due_ns(), t) << "no stream: nothing can be done until a setpoint comes";
  }
  AttitudeSetpoint sp;
  sp.t_ns = ms(500);
  link.set_setpoint(sp);
  link.produce(ms(500), out);  // the stream starts: the switch is due 1 s later
  sp.t_ns = ms(510);
  link.set_setpoint(sp);
  link.produce(ms(510), out);
  EXPECT_GT(link.next_due_ns(), ms(510));
  EXPECT_LE(link.next_due_ns(), ms(1500));
}

// When the loop stops streaming (MANUAL, a takeover), the stale setpoint is not sent, and it
// must not leave the link due in the past either.
TEST(AutopilotLink, AStaleSetpointLeavesNothingDue) {
  AutopilotConfig config;
  config.setpoint_max_age_s = 0.2;
  AutopilotLink link(config);
  uint8_t out[AutopilotLink::kOutputCapacity];
  AttitudeSetpoint sp;
  sp.t_ns = 0;
  link.set_setpoint(sp);
  for (int64_t t = 0; t < ms(1500); t += ms(5)) {
    link.produce(t, out);
    if (t > ms(300)) {
      ASSERT_GT(link.next_due_ns(), t) << "at " << t / kNsPerMs << " ms";
    }
  }
  link.set_setpoint(sp);  // a setpoint that arrives already stale
  link.produce(ms(1500), out);
  EXPECT_GT(link.next_due_ns(), ms(1500));
}

TEST(AutopilotLink, UnansweredModeRequestFailsAfterItsAttempts) {
  AutopilotConfig config;
  config.command_attempts = 3;
  config.command_retry_s = 0.5;
  AutopilotLink link(config);
  FakeAutopilot ap;
  link.request_mode(ModeRequest{1, FlightMode::kLand}, 0);
  run(link, ap, 0, ms(2000), ms(10));
  EXPECT_EQ(ap.all<CommandLong>().size(), 3u);
  ModeResult r;
  ASSERT_TRUE(link.take_mode_result(r));
  EXPECT_FALSE(r.accepted);
  EXPECT_EQ(r.mav_result, 255);
}

TEST(AutopilotLink, AWithdrawnModeRequestIsNotRetried) {
  AutopilotConfig config;
  config.command_attempts = 4;
  config.command_retry_s = 0.5;
  AutopilotLink link(config);
  FakeAutopilot ap;
  link.request_mode(ModeRequest{1, FlightMode::kLand}, 0);
  run(link, ap, 0, ms(100), ms(10));
  ASSERT_EQ(ap.all<CommandLong>().size(), 1u);
  link.request_mode(ModeRequest{2, FlightMode::kUnknown}, ms(100));  // the pilot took over
  run(link, ap, ms(100), ms(3000), ms(10));
  EXPECT_EQ(ap.all<CommandLong>().size(), 1u) << "no retry after the withdrawal";
  ModeResult r;
  ASSERT_TRUE(link.take_mode_result(r));
  EXPECT_EQ(r.id, 1u);
  EXPECT_FALSE(r.accepted);
}

TEST(AutopilotLink, TelemetryIsDecodedIntoEnuAndTheLinkTimesOut) {
  AutopilotConfig config;
  config.link_timeout_s = 1.5;
  AutopilotLink link(config);
  FakeAutopilot ap;
  EXPECT_FALSE(link.telemetry(0).link_ok);
  Heartbeat hb;
  hb.type = kMavTypeQuadrotor;
  hb.autopilot = kMavAutopilotArdupilotmega;
  hb.base_mode = kModeFlagSafetyArmed | kModeFlagCustomModeEnabled;
  hb.custom_mode = 20;
  link.on_frame(ap.frame_of(hb), ms(100));
  LocalPositionNed pos;
  pos.x = 10;   // north
  pos.y = 5;    // east
  pos.z = -12;  // up 12 m
  link.on_frame(ap.frame_of(pos), ms(110));
  GpsRawInt gps;
  gps.fix_type = 3;
  gps.satellites_visible = 14;
  link.on_frame(ap.frame_of(gps), ms(120));
  auto t = link.telemetry(ms(200));
  EXPECT_TRUE(t.link_ok);
  EXPECT_TRUE(t.armed);
  EXPECT_EQ(t.mode, FlightMode::kOffboard);
  EXPECT_DOUBLE_EQ(t.position_enu_m[0], 5.0);
  EXPECT_DOUBLE_EQ(t.position_enu_m[1], 10.0);
  EXPECT_DOUBLE_EQ(t.position_enu_m[2], 12.0);
  EXPECT_TRUE(t.gps_ok);
  // Exactly at the timeout the link still counts as up; one nanosecond later it is lost.
  EXPECT_TRUE(link.telemetry(ms(100) + seconds_to_ns(1.5)).link_ok);
  EXPECT_FALSE(link.telemetry(ms(100) + seconds_to_ns(1.5) + 1).link_ok);
  gps.fix_type = 1;
  link.on_frame(ap.frame_of(gps), ms(300));
  EXPECT_FALSE(link.telemetry(ms(300)).gps_ok);
}

TEST(AutopilotLink, ArduPilotModesAreNamedAsTheFirmwareNamesThem) {
  EXPECT_STREQ(ardupilot_mode_name(3), "AUTO");
  EXPECT_STREQ(ardupilot_mode_name(20), "GUIDED_NOGPS");
  EXPECT_STREQ(
      ardupilot_mode_name(encode_custom_mode(AutopilotProfile::kArduPilot, FlightMode::kAltitude)),
      "ALT_HOLD");
  EXPECT_STREQ(ardupilot_mode_name(99), "MODE?");
}

TEST(AutopilotLink, CustomModesRoundTripForBothProfiles) {
  for (auto profile : {AutopilotProfile::kPx4, AutopilotProfile::kArduPilot}) {
    for (auto mode : {FlightMode::kStabilize, FlightMode::kAltitude, FlightMode::kPosition,
                      FlightMode::kAcro, FlightMode::kMission, FlightMode::kOffboard,
                      FlightMode::kLoiter, FlightMode::kLand, FlightMode::kReturnToLaunch}) {
      EXPECT_EQ(decode_custom_mode(profile, encode_custom_mode(profile, mode)), mode)
          << to_string(mode);
    }
  }
  // PROTOCOLS.md: PX4 custom_mode = main << 16 | sub << 24; OFFBOARD is main 6.
  EXPECT_EQ(encode_custom_mode(AutopilotProfile::kPx4, FlightMode::kOffboard), 6u << 16);
  EXPECT_EQ(encode_custom_mode(AutopilotProfile::kArduPilot, FlightMode::kOffboard), 20u);
}

TEST(AutopilotLink, ConfigRejectsAPx4IncompatibleRate) {
  const ConfigNode node = ConfigNode::parse("setpoint_rate_hz: 1\n", "autopilot.yaml");
  AutopilotConfig c;
  c.read(node);
  EXPECT_THROW(c.validate(node), ConfigError);
}

}  // namespace
}  // namespace homeward
