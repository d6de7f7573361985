#pragma once
// The last half second of control's VehicleState, to give each image the camera mount and the
// navigation of its own exposure time rather than of the newest message: the gimbal slews at up
// to 1.5 rad/s, so a 20 ms old T_sensor_vehicle is 1.7 degrees off, several pixels at the
// image's edge. Poses are interpolated on SE(3)'s geodesic between the two states that bracket
// the image's timestamp; outside them the nearest state is used and its distance reported.
// Fixed capacity, no allocation after construction.

#include <array>
#include <cstdint>
#include <optional>

#include "homeward/common/se3.hpp"
#include "homeward/ipc/vehicle_state.hpp"

namespace homeward::perception {

struct StateAtImage {
  Transform T_sensor_vehicle;
  std::optional<Transform> T_local_vehicle;  // when position_valid at both bracketing states
  // How far the image is from the states used: 0 when bracketed, else the distance to the
  // nearest state (an image older than the history, or newer than the last state).
  int64_t gap_ns = 0;
  bool valid = false;  // any state heard at all
};

class VehicleStateHistory {
 public:
  static constexpr std::size_t kCapacity = 32;  // 0.64 s at control's 50 Hz

  /// States arrive in time order; an older or equal timestamp restarts the history (a clock
  /// reset, a replay).
  void push(const ipc::VehicleState& state);
  /// The vehicle at time t_ns.
  StateAtImage at(int64_t t_ns) const;
  std::size_t size() const { return count_; }

 private:
  struct Entry {
    int64_t t_ns = 0;
    Transform T_sensor_vehicle;
    Transform T_local_vehicle;
    bool position_valid = false;
  };
  const Entry& entry(std::size_t i) const;  // 0 = oldest
  std::array<Entry, kCapacity> ring_{};
  std::size_t head_ = 0;  // the next slot to write
  std::size_t count_ = 0;
};

}  // namespace homeward::perception
