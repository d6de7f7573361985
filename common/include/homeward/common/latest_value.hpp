#pragma once
// A wait-free single-writer/single-reader "latest value" channel: a triple buffer. The writer
// always has a buffer of its own to fill, the reader always reads a whole, consistent value,
// and a reader that falls behind sees the newest value, never an old one queued behind it (what
// an SpscRing would give once full). For state and telemetry; commands use SpscRing.
//
// The three slots rotate through one atomic byte: bits 0-1 hold the index of the middle
// (last published) slot, bit 2 says whether it is newer than what the reader last took.

#include <array>
#include <atomic>
#include <cstdint>
#include <type_traits>

#include "homeward/common/spsc_ring.hpp"

namespace homeward {

template <class T>
class LatestValue {
  static_assert(std::is_trivially_copyable_v<T>, "LatestValue carries trivially copyable values");

 public:
  /// Writer side: publishes value, replacing any that the reader has not taken yet.
  void write(const T& value) noexcept {
    slots_[back_].value = value;
    const uint8_t previous =
        middle_.exchange(static_cast<uint8_t>(back_ | kFresh), std::memory_order_acq_rel);
    back_ = previous & kIndex;
  }

  /// Reader side: copies the newest value into out if one arrived since the last read.
  bool read(T& out) noexcept {
    if ((middle_.load(std::memory_order_relaxed) & kFresh) == 0) {
      return false;
    }
    const uint8_t previous = middle_.exchange(front_, std::memory_order_acq_rel);
    front_ = previous & kIndex;
    out = slots_[front_].value;
    return true;
  }

 private:
  static constexpr uint8_t kIndex = 0x3;
  static constexpr uint8_t kFresh = 0x4;
  struct alignas(kCacheLine) Slot {
    T value{};
  };
  std::array<Slot, 3> slots_{};
  alignas(kCacheLine) std::atomic<uint8_t> middle_{1};
  alignas(kCacheLine) uint8_t back_ = 0;   // writer's own
  alignas(kCacheLine) uint8_t front_ = 2;  // reader's own
};

}  // namespace homeward
