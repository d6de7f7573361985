#pragma once
// When GPS fails on the scenario's cue (gps_failure): a second after the autopilot reports the
// route flown (at: route_end), or at a mission time (at_s). Both benches ask it, the lockstep
// runner at each control tick and homeward-hil at each physics step; pure logic on the
// caller's clock.

#include <cstdint>

#include "homeward/common/clock.hpp"
#include "homeward/hil/scenario.hpp"

namespace homeward::hil {

class GpsFailureCue {
 public:
  explicit GpsFailureCue(const Scenario& scenario)
      : at_route_end_(scenario.gps_failure_at_route_end),
        at_ns_(scenario.gps_failure_at_s >= 0.0 ? seconds_to_ns(scenario.gps_failure_at_s) : -1) {}

  /// True once the cue has come; route_done: the autopilot reports the mission complete.
  bool due(int64_t t_ns, bool route_done) {
    if (at_route_end_) {
      if (route_done && route_done_ns_ < 0) {
        route_done_ns_ = t_ns;
      }
      return route_done && t_ns - route_done_ns_ >= kNsPerSecond;
    }
    return at_ns_ >= 0 && t_ns >= at_ns_;
  }

 private:
  bool at_route_end_;
  int64_t at_ns_;
  int64_t route_done_ns_ = -1;
};

}  // namespace homeward::hil
