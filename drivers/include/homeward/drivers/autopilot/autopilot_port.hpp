#pragma once
// The control loop's side of the autopilot: what ControlLoopBody calls each cycle. The
// deployed implementation is AutopilotDriver (its I/O thread on the serial line); the lockstep
// bench's drives the same AutopilotLink on simulated time (hil/lockstep_ports.hpp), so that
// both run one loop body. Implementations are wait-free and allocation-free.

#include "homeward/drivers/autopilot/autopilot_types.hpp"

namespace homeward::drivers {

class AutopilotPort {
 public:
  virtual ~AutopilotPort() = default;
  /// The newest setpoint to stream (a later one supersedes one not yet sent).
  virtual void push_setpoint(const AttitudeSetpoint& sp) noexcept = 0;
  /// A mode request; false when the request queue is full.
  virtual bool push_mode_request(const ModeRequest& r) noexcept = 0;
  /// The newest telemetry; false when none has arrived since the last call.
  virtual bool latest_telemetry(AutopilotTelemetry& out) noexcept = 0;
  /// The outcome of a mode request, once each.
  virtual bool take_mode_result(ModeResult& out) noexcept = 0;
};

}  // namespace homeward::drivers
