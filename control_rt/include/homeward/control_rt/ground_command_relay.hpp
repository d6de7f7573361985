#pragma once
// The ground link's commands on their way to the loop: each command the operator sent, then a
// kNone command (a ground heartbeat) whenever the link was heard since the last call, which
// feeds the loop's operator-link watchdog (ControlInputs::operator_heard_ns). homeward-control's
// helper thread publishes them on iceoryx; the lockstep bench queues them for its loop body: one
// rule for both.

#include <cstdint>

#include "homeward/control_rt/ground_link.hpp"
#include "homeward/ipc/operator_command.hpp"

namespace homeward::control {

/// heard_ns: when the link was last heard, as of the last call (updated here).
template <class Sink>
void relay_ground_commands(GroundLink& ground, int64_t now_ns, int64_t& heard_ns, Sink&& sink) {
  ipc::OperatorCommand c;
  while (ground.take_command(c)) {
    sink(c);
  }
  if (ground.stats().last_heard_ns != heard_ns) {
    heard_ns = ground.stats().last_heard_ns;
    ipc::OperatorCommand heartbeat;
    heartbeat.type = ipc::CommandType::kNone;
    heartbeat.t_ns = now_ns;
    sink(heartbeat);
  }
}

}  // namespace homeward::control
