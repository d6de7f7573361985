#pragma once
// The SPSC ring's two-thread stress: a producer pushes a numbered sequence as fast as it can, a
// consumer pops it; every item must arrive exactly once, in order, with its payload intact.
// Shared by the GoogleTest suite and the ThreadSanitizer program.

#include <cstdint>
#include <thread>

#include "homeward/common/spsc_ring.hpp"

namespace homeward::test {

struct StressItem {
  uint64_t sequence;
  uint64_t check;  // a function of sequence, so a torn or stale slot is caught
  uint8_t padding[48];
};

inline uint64_t check_of(uint64_t s) { return s * 0x9E3779B97F4A7C15ull ^ 0xDEADBEEFull; }

struct StressResult {
  uint64_t received = 0;
  uint64_t out_of_order = 0;
  uint64_t corrupt = 0;
  uint64_t full_retries = 0;
};

template <std::size_t Capacity>
StressResult run_spsc_stress(uint64_t count) {
  SpscRing<StressItem, Capacity> ring;
  StressResult result;
  std::thread producer([&ring, &result, count] {
    for (uint64_t s = 0; s < count; ++s) {
      StressItem item{};
      item.sequence = s;
      item.check = check_of(s);
      item.padding[s % 48] = static_cast<uint8_t>(s);
      while (!ring.try_push(item)) {
        ++result.full_retries;  // only the producer thread writes this field
        std::this_thread::yield();
      }
    }
  });
  uint64_t expected = 0;
  while (expected < count) {
    StressItem item{};
    if (!ring.try_pop(item)) {
      std::this_thread::yield();
      continue;
    }
    if (item.sequence != expected) {
      ++result.out_of_order;
    }
    if (item.check != check_of(item.sequence) ||
        item.padding[item.sequence % 48] != static_cast<uint8_t>(item.sequence)) {
      ++result.corrupt;
    }
    expected = item.sequence + 1;
    ++result.received;
  }
  producer.join();
  return result;
}

}  // namespace homeward::test
