#pragma once
// What control puts in its flight log (flightlog/flight_recorder.hpp), one ULog topic per
// concept: every cycle's state, safety flags, commands and wake-up latency (control_cycle);
// each new localization snapshot as control received it (localization_snapshot); each
// transition with its cause (state_transition, and a logged line in words). Packing only: the
// loop calls it after the core's step, and it never blocks (a full ring drops, counted).

#include <cstdint>
#include <vector>

#include "homeward/control_rt/control_core.hpp"
#include "homeward/flightlog/flight_recorder.hpp"

namespace homeward::control {

class ControlLog {
 public:
  enum TopicId : uint16_t { kCycle = 0, kSnapshot = 1, kTransition = 2 };
  /// The topics, in TopicId order, for FlightRecorder's constructor.
  static std::vector<flightlog::Topic> topics();

  explicit ControlLog(flightlog::FlightRecorder& recorder) : recorder_(recorder) {}
  /// One cycle: wakeup_ns is how late the loop woke (0 on simulated time).
  void on_cycle(const ControlInputs& in, const ControlOutputs& out, int64_t wakeup_ns) noexcept;

 private:
  flightlog::FlightRecorder& recorder_;
};

}  // namespace homeward::control
