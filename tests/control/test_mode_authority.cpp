// Who flies the vehicle: what the user sees go wrong is homeward taking the vehicle back from
// a pilot who switched modes (after GPS loss above all, when a pilot reaches for ALT_HOLD), or
// treating the autopilot's own position-loss failsafe, the very event homeward's return answers,
// as a takeover.

#include <gtest/gtest.h>

#include "homeward/control_rt/mode_authority.hpp"

namespace homeward::control {
namespace {

using drivers::AutopilotProfile;
using drivers::FlightMode;

// What the autopilot reports: a mode, the link up, and whether its HEARTBEAT says
// MAV_STATE_CRITICAL (a failsafe of its own is active), GPS lost recently, in the learn.
AuthorityInputs reports(FlightMode mode, bool critical = false, bool gps_lost = false,
                        bool learning = false) {
  AuthorityInputs in;
  in.reported = mode;
  in.link_ok = true;
  in.failsafe_active = critical;
  in.gps_loss_recent = gps_lost;
  in.learning = learning;
  return in;
}

TEST(ModeAuthority, HeldOnceTheAutopilotReportsTheRequestedMode) {
  ModeAuthority a;
  a.on_request(FlightMode::kOffboard, FlightMode::kAltitude, false);
  EXPECT_FALSE(a.held());
  EXPECT_TRUE(a.holds_or_pending(FlightMode::kOffboard));
  // The heartbeat still shows the old mode while the switch is in flight: not a takeover.
  EXPECT_EQ(a.update(reports(FlightMode::kAltitude)), Takeover::kNone);
  EXPECT_EQ(a.update(reports(FlightMode::kOffboard)), Takeover::kNone);
  EXPECT_TRUE(a.held());
}

TEST(ModeAuthority, AModeHomewardDidNotRequestIsATakeoverAndLocksOutRequests) {
  ModeAuthority a;
  a.on_request(FlightMode::kOffboard, FlightMode::kOffboard, false);
  ASSERT_TRUE(a.held());
  EXPECT_EQ(a.update(reports(FlightMode::kAltitude)), Takeover::kPilot);
  EXPECT_FALSE(a.may_request());
  EXPECT_FALSE(a.holds_or_pending(FlightMode::kOffboard));
  EXPECT_EQ(a.takeovers(), 1u);
  // Nothing more to take over from until homeward holds a mode again.
  EXPECT_EQ(a.update(reports(FlightMode::kLoiter)), Takeover::kNone);
  a.hand_back();
  EXPECT_TRUE(a.may_request());
}

TEST(ModeAuthority, EveryPilotModeAndAnUnnamedOneIsATakeover) {
  for (FlightMode m : {FlightMode::kStabilize, FlightMode::kAltitude, FlightMode::kPosition,
                       FlightMode::kAcro, FlightMode::kLoiter, FlightMode::kOther}) {
    ModeAuthority a;
    a.on_request(FlightMode::kOffboard, FlightMode::kOffboard, false);
    EXPECT_EQ(a.update(reports(m)), Takeover::kPilot) << to_string(m);
  }
}

TEST(ModeAuthority, LandOrRtlIsTheAutopilotsOwnFailsafe) {
  for (FlightMode m : {FlightMode::kLand, FlightMode::kReturnToLaunch}) {
    ModeAuthority a;
    a.on_request(FlightMode::kOffboard, FlightMode::kOffboard, false);
    EXPECT_EQ(a.update(reports(m, true)), Takeover::kAutopilotFailsafe);
  }
}

TEST(ModeAuthority, ARequestMadeBeforeTheFirstHeartbeatLearnsTheModeItSwitchesFrom) {
  ModeAuthority a;
  a.on_request(FlightMode::kMission, FlightMode::kUnknown, false);
  EXPECT_EQ(a.update(reports(FlightMode::kLoiter)), Takeover::kNone);
  EXPECT_EQ(a.update(reports(FlightMode::kMission)), Takeover::kNone);
  EXPECT_TRUE(a.held());
}

TEST(ModeAuthority, AModeChangeWhileTheRequestIsInFlightIsATakeover) {
  ModeAuthority a;
  a.on_request(FlightMode::kOffboard, FlightMode::kMission, false);
  EXPECT_EQ(a.update(reports(FlightMode::kAltitude, false, true)), Takeover::kPilot);
}

// The pilot's switches after GPS loss in the learn: STABILIZE, ALT_HOLD, POSHOLD are theirs.
TEST(ModeAuthority, APilotModeAfterGpsLossInTheLearnIsATakeover) {
  for (FlightMode m : {FlightMode::kStabilize, FlightMode::kAltitude, FlightMode::kPosition}) {
    ModeAuthority a(FlightMode::kLand);  // FS_EKF_ACTION 1
    a.on_request(FlightMode::kMission, FlightMode::kMission, false);
    EXPECT_EQ(a.update(reports(m, false, true, true)), Takeover::kPilot) << to_string(m);
    EXPECT_FALSE(a.may_request());
  }
}

TEST(ModeAuthority, TheFailsafesExactModeCorroboratedIsNotATakeover) {
  // ArduPilot FS_EKF_ACTION 1 (LAND) and 2 (ALT_HOLD), PX4 COM_POSCTL_NAVL 0 (Altitude).
  for (FlightMode failsafe : {FlightMode::kLand, FlightMode::kAltitude}) {
    ModeAuthority a(failsafe);
    a.on_request(FlightMode::kMission, FlightMode::kMission, false);
    EXPECT_EQ(a.update(reports(failsafe, true, true, true)), Takeover::kNone);
    EXPECT_TRUE(a.may_request()) << "the return must still be able to ask for GUIDED_NOGPS";
    EXPECT_FALSE(a.held());
    EXPECT_EQ(a.failsafes_excused(), 1u);
  }
}

// PX4 v1.15.4 leaves AUTO.MISSION for AUTO.LOITER by itself once the last item is reached: that
// ends the learn's mission, not homeward's say; a Hold before the last item is the pilot's.
TEST(ModeAuthority, Px4sOwnHoldAtTheMissionsEndIsNotATakeover) {
  ModeAuthority a(FlightMode::kAltitude, mission_end_mode(AutopilotProfile::kPx4));
  a.on_request(FlightMode::kMission, FlightMode::kMission, false);
  AuthorityInputs in = reports(FlightMode::kLoiter, false, false, true);
  in.at_last_item = true;
  EXPECT_EQ(a.update(in), Takeover::kNone);
  EXPECT_TRUE(a.may_request()) << "the return must still be able to ask for OFFBOARD";
  EXPECT_TRUE(a.held()) << "the hold is the mission's end, still homeward's";
  EXPECT_EQ(a.missions_ended(), 1u);
  // The pilot's switch after it (ALTCTL once GPS is gone) is the pilot's.
  EXPECT_EQ(a.update(reports(FlightMode::kAltitude, false, true, true)), Takeover::kPilot);
  EXPECT_FALSE(a.may_request());
}

TEST(ModeAuthority, Px4sPositionFailsafeFromTheMissionsEndHoldIsNotATakeover) {
  ModeAuthority a(FlightMode::kAltitude, mission_end_mode(AutopilotProfile::kPx4));
  a.on_request(FlightMode::kMission, FlightMode::kMission, false);
  AuthorityInputs in = reports(FlightMode::kLoiter, false, false, true);
  in.at_last_item = true;
  ASSERT_EQ(a.update(in), Takeover::kNone);
  EXPECT_EQ(a.update(reports(FlightMode::kAltitude, true, true, true)), Takeover::kNone);
  EXPECT_EQ(a.failsafes_excused(), 1u);
}

TEST(ModeAuthority, AHoldBeforeTheMissionsLastItemIsThePilots) {
  ModeAuthority a(FlightMode::kAltitude, mission_end_mode(AutopilotProfile::kPx4));
  a.on_request(FlightMode::kMission, FlightMode::kMission, false);
  EXPECT_EQ(a.update(reports(FlightMode::kLoiter, false, false, true)), Takeover::kPilot);
  EXPECT_FALSE(a.may_request());
}

TEST(ModeAuthority, OnlyThePx4ProfileEndsItsMissionInAnotherMode) {
  // ArduCopter holds at the last waypoint in AUTO: its LOITER is always the pilot's.
  ModeAuthority a(FlightMode::kLand, mission_end_mode(AutopilotProfile::kArduPilot));
  a.on_request(FlightMode::kMission, FlightMode::kMission, false);
  AuthorityInputs in = reports(FlightMode::kLoiter, false, false, true);
  in.at_last_item = true;
  EXPECT_EQ(a.update(in), Takeover::kPilot);
}

TEST(ModeAuthority, TheMissionsEndOutsideTheLearnIsThePilots) {
  ModeAuthority a(FlightMode::kAltitude, mission_end_mode(AutopilotProfile::kPx4));
  a.on_request(FlightMode::kOffboard, FlightMode::kOffboard, false);
  AuthorityInputs in = reports(FlightMode::kLoiter);
  in.at_last_item = true;
  EXPECT_EQ(a.update(in), Takeover::kPilot) << "homeward held OFFBOARD, not the mission";
}

TEST(ModeAuthority, TheFailsafesModeWithoutCorroborationIsThePilots) {
  // ALT_HOLD is FS_EKF_ACTION 2's mode, but without MAV_STATE_CRITICAL it is the pilot's switch.
  ModeAuthority a(FlightMode::kAltitude);
  a.on_request(FlightMode::kMission, FlightMode::kMission, false);
  EXPECT_EQ(a.update(reports(FlightMode::kAltitude, false, true, true)), Takeover::kPilot);
  // Corroborated, but not the configured failsafe's mode (FS_EKF_ACTION 1 lands).
  ModeAuthority b(FlightMode::kLand);
  b.on_request(FlightMode::kMission, FlightMode::kMission, false);
  EXPECT_EQ(b.update(reports(FlightMode::kAltitude, true, true, true)), Takeover::kPilot);
  // Corroborated and exact, but long after the GPS loss (outside the window).
  ModeAuthority c(FlightMode::kLand);
  c.on_request(FlightMode::kMission, FlightMode::kMission, false);
  EXPECT_EQ(c.update(reports(FlightMode::kLand, true, false, true)), Takeover::kAutopilotFailsafe);
}

TEST(ModeAuthority, TheFailsafeBeforeTheReturnsSwitchLandsKeepsTheRequestGoing) {
  ModeAuthority a(FlightMode::kAltitude);                            // PX4 COM_POSCTL_NAVL 0
  a.on_request(FlightMode::kOffboard, FlightMode::kMission, false);  // asked, not yet acked
  EXPECT_EQ(a.update(reports(FlightMode::kAltitude, true, true)), Takeover::kNone);
  EXPECT_TRUE(a.holds_or_pending(FlightMode::kOffboard));
  EXPECT_EQ(a.update(reports(FlightMode::kAltitude, true, true)), Takeover::kNone);
  EXPECT_EQ(a.update(reports(FlightMode::kOffboard)), Takeover::kNone);
  EXPECT_TRUE(a.held());
  // Once held, the same mode is the pilot's: the exception covers the learn and a pending
  // switch only.
  EXPECT_EQ(a.update(reports(FlightMode::kAltitude, true, true)), Takeover::kPilot);
}

TEST(ModeAuthority, AReleaseHoldsNothing) {
  ModeAuthority a;
  a.on_request(FlightMode::kOffboard, FlightMode::kOffboard, false);
  a.on_request(FlightMode::kAltitude, FlightMode::kOffboard, true);
  EXPECT_FALSE(a.holds_or_pending(FlightMode::kAltitude));
  EXPECT_EQ(a.update(reports(FlightMode::kStabilize)), Takeover::kNone);
  EXPECT_TRUE(a.may_request());
}

TEST(ModeAuthority, NothingIsJudgedWithoutACurrentHeartbeat) {
  ModeAuthority a;
  a.on_request(FlightMode::kOffboard, FlightMode::kOffboard, false);
  AuthorityInputs stale = reports(FlightMode::kAltitude);
  stale.link_ok = false;
  EXPECT_EQ(a.update(stale), Takeover::kNone);
  EXPECT_EQ(a.update(reports(FlightMode::kUnknown)), Takeover::kNone);
  EXPECT_TRUE(a.held());
}

TEST(ModeAuthority, TheFailsafesModeFollowsTheFirmwaresParameters) {
  AuthorityConfig c;
  EXPECT_EQ(position_loss_failsafe_mode(AutopilotProfile::kArduPilot, c), FlightMode::kLand);
  c.fs_ekf_action = 2;
  EXPECT_EQ(position_loss_failsafe_mode(AutopilotProfile::kArduPilot, c), FlightMode::kAltitude);
  c.fs_ekf_action = 3;
  EXPECT_EQ(position_loss_failsafe_mode(AutopilotProfile::kArduPilot, c), FlightMode::kLand);
  EXPECT_EQ(position_loss_failsafe_mode(AutopilotProfile::kPx4, c), FlightMode::kAltitude);
  c.com_posctl_navl = 1;
  EXPECT_EQ(position_loss_failsafe_mode(AutopilotProfile::kPx4, c), FlightMode::kLand);
}

}  // namespace
}  // namespace homeward::control
