#pragma once
// The states of DESIGN.md's safety model and the causes of moving between them: what the
// operator sees in the log, one line per transition.

#include <cstdint>

#include "homeward/common/flight_mode.hpp"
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
  kPilotTakeover,            // a flight mode homeward did not request: the pilot's RC switch
  kAutopilotFailsafe,        // the autopilot switched to LAND or RTL itself
  kGimbalStatusStale,        // the gimbal's attitude Status stopped while its NodeStatus goes on
  kAttitudeLost,             // ATTITUDE older than safety.attitude_timeout_s: no heading to fly on
  kPerceptionNotLocalizing,  // the return went on on learn-phase snapshots past its bound
};

using ipc::to_string;  // a state's name (ipc/control_status.hpp): the one the ground station shows
const char* to_string(Cause cause);

struct Transition {
  int64_t t_ns = 0;
  State from = State::kIdle;
  State to = State::kIdle;
  Cause cause = Cause::kNone;
  // The mode homeward asked the autopilot for on entering `to` (kUnknown: none), so that the
  // log line says it: "LEARN -> HOLD (operator: hold), requests LOITER".
  FlightMode requested = FlightMode::kUnknown;
};

}  // namespace homeward::control
