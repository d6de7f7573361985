#pragma once
// Control to the ground station and the logs: state, what was commanded, and loop health.

#include <cstdint>

#include "homeward/ipc/perception_mode.hpp"

namespace homeward::ipc {

enum class ControlState : uint8_t { kIdle = 0, kLearn, kReturn, kHold, kHomeHover, kManual };

/// The state's name as the operator reads it (logs, the ground station, the reports).
constexpr const char* to_string(ControlState state) {
  switch (state) {
    case ControlState::kIdle:
      return "IDLE";
    case ControlState::kLearn:
      return "LEARN";
    case ControlState::kReturn:
      return "RETURN";
    case ControlState::kHold:
      return "HOLD";
    case ControlState::kHomeHover:
      return "HOME_HOVER";
    case ControlState::kManual:
      return "MANUAL";
  }
  return "?";
}

/// Flying on vision: the states in which the route is followed, or hovered over, by the
/// localization chain alone (RETURN, HOME_HOVER, and a HOLD that will resume one of them). In
/// them control judges the snapshots (stale, lost, weak: HOLD, then MANUAL), and perception
/// localizes against the map instead of building it. A HOLD that resumes LEARN is the
/// autopilot's own loiter under GPS.
constexpr bool flying_on_vision(ControlState state, ControlState resume) {
  return state == ControlState::kReturn || state == ControlState::kHomeHover ||
         (state == ControlState::kHold && resume != ControlState::kLearn);
}

struct ControlStatus {
  // 2: capture_to_command_ms; 3: verdicts; 4: telemetry_missing; 7: perception_mode;
  // 8: map_storage_failed, map_vertices, map_vertices_durable; 9: command_to_wire_*;
  // 10: speed_limit
  static constexpr uint16_t kVersion = 10;
  static constexpr uint32_t kVerdicts = 4;

  /// Control's verdict on one operator command (ipc::CommandVerdict), by the command's source
  /// and sequence, so that the ground link acknowledges each with what the state machine did.
  struct Verdict {
    uint32_t sequence = 0;
    uint8_t source = 0;
    uint8_t result = 0;
    uint16_t reserved = 0;
  };

  uint16_t version = kVersion;
  ControlState state = ControlState::kIdle;
  ControlState previous_state = ControlState::kIdle;
  uint16_t last_transition_cause = 0;                      // control's TransitionCause
  ControlState resume_state = ControlState::kReturn;       // the state a HOLD goes back to
  PerceptionMode perception_mode = PerceptionMode::kIdle;  // what perception is to do
  uint32_t safety_flags = 0;                               // control's SafetyFlag bits
  int64_t t_ns = 0;
  int64_t last_transition_t_ns = 0;
  double cross_track_m = 0.0;
  double distance_to_home_m = 0.0;
  double cmd_roll_rad = 0.0;
  double cmd_pitch_rad = 0.0;
  double cmd_yaw_rate_rad_s = 0.0;
  double cmd_climb_rate_mps = 0.0;
  double cmd_gimbal_pitch_rad = 0.0;
  double cmd_gimbal_yaw_rad = 0.0;
  double snapshot_age_ms = 0.0;
  uint64_t cycles = 0;
  uint64_t deadline_misses = 0;
  uint32_t wakeup_p50_us = 0;
  uint32_t wakeup_p99_us = 0;
  uint32_t wakeup_max_us = 0;
  uint32_t compute_p99_us = 0;
  // End to end: from the capture of the newest snapshot's image to the first command computed
  // from it, ms.
  double capture_to_command_ms = 0.0;
  // The last kVerdicts verdicts: verdict i of all is at verdicts[i % kVerdicts].
  Verdict verdicts[kVerdicts] = {};
  uint32_t verdict_count = 0;
  // The autopilot's messages below their requested rate (drivers::TelemetryStream bits).
  uint8_t telemetry_missing = 0;
  /// 1 when the loop runs at SCHED_FIFO with locked memory (control's rt_granted).
  uint8_t rt_granted = 0;
  /// Perception's map (from the newest snapshot): 1 once a record could not be stored (the map
  /// goes on in memory), its vertices and how many of them are on the disk.
  uint8_t map_storage_failed = 0;
  /// What set the return's reference speed this cycle (control's SpeedLimit: the cruise, a
  /// slower learned stretch ahead, a curve, the arrival, a failing localization).
  uint8_t speed_limit = 0;
  uint32_t map_vertices = 0;
  uint32_t map_vertices_durable = 0;
  /// The autopilot driver's command to wire (the loop's setpoint to the write(2) that carries
  /// it), p50, p99 and max over the run, us; 0 where no I/O thread runs (lockstep).
  uint32_t command_to_wire_p50_us = 0;
  uint32_t command_to_wire_p99_us = 0;
  uint32_t command_to_wire_max_us = 0;
};

}  // namespace homeward::ipc
