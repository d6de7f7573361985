#include "homeward/perception/vehicle_state_history.hpp"

#include "homeward/ipc/pose_msg.hpp"

namespace homeward::perception {

void VehicleStateHistory::push(const ipc::VehicleState& state) {
  if (count_ > 0 && state.t_ns <= entry(count_ - 1).t_ns) {
    count_ = 0;
  }
  Entry& e = ring_[head_];
  e.t_ns = state.t_ns;
  e.T_sensor_vehicle = ipc::from_msg(state.T_sensor_vehicle);
  e.T_local_vehicle = ipc::from_msg(state.T_local_vehicle);
  e.position_valid = state.position_valid;
  head_ = (head_ + 1) % kCapacity;
  count_ = count_ < kCapacity ? count_ + 1 : kCapacity;
}

const VehicleStateHistory::Entry& VehicleStateHistory::entry(std::size_t i) const {
  return ring_[(head_ + kCapacity - count_ + i) % kCapacity];
}

StateAtImage VehicleStateHistory::at(int64_t t_ns) const {
  StateAtImage out;
  if (count_ == 0) {
    return out;
  }
  out.valid = true;
  const Entry* nearest = nullptr;
  if (t_ns <= entry(0).t_ns) {
    nearest = &entry(0);
  } else if (t_ns >= entry(count_ - 1).t_ns) {
    nearest = &entry(count_ - 1);
  }
  if (nearest != nullptr) {
    out.T_sensor_vehicle = nearest->T_sensor_vehicle;
    if (nearest->position_valid) {
      out.T_local_vehicle = nearest->T_local_vehicle;
    }
    out.gap_ns = t_ns > nearest->t_ns ? t_ns - nearest->t_ns : nearest->t_ns - t_ns;
    return out;
  }
  std::size_t i = count_ - 1;
  while (entry(i - 1).t_ns > t_ns) {
    --i;  // newest first: an image is usually a frame or two behind the last state
  }
  const Entry& a = entry(i - 1);
  const Entry& b = entry(i);
  const double alpha = static_cast<double>(t_ns - a.t_ns) / static_cast<double>(b.t_ns - a.t_ns);
  out.T_sensor_vehicle = Transform::interpolate(a.T_sensor_vehicle, b.T_sensor_vehicle, alpha);
  if (a.position_valid && b.position_valid) {
    out.T_local_vehicle = Transform::interpolate(a.T_local_vehicle, b.T_local_vehicle, alpha);
  }
  return out;
}

}  // namespace homeward::perception
