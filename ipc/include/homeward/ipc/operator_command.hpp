#pragma once
// Ground station (or the mission runner's scripted operator) to control and perception.

#include <cstdint>

namespace homeward::ipc {

enum class CommandType : uint8_t {
  kNone = 0,
  kLearn,           // start building the map along the flown route
  kReturn,          // fly the learned route back to its start
  kHold,            // hover in place
  kResume,          // leave HOLD and carry on with the phase that was interrupted
  kReleaseToPilot,  // give control back to the pilot (MANUAL)
  kTakeAuthority,   // take control from the autopilot's own modes
  kStartMission,    // start the GPS waypoint mission uploaded to the autopilot
};

/// What control made of a command, numerically MAV_RESULT (common.xml): ACCEPTED, or
/// TEMPORARILY_REJECTED (valid, not now: a mode switch in flight), or DENIED (not in this state).
enum class CommandVerdict : uint8_t { kAccepted = 0, kTemporarilyRejected = 1, kDenied = 2 };

struct OperatorCommand {
  static constexpr uint16_t kVersion = 1;

  uint16_t version = kVersion;
  CommandType type = CommandType::kNone;
  uint8_t source = 0;  // 0 ground station, 1 mission runner, 2 test
  uint32_t sequence = 0;
  int64_t t_ns = 0;
  double params[4] = {0.0, 0.0, 0.0, 0.0};
};

}  // namespace homeward::ipc
