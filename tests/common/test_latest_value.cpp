#include <gtest/gtest.h>

#include <atomic>
#include <thread>

#include "homeward/common/latest_value.hpp"

namespace homeward {
namespace {

struct Pair {
  uint64_t a;
  uint64_t b;  // always a * 3: a torn read breaks it
};

TEST(LatestValue, ReaderSeesOnlyTheNewestAndOnlyOnce) {
  LatestValue<int> v;
  int out = 0;
  EXPECT_FALSE(v.read(out));
  v.write(1);
  v.write(2);
  v.write(3);
  ASSERT_TRUE(v.read(out));
  EXPECT_EQ(out, 3);
  EXPECT_FALSE(v.read(out));
  v.write(4);
  ASSERT_TRUE(v.read(out));
  EXPECT_EQ(out, 4);
}

TEST(LatestValue, ConcurrentReadsAreNeverTornAndNeverGoBack) {
  LatestValue<Pair> v;
  std::atomic<bool> done{false};
  std::thread writer([&] {
    for (uint64_t i = 1; i <= 1'000'000; ++i) {
      v.write(Pair{i, 3 * i});
    }
    done = true;
  });
  uint64_t last = 0;
  uint64_t torn = 0;
  uint64_t backwards = 0;
  Pair p{};
  for (;;) {
    const bool finished = done.load();
    if (v.read(p)) {
      torn += p.b != 3 * p.a;
      backwards += p.a < last;
      last = p.a;
    } else if (finished) {
      break;
    }
  }
  writer.join();
  EXPECT_EQ(torn, 0u);
  EXPECT_EQ(backwards, 0u);
  EXPECT_EQ(last, 1'000'000u);
}

}  // namespace
}  // namespace homeward
