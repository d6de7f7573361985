#pragma once
// MAVLink enums and constants homeward uses (common.xml, minimal.xml).

#include <cstdint>

namespace homeward::drivers::mavlink {

// MAV_COMPONENT
constexpr uint8_t kCompAutopilot = 1;
constexpr uint8_t kCompGimbal = 154;
constexpr uint8_t kCompOnboardComputer = 191;
constexpr uint8_t kCompMissionPlanner = 190;

// MAV_TYPE, MAV_AUTOPILOT
constexpr uint8_t kMavTypeQuadrotor = 2;
constexpr uint8_t kMavTypeGcs = 6;
constexpr uint8_t kMavTypeOnboardController = 18;
constexpr uint8_t kMavTypeGimbal = 26;
constexpr uint8_t kMavAutopilotGeneric = 0;
constexpr uint8_t kMavAutopilotArdupilotmega = 3;
constexpr uint8_t kMavAutopilotInvalid = 8;
constexpr uint8_t kMavAutopilotPx4 = 12;

// MAV_MODE_FLAG
constexpr uint8_t kModeFlagCustomModeEnabled = 1;
constexpr uint8_t kModeFlagSafetyArmed = 128;

// MAV_STATE
constexpr uint8_t kMavStateStandby = 3;
constexpr uint8_t kMavStateActive = 4;
constexpr uint8_t kMavStateCritical = 5;
constexpr uint8_t kMavStateEmergency = 6;

// MAV_CMD
constexpr uint16_t kCmdNavWaypoint = 16;
constexpr uint16_t kCmdNavReturnToLaunch = 20;
constexpr uint16_t kCmdNavLand = 21;
constexpr uint16_t kCmdNavTakeoff = 22;
constexpr uint16_t kCmdDoSetMode = 176;
constexpr uint16_t kCmdMissionStart = 300;
constexpr uint16_t kCmdComponentArmDisarm = 400;
constexpr uint16_t kCmdSetMessageInterval = 511;
constexpr uint16_t kCmdRequestMessage = 512;

// MAV_RESULT
constexpr uint8_t kResultAccepted = 0;
constexpr uint8_t kResultTemporarilyRejected = 1;
constexpr uint8_t kResultDenied = 2;
constexpr uint8_t kResultUnsupported = 3;
constexpr uint8_t kResultFailed = 4;

// SET_ATTITUDE_TARGET type_mask (ATTITUDE_TARGET_TYPEMASK)
constexpr uint8_t kAttBodyRollRateIgnore = 1;
constexpr uint8_t kAttBodyPitchRateIgnore = 2;
constexpr uint8_t kAttBodyYawRateIgnore = 4;
constexpr uint8_t kAttThrustBodySet = 32;
constexpr uint8_t kAttThrottleIgnore = 64;
constexpr uint8_t kAttAttitudeIgnore = 128;

// GIMBAL_DEVICE_FLAGS
constexpr uint16_t kGimbalRetract = 1;
constexpr uint16_t kGimbalNeutral = 2;
constexpr uint16_t kGimbalRollLock = 4;
constexpr uint16_t kGimbalPitchLock = 8;
constexpr uint16_t kGimbalYawLock = 16;

// GPS_FIX_TYPE
constexpr uint8_t kGpsFixNone = 1;
constexpr uint8_t kGpsFix3d = 3;

// MAV_FRAME, MAV_MISSION_RESULT, MAV_MISSION_TYPE, MAV_SEVERITY
constexpr uint8_t kFrameGlobalRelativeAltInt = 6;
constexpr uint8_t kFrameLocalNed = 1;
constexpr uint8_t kFrameMission = 2;  // items without a position (DO_ commands)
constexpr uint8_t kMissionAccepted = 0;
constexpr uint8_t kMissionError = 1;
constexpr uint8_t kMissionInvalidSequence = 13;
constexpr uint8_t kMissionTypeMission = 0;
constexpr uint8_t kSeverityCritical = 2;
constexpr uint8_t kSeverityWarning = 4;
constexpr uint8_t kSeverityInfo = 6;

}  // namespace homeward::drivers::mavlink
