#pragma once
// The ground link's MAVLink vocabulary, shared by homeward-control (the companion) and
// homeward-gcs (the operator). Standard messages wherever one fits:
//
//   companion -> ground
//     HEARTBEAT          1 Hz; type ONBOARD_CONTROLLER, custom_mode = homeward's state
//                        (ipc::ControlState), system_status ACTIVE, or CRITICAL in HOLD/MANUAL
//     NAMED_VALUE_FLOAT  the status at status_rate_hz, one value each (names below)
//     STATUSTEXT         one line per state change with its cause; warnings about the link
//     COMMAND_ACK        for every command, with control's verdict: ACCEPTED, DENIED (not in
//                        this state), TEMPORARILY_REJECTED (a mode switch in flight),
//                        UNSUPPORTED, or FAILED (control gave no verdict within a second)
//   ground -> companion (COMMAND_LONG to component 191)
//     MAV_CMD_NAV_RETURN_TO_LAUNCH (20)           return along the learned route
//     MAV_CMD_DO_PAUSE_CONTINUE (193)  param1 0   hold;   param1 1: resume
//     MAV_CMD_NAV_GUIDED_ENABLE (92)   param1 1   take authority from the autopilot's modes;
//                                      param1 0   release to the pilot
//     MAV_CMD_MISSION_START (300)                 start the GPS waypoint mission
//     MAV_CMD_USER_1 (31010)           param1 1   learn (no standard command means "learn")
//     HEARTBEAT (type GCS)                        the operator is there (the link watchdog)
//   waypoint mission, ground -> companion -> autopilot: the MAVLink mission protocol
//     (MISSION_COUNT, MISSION_REQUEST_INT, MISSION_ITEM_INT, MISSION_ACK; mission_protocol.hpp)
//     on the ground link, then again on the autopilot's serial link; the companion acks the
//     ground's upload when it has it whole, and reports the autopilot's verdict as STATUSTEXT
//     "mission: autopilot accepted N items" or "mission: autopilot refused it: REASON"
//
// Every frame is signed (MAVLink 2 signing, a 32-byte shared secret from a key file); the
// companion drops unsigned, badly signed and replayed frames and counts them. The two
// directions sign with distinct link ids, and the companion ignores frames that carry its own
// system id (its own frames played back must never look like the operator).

#include <cstdint>

namespace homeward::drivers::mavlink::ground {

constexpr uint8_t kGroundLinkId = 0;     // ground -> companion signatures
constexpr uint8_t kCompanionLinkId = 1;  // companion -> ground signatures

constexpr uint16_t kCmdReturnToLaunch = 20;
constexpr uint16_t kCmdGuidedEnable = 92;
constexpr uint16_t kCmdPauseContinue = 193;
constexpr uint16_t kCmdMissionStart = 300;
constexpr uint16_t kCmdUser1 = 31010;
constexpr float kUser1Learn = 1.0f;

constexpr uint8_t kMavStateActive = 4;
constexpr uint8_t kMavStateCritical = 5;

// NAMED_VALUE_FLOAT names (at most 10 characters).
constexpr const char* kPhase = "hw_phase";      // 0 idle, 1 learn, 2 return (ipc::Phase)
constexpr const char* kLocalized = "hw_loc";    // 1 when the last keyframe localized
constexpr const char* kInliers = "hw_inl";      // localization inliers of the last keyframe
constexpr const char* kCrossTrack = "hw_xtrk";  // metres
constexpr const char* kHomeDist = "hw_home";    // metres along the route to home
constexpr const char* kFlags = "hw_flags";      // the safety monitor's flags (exact below 2^24)
constexpr const char* kSnapAge = "hw_snapms";   // the snapshot's age at control, ms
constexpr const char* kRejected = "hw_rej";     // ground frames rejected (unsigned, bad, replay)
constexpr const char* kLinkRx = "hw_rx";        // ground frames accepted in the last second

// The companion's STATUSTEXT after relaying a waypoint mission: "<accepted> N items" or
// "<refused> REASON"; the ground's tools wait for one of them.
constexpr const char* kMissionAcceptedText = "mission: autopilot accepted";
constexpr const char* kMissionRefusedText = "mission: autopilot refused it:";
// Its STATUSTEXT once per reading of the autopilot's parameters: "<values> NAME=VALUE ...", and
// "<refused> PROBLEM" where a value makes the return unsafe.
constexpr const char* kFirmwareValuesText = "firmware: ";
constexpr const char* kFirmwareRefusedText = "start-mission refused: ";

}  // namespace homeward::drivers::mavlink::ground
