#pragma once
// A bounded single-producer/single-consumer ring, wait-free on both sides (Lamport's queue with
// the cached-index refinement of Rigtorp's SPSCQueue). The RT loop uses it to hand fixed-size
// messages to its helper threads (drivers, telemetry, iceoryx publishing) without locks,
// allocation or system calls. It lives in common, not ipc, because it joins threads of one
// process and the drivers, which may not depend on ipc, use it too.
//
// Memory ordering: the producer writes the slot, then publishes it with a release store of
// head_; the consumer's acquire load of head_ makes the slot visible. Symmetrically for tail_.
// Each index lives on its own cache line with the other side's cached copy of it, so producer
// and consumer do not false-share.

#include <array>
#include <atomic>
#include <cstddef>
#include <cstdint>
#include <new>
#include <type_traits>

namespace homeward {

inline constexpr std::size_t kCacheLine = 64;

template <class T, std::size_t Capacity>
class SpscRing {
  static_assert(Capacity >= 2 && (Capacity & (Capacity - 1)) == 0,
                "Capacity must be a power of two");
  static_assert(std::is_trivially_copyable_v<T>, "SpscRing carries trivially copyable messages");

 public:
  SpscRing() = default;
  SpscRing(const SpscRing&) = delete;
  SpscRing& operator=(const SpscRing&) = delete;

  /// Producer side. Returns false (and counts a drop) when the ring is full.
  bool try_push(const T& value) noexcept {
    const uint64_t head = head_.load(std::memory_order_relaxed);
    if (head - tail_cache_ >= Capacity) {
      tail_cache_ = tail_.load(std::memory_order_acquire);
      if (head - tail_cache_ >= Capacity) {
        dropped_.fetch_add(1, std::memory_order_relaxed);
        return false;
      }
    }
    slots_[head & kMask] = value;
    head_.store(head + 1, std::memory_order_release);
    return true;
  }

  /// Consumer side. Returns false when the ring is empty.
  bool try_pop(T& out) noexcept {
    const uint64_t tail = tail_.load(std::memory_order_relaxed);
    if (tail == head_cache_) {
      head_cache_ = head_.load(std::memory_order_acquire);
      if (tail == head_cache_) {
        return false;
      }
    }
    out = slots_[tail & kMask];
    tail_.store(tail + 1, std::memory_order_release);
    return true;
  }

  /// Consumer side: pops everything and keeps the newest, for latest-value semantics.
  bool try_pop_latest(T& out) noexcept {
    bool any = false;
    while (try_pop(out)) {
      any = true;
    }
    return any;
  }

  /// Approximate when called concurrently; exact when both sides are quiet.
  std::size_t size() const noexcept {
    return static_cast<std::size_t>(head_.load(std::memory_order_acquire) -
                                    tail_.load(std::memory_order_acquire));
  }
  static constexpr std::size_t capacity() noexcept { return Capacity; }
  /// Pushes refused because the ring was full.
  uint64_t dropped() const noexcept { return dropped_.load(std::memory_order_relaxed); }

 private:
  static constexpr uint64_t kMask = Capacity - 1;

  // Producer's line: its index and its cached view of the consumer's.
  alignas(kCacheLine) std::atomic<uint64_t> head_{0};
  uint64_t tail_cache_ = 0;
  std::atomic<uint64_t> dropped_{0};
  // Consumer's line.
  alignas(kCacheLine) std::atomic<uint64_t> tail_{0};
  uint64_t head_cache_ = 0;
  alignas(kCacheLine) std::array<T, Capacity> slots_{};
};

}  // namespace homeward
