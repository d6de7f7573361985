#pragma once
// The safety monitor: a watchdog on every input and a sanity check of the localization's
// content, turned into one verdict per control cycle (DESIGN.md, "Safety"):
//   HOLD (hover in place) while localization may recover, MANUAL (release to the pilot) when it
//   has not recovered in time or control itself cannot work.
// Pure logic: it is told the time and what arrived when; every timeout is "older than", so an
// input exactly at its threshold is still fresh.

#include <cstdint>

#include "homeward/common/config.hpp"
#include "homeward/control_rt/transition.hpp"

namespace homeward::control {

enum SafetyFlag : uint32_t {
  kFlagSnapshotStale = 1u << 0,
  kFlagSnapshotLost = 1u << 1,
  kFlagSnapshotInvalid = 1u << 2,
  kFlagSnapshotJump = 1u << 3,
  kFlagLocalizationWeak = 1u << 4,
  kFlagLocalizationLost = 1u << 5,
  kFlagAutopilotLost = 1u << 6,
  kFlagGimbalOffline = 1u << 7,
  kFlagOperatorLost = 1u << 8,
  kFlagModeRejected = 1u << 9,
  kFlagGimbalStatusStale = 1u << 10,  // NodeStatus alive, attitude Status stopped
  kFlagTelemetryMissing = 1u << 11,   // a requested autopilot message below its rate
  kFlagAttitudeStale = 1u << 12,      // ATTITUDE older than attitude_timeout_s
  kFlagLearnSnapshots = 1u << 13,     // flying on vision, perception still maps
};

struct SafetyConfig {
  double snapshot_hold_s = 0.5;        // DESIGN.md: stale > 0.5 s: hover
  double snapshot_manual_s = 2.0;      // > 2 s: release to the pilot
  double localization_hold_s = 0.6;    // dead-reckoning on VO this long is fine, then HOLD
  double localization_manual_s = 2.0;  // not localized this long: release
  uint32_t min_inliers = 15;
  double max_position_sigma_m = 1.5;  // sqrt of the largest position variance
  double max_jump_m = 2.0;            // beyond what the velocity explains
  double autopilot_timeout_s = 1.5;
  double gimbal_timeout_s = 3.0;               // DroneCAN's OFFLINE_TIMEOUT_MS
  std::string gimbal_offline_action = "hold";  // hold | continue
  // The gimbal's attitude Status (T_sensor_vehicle's joints) older than this is stale, and
  // treated as the gimbal offline (gimbal_offline_action).
  double gimbal_status_timeout_s = 0.5;
  double operator_timeout_s = 5.0;  // flagged only: the return must work without the link
  // The mode switch's own bound: longer than the driver's whole schedule (PX4's offboard
  // stream lead, a fresh HEARTBEAT held, then command_attempts tries command_retry_s apart:
  // 1.1 + 1.0 + 0.04 + 4 x 0.5 = 4.14 s on PX4, 3.04 s on ArduPilot, which needs no lead), so
  // that control never releases while the driver's last attempt
  // can still put the vehicle in the offboard mode (ControlConfig::validate checks it).
  double ack_timeout_s = 4.5;
  // ATTITUDE (50 Hz) older than this: the setpoints' heading and the follower's ENU frame are
  // unknown, and HOLD cannot work without them either: release to the pilot.
  double attitude_timeout_s = 0.3;

  void read(const ConfigNode& node);
  void validate(const ConfigNode& node) const;
  /// How long RETURN, HOLD or HOME_HOVER may fly on learn-phase snapshots (perception maps
  /// until the autopilot reports the offboard mode): the mode switch's bound, then
  /// localization's own release bound for the first placement on the route.
  double learn_snapshot_limit_s() const { return ack_timeout_s + localization_manual_s; }
};

enum class Action : uint8_t { kContinue = 0, kHold, kManual };

struct SafetyVerdict {
  uint32_t flags = 0;
  Action action = Action::kContinue;
  Cause cause = Cause::kNone;
};

/// What the monitor is told each cycle. Times are CLOCK_MONOTONIC ns; a "seen" flag of false
/// means the input never arrived.
struct SafetyInputs {
  int64_t now_ns = 0;
  bool vision_required = false;  // RETURN, HOLD and HOME_HOVER fly on the localization
  bool snapshot_seen = false;
  int64_t snapshot_ns = 0;           // arrival of the last valid snapshot
  bool snapshot_invalid = false;     // the newest snapshot had NaN/Inf
  bool snapshot_jump = false;        // the newest snapshot jumped
  bool localization_good = false;    // the newest valid snapshot is localized, strong enough
  int64_t localization_good_ns = 0;  // when it last was
  bool autopilot_seen = false;
  int64_t autopilot_ns = 0;  // last heartbeat
  bool attitude_seen = false;
  int64_t attitude_ns = 0;  // last finite ATTITUDE
  // The newest accepted snapshot is a learn-phase one while flying on vision, since
  // vision_since_ns (when the vision state was entered).
  bool learn_snapshots = false;
  int64_t vision_since_ns = 0;
  bool gimbal_seen = false;
  int64_t gimbal_ns = 0;  // last NodeStatus
  bool gimbal_status_seen = false;
  int64_t gimbal_status_ns = 0;  // last attitude Status
  bool operator_seen = false;
  int64_t operator_ns = 0;
  bool mode_pending = false;
  int64_t mode_sent_ns = 0;
  bool mode_rejected = false;
  // drivers::TelemetryStream bits below their requested rate (AutopilotTelemetry).
  uint8_t telemetry_missing = 0;
};

class SafetyMonitor {
 public:
  explicit SafetyMonitor(const SafetyConfig& config)
      : config_(config), hold_on_gimbal_offline_(config.gimbal_offline_action == "hold") {}
  SafetyVerdict evaluate(const SafetyInputs& in) const;
  const SafetyConfig& config() const { return config_; }

 private:
  SafetyConfig config_;
  bool hold_on_gimbal_offline_;  // the configured word, judged once rather than every cycle
};

}  // namespace homeward::control
