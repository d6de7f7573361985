#pragma once
// The states of DESIGN.md's safety model and the causes of moving between them: what the
// operator sees in the log, one line per transition.

#include <cstdint>

#include "homeward/ipc/control_status.hpp"

namespace homeward::control {

using State = ipc::ControlState;

enum class Cause : uint16_t {
  kNone = 0,
  kOperatorLearn,
  kOperatorReturn,
  kOperatorHold,
  kOperatorResume,
  kOperatorRelease,
  kOperatorTakeAuthority,
  kGpsLost,
  kArrivedHome,
  kSnapshotStale,
  kSnapshotLost,
  kSnapshotInvalid,   // NaN or Inf in the snapshot
  kSnapshotJump,      // T_leaf_trunk moved more than physically possible
  kLocalizationWeak,  // too few inliers or too large a covariance: HOLD while it may recover
  kLocalizationLost,
  kLocalizationRecovered,
  kAutopilotLinkLost,
  kGimbalOffline,
  kModeRejected,  // the autopilot refused or never acknowledged a mode switch
  kOperatorLinkLost,
  kPilotTakeover,      // a flight mode homeward did not request: the pilot's RC switch
  kAutopilotFailsafe,  // the autopilot switched to LAND or RTL itself
  kGimbalStatusStale,  // the gimbal's attitude Status stopped while its NodeStatus goes on
};

using ipc::to_string;  // a state's name (ipc/control_status.hpp): the one the ground station shows
const char* to_string(Cause cause);

struct Transition {
  int64_t t_ns = 0;
  State from = State::kIdle;
  State to = State::kIdle;
  Cause cause = Cause::kNone;
};

}  // namespace homeward::control
