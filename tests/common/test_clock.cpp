#include <gtest/gtest.h>

#include "homeward/common/clock.hpp"

namespace homeward {
namespace {

TEST(Clock, MonotonicClockNeverGoesBack) {
  MonotonicClock clock;
  int64_t last = clock.now_ns();
  for (int i = 0; i < 10000; ++i) {
    const int64_t now = clock.now_ns();
    ASSERT_GE(now, last);
    last = now;
  }
}

TEST(Clock, FakeClockMovesOnlyWhenTold) {
  FakeClock clock(5 * kNsPerSecond);
  const Clock& as_clock = clock;
  EXPECT_EQ(as_clock.now_ns(), 5 * kNsPerSecond);
  EXPECT_EQ(as_clock.now_ns(), 5 * kNsPerSecond);
  clock.advance_ns(20 * kNsPerMs);
  EXPECT_EQ(as_clock.now_ns(), 5 * kNsPerSecond + 20 * kNsPerMs);
  clock.set_ns(0);
  EXPECT_EQ(as_clock.now_ns(), 0);
}

TEST(Clock, Conversions) {
  EXPECT_EQ(seconds_to_ns(1.5), 1'500'000'000);
  EXPECT_DOUBLE_EQ(ns_to_seconds(250'000'000), 0.25);
  static_assert(seconds_to_ns(0.02) == 20 * kNsPerMs);
}

}  // namespace
}  // namespace homeward
