#include <gtest/gtest.h>

#include "homeward/common/spsc_ring.hpp"
#include "spsc_stress.hpp"

namespace homeward {
namespace {

TEST(SpscRing, FifoUntilFullThenRefusesAndCounts) {
  SpscRing<int, 4> ring;
  int out = 0;
  EXPECT_FALSE(ring.try_pop(out));
  for (int i = 0; i < 4; ++i) {
    EXPECT_TRUE(ring.try_push(i));
  }
  EXPECT_FALSE(ring.try_push(99));
  EXPECT_EQ(ring.dropped(), 1u);
  EXPECT_EQ(ring.size(), 4u);
  for (int i = 0; i < 4; ++i) {
    ASSERT_TRUE(ring.try_pop(out));
    EXPECT_EQ(out, i);
  }
  EXPECT_FALSE(ring.try_pop(out));
}

TEST(SpscRing, WrapsAroundManyTimes) {
  SpscRing<uint32_t, 8> ring;
  uint32_t next_out = 0;
  for (uint32_t i = 0; i < 1000; ++i) {
    ASSERT_TRUE(ring.try_push(i));
    if (i % 3 != 0) {
      uint32_t v = 0;
      ASSERT_TRUE(ring.try_pop(v));
      EXPECT_EQ(v, next_out++);
    }
    if (ring.size() == ring.capacity()) {
      uint32_t v = 0;
      while (ring.try_pop(v)) {
        EXPECT_EQ(v, next_out++);
      }
    }
  }
}

TEST(SpscRing, LatestValueReadingKeepsTheNewest) {
  SpscRing<int, 8> ring;
  for (int i = 1; i <= 5; ++i) {
    ring.try_push(i);
  }
  int out = 0;
  ASSERT_TRUE(ring.try_pop_latest(out));
  EXPECT_EQ(out, 5);
  EXPECT_FALSE(ring.try_pop_latest(out));
  EXPECT_EQ(out, 5);
}

TEST(SpscRing, IndicesSitOnSeparateCacheLines) {
  // The layout is what keeps producer and consumer from false sharing.
  EXPECT_GE(alignof(SpscRing<int, 4>), kCacheLine);
  EXPECT_GE(sizeof(SpscRing<int, 4>), 3 * kCacheLine);
}

TEST(SpscRing, TwoThreadStressDeliversEverythingInOrder) {
  const uint64_t count = 2'000'000;
  const auto small = test::run_spsc_stress<16>(count);
  EXPECT_EQ(small.received, count);
  EXPECT_EQ(small.out_of_order, 0u);
  EXPECT_EQ(small.corrupt, 0u);
  const auto large = test::run_spsc_stress<1024>(count);
  EXPECT_EQ(large.received, count);
  EXPECT_EQ(large.out_of_order, 0u);
  EXPECT_EQ(large.corrupt, 0u);
}

}  // namespace
}  // namespace homeward
