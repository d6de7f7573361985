#pragma once
// HOLD's target: the point where the vehicle was when HOLD began, kept in the sensor frame of
// the trunk it was then and carried across every later change of trunk, so that HOLD brakes
// back to that point on whatever part of the route the chain is attached to now. Pure logic.

#include <cstdint>
#include <optional>

#include "homeward/common/se3.hpp"

namespace homeward::control {

class HoldTarget {
 public:
  /// HOLD begins at p_in_strunk (in the trunk's sensor frame), or has no estimate to hold on.
  void set(uint64_t trunk_id, const Eigen::Vector3d& p_in_strunk) {
    valid_ = true;
    trunk_id_ = trunk_id;
    p_in_strunk_ = p_in_strunk;
  }
  void clear() { valid_ = false; }
  bool valid() const { return valid_; }

  /// The chain moved from trunk `from` to `to` (T_to_from, from the gate): the point follows.
  void on_trunk_change(uint64_t from, uint64_t to, const Transform& T_to_from) {
    if (valid_ && trunk_id_ == from) {
      p_in_strunk_ = T_to_from * p_in_strunk_;
      trunk_id_ = to;
    }
  }

  /// The point in the given trunk's vehicle frame (T_sensor_vehicle of that trunk), when the
  /// target is held in that trunk.
  std::optional<Eigen::Vector3d> in_trunk_vehicle(uint64_t trunk_id,
                                                  const Transform& T_sensor_vehicle_trunk) const {
    if (!valid_ || trunk_id != trunk_id_) {
      return std::nullopt;
    }
    return T_sensor_vehicle_trunk.inverse() * p_in_strunk_;
  }

 private:
  bool valid_ = false;
  uint64_t trunk_id_ = 0;
  Eigen::Vector3d p_in_strunk_{0.0, 0.0, 0.0};
};

}  // namespace homeward::control
