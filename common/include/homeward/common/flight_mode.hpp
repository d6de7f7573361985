#pragma once
// The autopilot's flight modes as homeward names them, one enum for the driver that decodes
// them, the control loop that judges them and the messages that carry them to perception and
// the logs. Two meanings are kept apart on purpose:
//   - the autopilot's own position hold (kLoiter: ArduPilot LOITER, PX4 AUTO.LOITER) is not
//     homeward's vision hover (the control state HOLD, flown in kOffboard);
//   - the pilot's modes (kStabilize, kAltitude, kPosition, kAcro: what a pilot selects on the
//     RC switch) are a set, of which homeward requests exactly one on release: kAltitude, the
//     one that flies without GPS on both firmwares.

#include <cstdint>

namespace homeward {

enum class FlightMode : uint8_t {
  kUnknown = 0,  // no HEARTBEAT decoded yet
  kStabilize,    // ArduPilot STABILIZE; PX4 MANUAL, STABILIZED
  kAltitude,     // ArduPilot ALT_HOLD; PX4 ALTCTL
  kPosition,     // ArduPilot POSHOLD; PX4 POSCTL
  kAcro,         // ArduPilot ACRO; PX4 ACRO
  kMission,      // the GPS waypoint mission: ArduPilot AUTO, PX4 AUTO.MISSION
  kOffboard,     // following homeward's setpoints: ArduPilot GUIDED_NOGPS, PX4 OFFBOARD
  kLoiter,       // the autopilot's own position hold: ArduPilot LOITER, PX4 AUTO.LOITER
  kLand,
  kReturnToLaunch,
  kOther,  // a mode the autopilot reports that homeward has no name for (GUIDED, CIRCLE...)
};

/// A mode a pilot flies the vehicle in from the RC sticks.
constexpr bool is_pilot_mode(FlightMode m) {
  return m == FlightMode::kStabilize || m == FlightMode::kAltitude || m == FlightMode::kPosition ||
         m == FlightMode::kAcro;
}

/// The mode's name in logs, reports and the ground station ("ALTITUDE", "LOITER").
const char* to_string(FlightMode mode);

}  // namespace homeward
