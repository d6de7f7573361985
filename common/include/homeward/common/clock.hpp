#pragma once
// Time is int64 nanoseconds on CLOCK_MONOTONIC (t_ns) everywhere in homeward. Pure logic never
// reads a clock: it takes t_ns as an argument. The I/O shells read a Clock, so tests can hand
// them a FakeClock and step time by hand.

#include <atomic>
#include <cstdint>

namespace homeward {

constexpr int64_t kNsPerSecond = 1'000'000'000;
constexpr int64_t kNsPerMs = 1'000'000;
constexpr int64_t kNsPerUs = 1'000;

constexpr int64_t seconds_to_ns(double s) { return static_cast<int64_t>(s * 1e9); }
constexpr double ns_to_seconds(int64_t ns) { return static_cast<double>(ns) * 1e-9; }

/// CLOCK_MONOTONIC in nanoseconds; a vDSO call, no system call, safe in the RT loop.
int64_t monotonic_now_ns() noexcept;

/// The calling thread's CPU time in milliseconds (CLOCK_THREAD_CPUTIME_ID): what a piece of
/// work cost whatever else shared the core meanwhile.
double thread_cpu_ms() noexcept;

class Clock {
 public:
  virtual ~Clock() = default;
  virtual int64_t now_ns() const noexcept = 0;
};

class MonotonicClock final : public Clock {
 public:
  int64_t now_ns() const noexcept override { return monotonic_now_ns(); }
};

/// A clock that moves only when told to. Safe to read from other threads while a test steps it.
class FakeClock final : public Clock {
 public:
  explicit FakeClock(int64_t start_ns = 0) : t_ns_(start_ns) {}
  int64_t now_ns() const noexcept override { return t_ns_.load(std::memory_order_acquire); }
  void set_ns(int64_t t_ns) noexcept { t_ns_.store(t_ns, std::memory_order_release); }
  void advance_ns(int64_t dt_ns) noexcept { t_ns_.fetch_add(dt_ns, std::memory_order_acq_rel); }

 private:
  std::atomic<int64_t> t_ns_;
};

}  // namespace homeward
