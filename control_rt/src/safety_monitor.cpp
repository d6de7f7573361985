#include "homeward/control_rt/safety_monitor.hpp"

#include "homeward/common/clock.hpp"

namespace homeward::control {

void SafetyConfig::read(const ConfigNode& n) {
  n.read("snapshot_hold_s", snapshot_hold_s);
  n.read("snapshot_manual_s", snapshot_manual_s);
  n.read("localization_hold_s", localization_hold_s);
  n.read("localization_manual_s", localization_manual_s);
  n.read("min_inliers", min_inliers);
  n.read("max_position_sigma_m", max_position_sigma_m);
  n.read("max_jump_m", max_jump_m);
  n.read("autopilot_timeout_s", autopilot_timeout_s);
  n.read("gimbal_timeout_s", gimbal_timeout_s);
  n.read("gimbal_offline_action", gimbal_offline_action);
  n.read("gimbal_status_timeout_s", gimbal_status_timeout_s);
  n.read("operator_timeout_s", operator_timeout_s);
  n.read("ack_timeout_s", ack_timeout_s);
  n.read("attitude_timeout_s", attitude_timeout_s);
}

void SafetyConfig::validate(const ConfigNode& n) const {
  n.require(snapshot_hold_s > 0.0, "snapshot_hold_s", "must be > 0");
  n.require(snapshot_manual_s > snapshot_hold_s, "snapshot_manual_s",
            "must be longer than snapshot_hold_s");
  n.require(localization_hold_s > 0.0, "localization_hold_s", "must be > 0");
  n.require(localization_manual_s > localization_hold_s, "localization_manual_s",
            "must be longer than localization_hold_s");
  n.require(max_position_sigma_m > 0.0, "max_position_sigma_m", "must be > 0");
  n.require(max_jump_m > 0.0, "max_jump_m", "must be > 0");
  n.require(autopilot_timeout_s > 0.0, "autopilot_timeout_s", "must be > 0");
  n.require(gimbal_timeout_s > 0.0, "gimbal_timeout_s", "must be > 0");
  n.require(gimbal_status_timeout_s > 0.0, "gimbal_status_timeout_s", "must be > 0");
  n.require(gimbal_offline_action == "hold" || gimbal_offline_action == "continue",
            "gimbal_offline_action", "must be hold or continue");
  n.require(operator_timeout_s > 0.0, "operator_timeout_s", "must be > 0");
  n.require(ack_timeout_s > 0.0, "ack_timeout_s", "must be > 0");
  n.require(attitude_timeout_s > 0.0 && attitude_timeout_s < autopilot_timeout_s,
            "attitude_timeout_s", "must be > 0 and shorter than autopilot_timeout_s");
}

SafetyVerdict SafetyMonitor::evaluate(const SafetyInputs& in) const {
  SafetyVerdict v;
  auto older = [&in](bool seen, int64_t t, double limit_s) {
    return !seen || in.now_ns - t > seconds_to_ns(limit_s);
  };
  // Escalate: a MANUAL cause beats a HOLD cause; the first cause found at a level is reported.
  auto raise = [&v](Action a, Cause c) {
    if (static_cast<int>(a) > static_cast<int>(v.action)) {
      v.action = a;
      v.cause = c;
    }
  };

  if (older(in.autopilot_seen, in.autopilot_ns, config_.autopilot_timeout_s)) {
    v.flags |= kFlagAutopilotLost;
  }
  if (older(in.operator_seen, in.operator_ns, config_.operator_timeout_s)) {
    v.flags |= kFlagOperatorLost;
  }
  if (older(in.gimbal_seen, in.gimbal_ns, config_.gimbal_timeout_s)) {
    v.flags |= kFlagGimbalOffline;
  }
  if (older(in.gimbal_status_seen, in.gimbal_status_ns, config_.gimbal_status_timeout_s)) {
    v.flags |= kFlagGimbalStatusStale;
  }
  if (older(in.attitude_seen, in.attitude_ns, config_.attitude_timeout_s)) {
    v.flags |= kFlagAttitudeStale;
  }
  if (in.snapshot_invalid) {
    v.flags |= kFlagSnapshotInvalid;
  }
  if (in.snapshot_jump) {
    v.flags |= kFlagSnapshotJump;
  }
  if (in.mode_rejected ||
      (in.mode_pending && in.now_ns - in.mode_sent_ns > seconds_to_ns(config_.ack_timeout_s))) {
    v.flags |= kFlagModeRejected;
  }

  // A message below its requested rate is flagged (and told to the ground), not acted on: on
  // a lossy radio ATTITUDE falls below half its rate long before the link is lost, and the
  // link-loss rule (any valid frame keeps it alive) is the one that must decide (the
  // serial_loss row flew into HOLD against SITL when this raised one).
  if (in.telemetry_missing != 0) {
    v.flags |= kFlagTelemetryMissing;
  }

  if (!in.vision_required) {
    return v;  // IDLE, LEARN, MANUAL: the autopilot or the pilot flies; flags only
  }
  if ((v.flags & kFlagAutopilotLost) != 0) {
    raise(Action::kManual, Cause::kAutopilotLinkLost);
  }
  if ((v.flags & kFlagModeRejected) != 0) {
    raise(Action::kManual, Cause::kModeRejected);
  }
  if ((v.flags & kFlagAttitudeStale) != 0) {
    raise(Action::kManual, Cause::kAttitudeLost);
  }
  if (in.learn_snapshots) {
    v.flags |= kFlagLearnSnapshots;
    if (in.now_ns - in.vision_since_ns > seconds_to_ns(config_.learn_snapshot_limit_s())) {
      raise(Action::kManual, Cause::kPerceptionNotLocalizing);
    }
  }
  const bool lost = older(in.snapshot_seen, in.snapshot_ns, config_.snapshot_manual_s);
  const bool stale = older(in.snapshot_seen, in.snapshot_ns, config_.snapshot_hold_s);
  if (lost) {
    v.flags |= kFlagSnapshotLost | kFlagSnapshotStale;
    raise(Action::kManual, Cause::kSnapshotLost);
  } else if (stale) {
    v.flags |= kFlagSnapshotStale;
    raise(Action::kHold, in.snapshot_invalid ? Cause::kSnapshotInvalid
                         : in.snapshot_jump  ? Cause::kSnapshotJump
                                             : Cause::kSnapshotStale);
  }
  if (!in.localization_good) {
    if (older(in.snapshot_seen, in.localization_good_ns, config_.localization_manual_s)) {
      v.flags |= kFlagLocalizationLost | kFlagLocalizationWeak;
      raise(Action::kManual, Cause::kLocalizationLost);
    } else if (older(in.snapshot_seen, in.localization_good_ns, config_.localization_hold_s)) {
      v.flags |= kFlagLocalizationWeak;
      raise(Action::kHold, Cause::kLocalizationWeak);
    }
  }
  if ((v.flags & kFlagGimbalOffline) != 0 && hold_on_gimbal_offline_) {
    raise(Action::kHold, Cause::kGimbalOffline);
  } else if ((v.flags & kFlagGimbalStatusStale) != 0 && hold_on_gimbal_offline_) {
    raise(Action::kHold, Cause::kGimbalStatusStale);
  }
  return v;
}

}  // namespace homeward::control
