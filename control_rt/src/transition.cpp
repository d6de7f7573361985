#include "homeward/control_rt/transition.hpp"

namespace homeward::control {

const char* to_string(Cause cause) {
  switch (cause) {
    case Cause::kNone:
      return "none";
    case Cause::kOperatorLearn:
      return "operator: learn";
    case Cause::kOperatorReturn:
      return "operator: return";
    case Cause::kOperatorHold:
      return "operator: hold";
    case Cause::kOperatorResume:
      return "operator: resume";
    case Cause::kOperatorRelease:
      return "operator: release to pilot";
    case Cause::kOperatorTakeAuthority:
      return "operator: take authority";
    case Cause::kGpsLost:
      return "GPS lost";
    case Cause::kArrivedHome:
      return "arrived at the start of the route";
    case Cause::kSnapshotStale:
      return "localization snapshot stale";
    case Cause::kSnapshotLost:
      return "localization snapshots lost";
    case Cause::kSnapshotInvalid:
      return "localization snapshot invalid (NaN/Inf)";
    case Cause::kSnapshotJump:
      return "localization jumped";
    case Cause::kLocalizationWeak:
      return "localization weak (inliers/covariance)";
    case Cause::kLocalizationLost:
      return "localization lost";
    case Cause::kLocalizationRecovered:
      return "localization recovered";
    case Cause::kAutopilotLinkLost:
      return "autopilot link lost";
    case Cause::kGimbalOffline:
      return "gimbal offline";
    case Cause::kModeRejected:
      return "autopilot did not accept the mode switch";
    case Cause::kOperatorLinkLost:
      return "operator link lost";
    case Cause::kPilotTakeover:
      return "pilot takeover (the autopilot left the mode homeward requested)";
    case Cause::kGimbalStatusStale:
      return "gimbal attitude status stale";
    case Cause::kAutopilotFailsafe:
      return "autopilot failsafe (the autopilot switched to LAND or RTL itself)";
    case Cause::kAttitudeLost:
      return "autopilot attitude lost";
    case Cause::kPerceptionNotLocalizing:
      return "perception did not start localizing";
  }
  return "?";
}

}  // namespace homeward::control
