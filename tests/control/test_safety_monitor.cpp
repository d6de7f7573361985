// The safety monitor, rule by rule, with every timeout at exactly its threshold and one
// nanosecond past it.

#include <gtest/gtest.h>

#include "homeward/common/clock.hpp"
#include "homeward/control_rt/safety_monitor.hpp"

namespace homeward::control {
namespace {

constexpr int64_t kT0 = 100 * kNsPerSecond;

// Everything fresh and good at now = kT0.
SafetyInputs healthy() {
  SafetyInputs in;
  in.now_ns = kT0;
  in.vision_required = true;
  in.snapshot_seen = true;
  in.snapshot_ns = kT0;
  in.localization_good = true;
  in.localization_good_ns = kT0;
  in.autopilot_seen = true;
  in.autopilot_ns = kT0;
  in.attitude_seen = true;
  in.attitude_ns = kT0;
  in.gimbal_seen = true;
  in.gimbal_ns = kT0;
  in.gimbal_status_seen = true;
  in.gimbal_status_ns = kT0;
  in.operator_seen = true;
  in.operator_ns = kT0;
  return in;
}

struct Row {
  const char* name;
  void (*mutate)(SafetyInputs&);
  Action action;
  Cause cause;
  uint32_t flags;  // the whole flag word (every input the row does not make stale is fresh)
};

class SafetyTable : public ::testing::TestWithParam<Row> {};

TEST_P(SafetyTable, Verdict) {
  const Row& row = GetParam();
  SafetyMonitor m{SafetyConfig{}};
  SafetyInputs in = healthy();
  row.mutate(in);
  const SafetyVerdict v = m.evaluate(in);
  EXPECT_EQ(static_cast<int>(v.action), static_cast<int>(row.action)) << row.name;
  EXPECT_EQ(v.cause, row.cause) << row.name << ": " << to_string(v.cause);
  EXPECT_EQ(v.flags, row.flags) << row.name << ": the whole flag word, every other input fresh";
}

// Defaults: snapshot hold 0.5 s, manual 2 s; localization hold 0.6 s, manual 2 s; autopilot
// 1.5 s; attitude 0.3 s; gimbal 3 s; operator 5 s; acknowledgement 4.5 s.
INSTANTIATE_TEST_SUITE_P(Rules, SafetyTable,
                         ::
                             testing::
                                 Values(
                                     Row{"all healthy", [](SafetyInputs&) {}, Action::kContinue,
                                         Cause::kNone, 0},
                                     Row{"snapshot exactly 0.5 s old",
                                         [](SafetyInputs& in) {
                                           in.now_ns += 500 * kNsPerMs;
                                           in.autopilot_ns = in.gimbal_ns = in.attitude_ns =
                                               in.gimbal_status_ns = in.operator_ns = in.now_ns;
                                           in.localization_good_ns = in.now_ns;
                                         },
                                         Action::kContinue, Cause::kNone, 0},
                                     Row{"snapshot 0.5 s + 1 ns old",
                                         [](SafetyInputs& in) {
                                           in.now_ns += 500 * kNsPerMs + 1;
                                           in.autopilot_ns = in.gimbal_ns = in.attitude_ns =
                                               in.gimbal_status_ns = in.operator_ns = in.now_ns;
                                           in.localization_good_ns = in.now_ns;
                                         },
                                         Action::kHold, Cause::kSnapshotStale, kFlagSnapshotStale},
                                     Row{"snapshot exactly 2 s old",
                                         [](SafetyInputs& in) {
                                           in.now_ns += 2 * kNsPerSecond;
                                           in.autopilot_ns = in.gimbal_ns = in.attitude_ns =
                                               in.gimbal_status_ns = in.operator_ns = in.now_ns;
                                           in.localization_good_ns = in.now_ns;
                                         },
                                         Action::kHold, Cause::kSnapshotStale, kFlagSnapshotStale},
                                     Row{"snapshot 2 s + 1 ns old",
                                         [](SafetyInputs& in) {
                                           in.now_ns += 2 * kNsPerSecond + 1;
                                           in.autopilot_ns = in.gimbal_ns = in.attitude_ns =
                                               in.gimbal_status_ns = in.operator_ns = in.now_ns;
                                           in.localization_good_ns = in.now_ns;
                                         },
                                         Action::kManual, Cause::kSnapshotLost,
                                         kFlagSnapshotStale | kFlagSnapshotLost},
                                     Row{"stale because the newest was NaN",
                                         [](SafetyInputs& in) {
                                           in.now_ns += 600 * kNsPerMs;
                                           in.autopilot_ns = in.gimbal_ns = in.attitude_ns =
                                               in.gimbal_status_ns = in.operator_ns = in.now_ns;
                                           in.localization_good_ns = in.now_ns;
                                           in.snapshot_invalid = true;
                                         },
                                         Action::kHold, Cause::kSnapshotInvalid,
                                         kFlagSnapshotStale | kFlagSnapshotInvalid},
                                     Row{"stale because the newest jumped",
                                         [](SafetyInputs& in) {
                                           in.now_ns += 600 * kNsPerMs;
                                           in.autopilot_ns = in.gimbal_ns = in.attitude_ns =
                                               in.gimbal_status_ns = in.operator_ns = in.now_ns;
                                           in.localization_good_ns = in.now_ns;
                                           in.snapshot_jump = true;
                                         },
                                         Action::kHold, Cause::kSnapshotJump,
                                         kFlagSnapshotStale | kFlagSnapshotJump},
                                     Row{"weak localization for exactly 0.6 s",
                                         [](SafetyInputs& in) {
                                           in.localization_good = false;
                                           in.localization_good_ns = kT0 - 600 * kNsPerMs;
                                         },
                                         Action::kContinue, Cause::kNone, 0},
                                     Row{"weak localization for 0.6 s + 1 ns",
                                         [](SafetyInputs& in) {
                                           in.localization_good = false;
                                           in.localization_good_ns = kT0 - 600 * kNsPerMs - 1;
                                         },
                                         Action::kHold, Cause::kLocalizationWeak,
                                         kFlagLocalizationWeak},
                                     Row{"not localized for exactly 2 s",
                                         [](SafetyInputs& in) {
                                           in.localization_good = false;
                                           in.localization_good_ns = kT0 - 2 * kNsPerSecond;
                                         },
                                         Action::kHold, Cause::kLocalizationWeak,
                                         kFlagLocalizationWeak},
                                     Row{"not localized for 2 s + 1 ns",
                                         [](SafetyInputs& in) {
                                           in.localization_good = false;
                                           in.localization_good_ns = kT0 - 2 * kNsPerSecond - 1;
                                         },
                                         Action::kManual, Cause::kLocalizationLost,
                                         kFlagLocalizationWeak | kFlagLocalizationLost},
                                     Row{"autopilot heartbeat exactly 1.5 s old",
                                         [](SafetyInputs& in) {
                                           in.autopilot_ns = kT0 - 1500 * kNsPerMs;
                                         },
                                         Action::kContinue, Cause::kNone, 0},
                                     Row{"autopilot heartbeat 1.5 s + 1 ns old",
                                         [](SafetyInputs& in) {
                                           in.autopilot_ns = kT0 - 1500 * kNsPerMs - 1;
                                         },
                                         Action::kManual, Cause::kAutopilotLinkLost,
                                         kFlagAutopilotLost},
                                     Row{"autopilot attitude exactly 0.3 s old",
                                         [](SafetyInputs& in) {
                                           in.attitude_ns = kT0 - 300 * kNsPerMs;
                                         },
                                         Action::kContinue, Cause::kNone, 0},
                                     Row{"autopilot attitude 0.3 s + 1 ns old, heartbeats current",
                                         [](SafetyInputs& in) {
                                           in.attitude_ns = kT0 - 300 * kNsPerMs - 1;
                                         },
                                         Action::kManual, Cause::kAttitudeLost, kFlagAttitudeStale},
                                     Row{"learn-phase snapshots for exactly the bound (4.5 + 2 s)",
                                         [](SafetyInputs& in) {
                                           in.learn_snapshots = true;
                                           in.vision_since_ns = kT0 - 6500 * kNsPerMs;
                                         },
                                         Action::kContinue, Cause::kNone, kFlagLearnSnapshots},
                                     Row{"learn-phase snapshots past the bound",
                                         [](SafetyInputs& in) {
                                           in.learn_snapshots = true;
                                           in.vision_since_ns = kT0 - 6500 * kNsPerMs - 1;
                                         },
                                         Action::kManual, Cause::kPerceptionNotLocalizing,
                                         kFlagLearnSnapshots},
                                     Row{"gimbal NodeStatus exactly 3 s old",
                                         [](SafetyInputs& in) {
                                           in.gimbal_ns = kT0 - 3 * kNsPerSecond;
                                         },
                                         Action::kContinue, Cause::kNone, 0},
                                     Row{"gimbal NodeStatus 3 s + 1 ns old",
                                         [](SafetyInputs& in) {
                                           in.gimbal_ns = kT0 - 3 * kNsPerSecond - 1;
                                         },
                                         Action::kHold, Cause::kGimbalOffline, kFlagGimbalOffline},
                                     Row{"gimbal attitude Status exactly 0.5 s old",
                                         [](SafetyInputs& in) {
                                           in.gimbal_status_ns = kT0 - 500 * kNsPerMs;
                                         },
                                         Action::kContinue, Cause::kNone, 0},
                                     Row{"gimbal attitude Status 0.5 s + 1 ns old, NodeStatus "
                                         "alive",
                                         [](SafetyInputs& in) {
                                           in.gimbal_status_ns = kT0 - 500 * kNsPerMs - 1;
                                         },
                                         Action::kHold, Cause::kGimbalStatusStale,
                                         kFlagGimbalStatusStale},
                                     Row{"operator link 5 s + 1 ns old: flagged, the return goes "
                                         "on",
                                         [](SafetyInputs& in) {
                                           in.operator_ns = kT0 - 5 * kNsPerSecond - 1;
                                         },
                                         Action::kContinue, Cause::kNone, kFlagOperatorLost},
                                     Row{"mode switch unacknowledged for exactly 4.5 s",
                                         [](SafetyInputs& in) {
                                           in.mode_pending = true;
                                           in.mode_sent_ns = kT0 - 4500 * kNsPerMs;
                                         },
                                         Action::kContinue, Cause::kNone, 0},
                                     Row{"mode switch unacknowledged for 4.5 s + 1 ns",
                                         [](SafetyInputs& in) {
                                           in.mode_pending = true;
                                           in.mode_sent_ns = kT0 - 4500 * kNsPerMs - 1;
                                         },
                                         Action::kManual, Cause::kModeRejected, kFlagModeRejected},
                                     Row{"mode switch rejected",
                                         [](SafetyInputs& in) { in.mode_rejected = true; },
                                         Action::kManual, Cause::kModeRejected, kFlagModeRejected},
                                     Row{"MANUAL beats HOLD",
                                         [](SafetyInputs& in) {
                                           in.gimbal_ns = 0;
                                           in.autopilot_ns = kT0 - 2 * kNsPerSecond;
                                         },
                                         Action::kManual, Cause::kAutopilotLinkLost,
                                         kFlagAutopilotLost | kFlagGimbalOffline},
                                     Row{"ATTITUDE below its requested rate (a lossy radio): "
                                         "flagged only",
                                         [](SafetyInputs& in) { in.telemetry_missing = 1u << 0; },
                                         Action::kContinue, Cause::kNone, kFlagTelemetryMissing},
                                     Row{"VFR_HUD below its rate: flagged, the return goes on",
                                         [](SafetyInputs& in) { in.telemetry_missing = 1u << 4; },
                                         Action::kContinue, Cause::kNone, kFlagTelemetryMissing},
                                     Row{"ATTITUDE missing in the learn phase: flagged only",
                                         [](SafetyInputs& in) {
                                           in.vision_required = false;
                                           in.telemetry_missing = 1u << 0;
                                         },
                                         Action::kContinue, Cause::kNone, kFlagTelemetryMissing},
                                     Row{"learn phase: flags only, no action",
                                         [](SafetyInputs& in) {
                                           in.vision_required = false;
                                           in.snapshot_ns = 0;
                                           in.autopilot_ns = 0;
                                         },
                                         Action::kContinue, Cause::kNone, kFlagAutopilotLost}),
                         [](const ::testing::TestParamInfo<Row>& row_info) {
                           return "Rule" + std::to_string(row_info.index);
                         });

TEST(SafetyMonitor, GimbalOfflineCanBeConfiguredToContinue) {
  SafetyConfig c;
  c.gimbal_offline_action = "continue";
  SafetyMonitor m(c);
  SafetyInputs in = healthy();
  in.gimbal_seen = false;
  const auto v = m.evaluate(in);
  EXPECT_EQ(v.action, Action::kContinue);
  EXPECT_NE(v.flags & kFlagGimbalOffline, 0u);
}

}  // namespace
}  // namespace homeward::control
