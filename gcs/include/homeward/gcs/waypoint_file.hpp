#pragma once
// Waypoint missions as files, in the plain-text format QGroundControl and Mission Planner read
// and write ("QGC WPL 110"): a header line, then one item per line, tab- or space-separated:
//
//   INDEX CURRENT FRAME COMMAND PARAM1 PARAM2 PARAM3 PARAM4 LATITUDE LONGITUDE ALTITUDE
//   AUTOCONTINUE
//
// with latitude and longitude in degrees. Item 0 of a Mission Planner file is the home position
// (frame 0, MAV_FRAME_GLOBAL): the autopilot sets its own, so it is not uploaded. Positional
// items must be relative to home (frame 3, MAV_FRAME_GLOBAL_RELATIVE_ALT, sent as its _INT
// form, 6); commands without a position may use frame 2 (MAV_FRAME_MISSION).

#include <string>

#include "homeward/drivers/mission/mission_protocol.hpp"

namespace homeward::gcs {

/// Reads a waypoint file. Throws std::runtime_error naming the file and line of any problem.
drivers::mission::Mission read_waypoint_file(const std::string& path);
/// Writes one (with a home line at the mission's first position, as the tools expect).
void write_waypoint_file(const std::string& path, const drivers::mission::Mission& mission);

}  // namespace homeward::gcs
