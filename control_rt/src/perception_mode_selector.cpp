#include "homeward/control_rt/perception_mode_selector.hpp"

namespace homeward::control {

ipc::PerceptionMode next_perception_mode(ipc::PerceptionMode current, State state, State resume,
                                         FlightMode autopilot_mode) {
  using ipc::PerceptionMode;
  if (state == State::kLearn || (state == State::kHold && resume == State::kLearn)) {
    return PerceptionMode::kMap;
  }
  if (ipc::flying_on_vision(state, resume)) {
    const bool handing_over =
        current == PerceptionMode::kMap && autopilot_mode != FlightMode::kOffboard;
    return handing_over ? PerceptionMode::kMap : PerceptionMode::kLocalize;
  }
  return current;
}

}  // namespace homeward::control
