#include "homeward/hil/mission_plan.hpp"

#include <cmath>
#include <stdexcept>

#include "homeward/drivers/mavlink/constants.hpp"
#include "homeward/hil/scenario.hpp"

namespace homeward::hil {

namespace {

constexpr double kEarthRadius = 6378137.0;  // WGS-84 equatorial radius

double deg(double rad) { return rad * 180.0 / M_PI; }
double rad(double deg) { return deg * M_PI / 180.0; }

}  // namespace

void enu_to_lat_lon(const Site& site, double east_m, double north_m, int32_t& lat, int32_t& lon) {
  lat = static_cast<int32_t>(std::lround((site.lat0_deg + deg(north_m / kEarthRadius)) * 1e7));
  lon = static_cast<int32_t>(std::lround(
      (site.lon0_deg + deg(east_m / (kEarthRadius * std::cos(rad(site.lat0_deg))))) * 1e7));
}

Eigen::Vector2d lat_lon_to_enu(const Site& site, int32_t lat, int32_t lon) {
  const double north = rad(lat * 1e-7 - site.lat0_deg) * kEarthRadius;
  const double east = rad(lon * 1e-7 - site.lon0_deg) * kEarthRadius * std::cos(rad(site.lat0_deg));
  return {east, north};
}

drivers::mission::Mission mission_for_route(const Site& site,
                                            const std::vector<Eigen::Vector2d>& route,
                                            double altitude_m, double speed_mps, bool home_item) {
  namespace dm = drivers::mission;
  if (route.size() + 2 + (home_item ? 1 : 0) > dm::kMaxItems) {
    throw std::invalid_argument("a route of " + std::to_string(route.size()) +
                                " points does not fit a mission of " +
                                std::to_string(dm::kMaxItems) + " items");
  }
  dm::Mission m;
  if (home_item) {
    dm::Item& home = m.items[m.count++];
    home.command = dm::kCmdNavWaypoint;
    enu_to_lat_lon(site, 0.0, 0.0, home.x, home.y);
    home.z = 0.0f;
  }
  dm::Item& speed = m.items[m.count++];
  speed.command = kCmdDoChangeSpeed;
  speed.frame = drivers::mavlink::kFrameMission;
  speed.param1 = 1.0f;  // ground speed
  speed.param2 = static_cast<float>(speed_mps);
  speed.param3 = -1.0f;  // throttle unchanged
  dm::Item& takeoff = m.items[m.count++];
  takeoff.command = dm::kCmdNavTakeoff;
  enu_to_lat_lon(site, 0.0, 0.0, takeoff.x, takeoff.y);
  takeoff.z = static_cast<float>(altitude_m);
  for (const auto& p : route) {
    dm::Item& w = m.items[m.count++];
    w.command = dm::kCmdNavWaypoint;
    enu_to_lat_lon(site, p.x(), p.y(), w.x, w.y);
    w.z = static_cast<float>(altitude_m);
  }
  return m;
}

drivers::mission::Mission mission_for_scenario(const Scenario& sc) {
  return mission_for_route(Site{}, sc.waypoints, sc.altitude_m, sc.learn_speed_mps,
                           sc.autopilot.profile == "ardupilot");
}

FlightPlan flight_plan(const Site& site, const drivers::mission::Mission& mission,
                       bool item0_is_home) {
  namespace dm = drivers::mission;
  FlightPlan plan;
  for (uint16_t i = item0_is_home ? 1 : 0; i < mission.count; ++i) {
    const dm::Item& it = mission.items[i];
    if (it.command == kCmdDoChangeSpeed) {
      if (it.param2 > 0.0f) {
        plan.speed_mps = it.param2;
      }
    } else if (it.command == dm::kCmdNavTakeoff) {
      // The take-off climbs over the launch point to the first waypoint's altitude.
    } else if (it.command == dm::kCmdNavWaypoint) {
      const Eigen::Vector2d p = lat_lon_to_enu(site, it.x, it.y);
      plan.waypoints.emplace_back(p.x(), p.y(), it.z);
    } else {
      plan.problem = "an item the autopilot does not fly";
      return plan;
    }
  }
  if (plan.waypoints.empty()) {
    plan.problem = "no waypoints";
    return plan;
  }
  plan.valid = true;
  return plan;
}

}  // namespace homeward::hil
