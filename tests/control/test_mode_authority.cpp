// Who flies the vehicle: what the user sees go wrong is homeward taking the vehicle back from
// a pilot who switched modes, or treating the autopilot's EKF failsafe on GPS loss (the very
// event homeward is for) as a takeover.

#include <gtest/gtest.h>

#include "homeward/control_rt/mode_authority.hpp"

namespace homeward::control {
namespace {

using drivers::FlightMode;

TEST(ModeAuthority, HeldOnceTheAutopilotReportsTheRequestedMode) {
  ModeAuthority a;
  a.on_request(FlightMode::kOffboard, FlightMode::kManual);
  EXPECT_FALSE(a.held());
  EXPECT_TRUE(a.holds_or_pending(FlightMode::kOffboard));
  // The heartbeat still shows the old mode while the switch is in flight: not a takeover.
  EXPECT_EQ(a.update(FlightMode::kManual, true, false, false), Takeover::kNone);
  EXPECT_EQ(a.update(FlightMode::kOffboard, true, false, false), Takeover::kNone);
  EXPECT_TRUE(a.held());
}

TEST(ModeAuthority, AModeHomewardDidNotRequestIsATakeoverAndLocksOutRequests) {
  ModeAuthority a;
  a.on_request(FlightMode::kOffboard, FlightMode::kOffboard);
  ASSERT_TRUE(a.held());
  EXPECT_EQ(a.update(FlightMode::kManual, true, false, false), Takeover::kPilot);
  EXPECT_FALSE(a.may_request());
  EXPECT_FALSE(a.holds_or_pending(FlightMode::kOffboard));
  EXPECT_EQ(a.takeovers(), 1u);
  // Nothing more to take over from until homeward holds a mode again.
  EXPECT_EQ(a.update(FlightMode::kHold, true, false, false), Takeover::kNone);
  a.hand_back();
  EXPECT_TRUE(a.may_request());
}

TEST(ModeAuthority, LandOrRtlIsTheAutopilotsOwnFailsafe) {
  for (FlightMode m : {FlightMode::kLand, FlightMode::kReturnToLaunch}) {
    ModeAuthority a;
    a.on_request(FlightMode::kOffboard, FlightMode::kOffboard);
    EXPECT_EQ(a.update(m, true, false, false), Takeover::kAutopilotFailsafe);
  }
}

TEST(ModeAuthority, ARequestMadeBeforeTheFirstHeartbeatLearnsTheModeItSwitchesFrom) {
  ModeAuthority a;
  a.on_request(FlightMode::kMission, FlightMode::kUnknown);
  EXPECT_EQ(a.update(FlightMode::kHold, true, true, false), Takeover::kNone);
  EXPECT_EQ(a.update(FlightMode::kMission, true, true, false), Takeover::kNone);
  EXPECT_TRUE(a.held());
}

TEST(ModeAuthority, AModeChangeWhileTheRequestIsInFlightIsATakeover) {
  ModeAuthority a;
  a.on_request(FlightMode::kOffboard, FlightMode::kManual);
  EXPECT_EQ(a.update(FlightMode::kHold, true, true, false), Takeover::kPilot);
}

TEST(ModeAuthority, TheEkfFailsafeOnGpsLossInLearnIsNotATakeover) {
  for (FlightMode failsafe : {FlightMode::kLand, FlightMode::kManual}) {  // FS_EKF_ACTION 1, 2
    ModeAuthority a;
    a.on_request(FlightMode::kMission, FlightMode::kMission);
    EXPECT_EQ(a.update(failsafe, true, /*gps_ok=*/false, /*learning=*/true), Takeover::kNone);
    EXPECT_TRUE(a.may_request()) << "the return must still be able to ask for GUIDED_NOGPS";
    EXPECT_FALSE(a.held());
  }
  // With GPS the same change is someone's choice.
  ModeAuthority a;
  a.on_request(FlightMode::kMission, FlightMode::kMission);
  EXPECT_EQ(a.update(FlightMode::kLand, true, true, true), Takeover::kAutopilotFailsafe);
}

TEST(ModeAuthority, TheEkfFailsafeBeforeTheReturnsSwitchLandsKeepsTheRequestGoing) {
  ModeAuthority a;
  a.on_request(FlightMode::kOffboard, FlightMode::kMission);  // the return asked, not yet acked
  EXPECT_EQ(a.update(FlightMode::kLand, true, false, false), Takeover::kNone);
  EXPECT_TRUE(a.holds_or_pending(FlightMode::kOffboard));
  EXPECT_EQ(a.update(FlightMode::kLand, true, false, false), Takeover::kNone);
  EXPECT_EQ(a.update(FlightMode::kOffboard, true, false, false), Takeover::kNone);
  EXPECT_TRUE(a.held());
  // Once held, a LAND without GPS is a real failsafe: GUIDED_NOGPS needs no position.
  EXPECT_EQ(a.update(FlightMode::kLand, true, false, false), Takeover::kAutopilotFailsafe);
}

TEST(ModeAuthority, ReleasingToThePilotHoldsNothingAndAStaleLinkDecidesNothing) {
  ModeAuthority a;
  a.on_request(FlightMode::kOffboard, FlightMode::kOffboard);
  EXPECT_EQ(a.update(FlightMode::kManual, false, false, false), Takeover::kNone)
      << "the link is down: the mode it reports is old news";
  a.on_request(FlightMode::kManual, FlightMode::kOffboard);
  EXPECT_EQ(a.update(FlightMode::kManual, true, false, false), Takeover::kNone);
  EXPECT_TRUE(a.may_request());
  a.on_request(FlightMode::kOffboard, FlightMode::kManual);
  a.on_rejected();
  EXPECT_FALSE(a.holds_or_pending(FlightMode::kOffboard));
}

}  // namespace
}  // namespace homeward::control
