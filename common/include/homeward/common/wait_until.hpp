#pragma once
// Polls a condition until it holds or a timeout passes: for set-up paths (connections,
// subscriptions, processes starting), never for the RT loop.

#include <time.h>

#include <cstdint>

#include "homeward/common/clock.hpp"

namespace homeward {

/// True as soon as condition() is; false if timeout_ns passed first. Sleeps poll_ns between.
template <class Condition>
bool wait_until(Condition&& condition, int64_t timeout_ns, int64_t poll_ns = kNsPerMs) {
  const int64_t deadline = monotonic_now_ns() + timeout_ns;
  while (!condition()) {
    if (monotonic_now_ns() > deadline) {
      return false;
    }
    timespec ts{static_cast<time_t>(poll_ns / kNsPerSecond),
                static_cast<long>(poll_ns % kNsPerSecond)};
    nanosleep(&ts, nullptr);
  }
  return true;
}

}  // namespace homeward
