// How a bench mission ends: what the report's result says must be what happened.

#include <gtest/gtest.h>

#include "homeward/common/clock.hpp"
#include "homeward/hil/mission_judge.hpp"

namespace homeward::hil {
namespace {

MissionJudge judge() {
  return MissionJudge(MissionJudge::Config{5.0, 300 * kNsPerSecond, 10 * kNsPerSecond});
}

MissionJudge::Tick flying(double t_s) {
  MissionJudge::Tick k;
  k.t_ns = seconds_to_ns(t_s);
  k.mission_started = true;
  k.p_enu = Eigen::Vector3d(0.1, 0.0, 12.0);
  return k;
}

TEST(MissionJudge, HomeAfterHoveringTheWholeHoverTimeWithTheLastTwoSecondsRecorded) {
  auto j = judge();
  for (int i = 0; i < 200; ++i) {  // 4 s of a 5 s hover, 20 ms a tick
    auto k = flying(100.0 + 0.02 * i);
    k.at_home = true;
    j.on_tick(k);
  }
  EXPECT_FALSE(j.decided());
  auto k = flying(110.0);
  j.on_tick(k);  // drifted off home: the hover starts again
  int ticks = 0;
  for (; ticks < 1000 && !j.over(k.t_ns); ++ticks) {
    k = flying(120.0 + 0.02 * ticks);
    k.at_home = true;
    j.on_tick(k);
  }
  EXPECT_EQ(j.result(), "home");
  EXPECT_NEAR(ticks, 251, 1) << "5 s after it came back";
  EXPECT_NEAR(static_cast<double>(j.hover_positions().size()), 2.0 / 0.02, 3.0);
}

TEST(MissionJudge, TouchingAContainerIsACrashOnlyOnceAirborneAndNotWhileLanding) {
  auto j = judge();
  auto k = flying(5.0);
  k.collided = true;  // on the pad before take-off
  j.on_tick(k);
  EXPECT_FALSE(j.decided());
  k = flying(40.0);
  k.collided = true;
  k.landing = true;  // the autopilot's failsafe landing next to one
  j.on_tick(k);
  EXPECT_FALSE(j.decided());
  k.landing = false;
  j.on_tick(k);
  EXPECT_EQ(j.result(), "crash");
}

TEST(MissionJudge, ALandingIsAFailsafeUnlessItHitsHard) {
  auto soft = judge();
  auto k = flying(50.0);
  k.landing = true;
  k.landed = true;
  k.touchdown_speed_mps = 0.8;
  soft.on_tick(k);
  EXPECT_EQ(soft.result(), "failsafe");
  auto hard = judge();
  k.touchdown_speed_mps = 3.0;
  hard.on_tick(k);
  EXPECT_EQ(hard.result(), "crash");
}

TEST(MissionJudge, TheFirstVerdictStandsAndManualLingersForTheReport) {
  auto j = judge();
  auto k = flying(60.0);
  k.manual_after_gps_loss = true;
  j.on_tick(k);
  EXPECT_EQ(j.result(), "manual");
  EXPECT_FALSE(j.over(seconds_to_ns(62.0))) << "lingers 3 s";
  j.finish("failsafe", seconds_to_ns(61.0), 0);
  EXPECT_EQ(j.result(), "manual");
  EXPECT_TRUE(j.over(seconds_to_ns(63.0)));
}

TEST(MissionJudge, TimesOut) {
  auto j = judge();
  j.on_tick(flying(299.0));
  EXPECT_FALSE(j.decided());
  j.on_tick(flying(300.0));
  EXPECT_EQ(j.result(), "timeout");
}

}  // namespace
}  // namespace homeward::hil
