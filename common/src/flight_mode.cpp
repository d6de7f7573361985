#include "homeward/common/flight_mode.hpp"

namespace homeward {

const char* to_string(FlightMode mode) {
  switch (mode) {
    case FlightMode::kStabilize:
      return "STABILIZE";
    case FlightMode::kAltitude:
      return "ALTITUDE";
    case FlightMode::kPosition:
      return "POSITION";
    case FlightMode::kAcro:
      return "ACRO";
    case FlightMode::kMission:
      return "MISSION";
    case FlightMode::kOffboard:
      return "OFFBOARD";
    case FlightMode::kLoiter:
      return "LOITER";
    case FlightMode::kLand:
      return "LAND";
    case FlightMode::kReturnToLaunch:
      return "RTL";
    case FlightMode::kOther:
      return "OTHER";
    case FlightMode::kUnknown:
      break;
  }
  return "UNKNOWN";
}

}  // namespace homeward
