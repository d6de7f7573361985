#include "homeward/hil/lockstep_ports.hpp"

namespace homeward::hil {

LockstepPorts::LockstepPorts(drivers::AutopilotLink& autopilot, drivers::GimbalLink& gimbal)
    : autopilot_(autopilot, now_ns_),
      gimbal_(gimbal, now_ns_),
      snapshots_(in_flight_, now_ns_),
      command_source_(commands_) {}

control::LoopPorts LockstepPorts::ports() {
  return control::LoopPorts{&snapshots_, &command_source_, &autopilot_, &gimbal_, true};
}

bool LockstepPorts::Autopilot::push_mode_request(const drivers::ModeRequest& r) noexcept {
  link.request_mode(r, now_ns);
  return true;
}

bool LockstepPorts::Autopilot::latest_telemetry(drivers::AutopilotTelemetry& out) noexcept {
  out = link.telemetry(now_ns);
  return true;
}

bool LockstepPorts::Gimbal::latest_state(drivers::GimbalState& out) noexcept {
  out = link.state(now_ns);
  return true;
}

// Those published by now reach the loop; it takes the newest (as from iceoryx's queue).
bool LockstepPorts::Snapshots::take_latest(ipc::LocalizationSnapshot& out) {
  fresh = false;
  while (!in_flight.empty() && in_flight.front().publish_t_ns <= now_ns) {
    last = in_flight.front();
    in_flight.pop_front();
    fresh = true;
    have = true;
  }
  if (fresh) {
    out = last;
  }
  return fresh;
}

bool LockstepPorts::Commands::take(ipc::OperatorCommand& out) {
  if (queue.empty()) {
    return false;
  }
  out = queue.front();
  queue.pop_front();
  return true;
}

}  // namespace homeward::hil
