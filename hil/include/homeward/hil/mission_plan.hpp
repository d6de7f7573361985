#pragma once
// The learn route as a waypoint mission, as the operator's ground station uploads it, and back
// as the simulated autopilot flies it. Positions go over MAVLink as latitude and longitude
// (MISSION_ITEM_INT, MAV_FRAME_GLOBAL_RELATIVE_ALT_INT) around the bench's site; a flat-earth
// offset from the site's origin is exact to millimetres over the bench's few hundred metres.
//
// The mission is  DO_CHANGE_SPEED (param2 = ground speed, m/s), NAV_TAKEOFF (z = altitude),
// then one NAV_WAYPOINT per route point, as QGroundControl would plan it.

#include <vector>

#include <Eigen/Core>

#include "homeward/drivers/mission/mission_protocol.hpp"

namespace homeward::hil {

struct Site {
  double lat0_deg = 50.2717;  // CFB Suffield, Alberta: the paper's field trials
  double lon0_deg = -111.1760;
  double alt0_m = 750.0;
};

/// degE7 latitude and longitude of an ENU offset from the site's origin, and back.
void enu_to_lat_lon(const Site& site, double east_m, double north_m, int32_t& lat, int32_t& lon);
Eigen::Vector2d lat_lon_to_enu(const Site& site, int32_t lat, int32_t lon);

constexpr uint16_t kCmdDoChangeSpeed = 178;

/// The mission for a route (ENU, metres) flown at altitude_m and speed_mps. Throws
/// std::invalid_argument if it has more points than a mission holds. home_item: item 0 is the
/// launch point, as ArduPilot's AP_Mission takes it (it overwrites item 0 with its home and
/// never flies it; QGroundControl and Mission Planner write it so).
drivers::mission::Mission mission_for_route(const Site& site,
                                            const std::vector<Eigen::Vector2d>& route,
                                            double altitude_m, double speed_mps,
                                            bool home_item = false);

struct Scenario;
/// The scenario's learn route (its waypoints at its altitude and learn speed) around Site{}:
/// what the bench's operator uploads, or the bench preloads.
drivers::mission::Mission mission_for_scenario(const Scenario& scenario);

struct FlightPlan {
  std::vector<Eigen::Vector3d> waypoints;  // ENU, z the altitude
  double speed_mps = 5.0;
  bool valid = false;
  const char* problem = "";  // why not, for the autopilot's refusal
};

/// What an autopilot flies from an uploaded mission: the waypoints in order, at the last
/// DO_CHANGE_SPEED before them. Items it does not fly are a refusal (MAV_MISSION_UNSUPPORTED).
/// item0_is_home: ArduPilot's reading, where item 0 is home and not flown.
FlightPlan flight_plan(const Site& site, const drivers::mission::Mission& mission,
                       bool item0_is_home = false);

}  // namespace homeward::hil
