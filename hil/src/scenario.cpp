#include "homeward/hil/scenario.hpp"

#include <cmath>
#include <string>
#include <utility>

namespace homeward::hil {

double Scenario::route_length_m() const {
  double length = 0.0;
  for (std::size_t i = 1; i < waypoints.size(); ++i) {
    length += (waypoints[i] - waypoints[i - 1]).norm();
  }
  return length;
}

std::vector<Eigen::Vector2d> Scenario::route_with_home() const {
  std::vector<Eigen::Vector2d> route = waypoints;
  route.insert(route.begin(), Eigen::Vector2d::Zero());
  return route;
}

double Scenario::effective_timeout_s() const {
  if (timeout_s > 0.0) {
    return timeout_s;
  }
  // Take-off, the learn phase, the return at its speed with margin for corners and holds, and
  // the hover at home.
  const double length = route_length_m() + waypoints.front().norm();
  // ArduPilot SITL spends its first 40-50 s on the pad: barometer calibration, the EKF's
  // alignment and its GPS checks, before the pre-arm checks let the pilot arm.
  const double boot = autopilot.backend == "sitl" ? 60.0 : 0.0;
  return boot + 30.0 + length / learn_speed_mps * 1.5 + length / return_speed_mps * 2.0 + hover_s;
}

uint32_t Scenario::world_seed_value() const {
  return world_seed >= 0 ? static_cast<uint32_t>(world_seed) : seed;
}

void Scenario::read(const ConfigNode& n) {
  n.read("name", name);
  int seed_value = static_cast<int>(seed);
  n.read("seed", seed_value);
  seed = static_cast<uint32_t>(seed_value);
  const ConfigNode route = n.section("route");
  route.read("altitude_m", altitude_m);
  std::vector<std::vector<double>> wps;
  route.read("waypoints", wps);
  waypoints.clear();
  for (const auto& w : wps) {
    if (w.size() != 2) {
      route.require(false, "waypoints", "each waypoint must be [east, north] in metres");
    }
    waypoints.emplace_back(w[0], w[1]);
  }
  n.section("learn").read("speed_mps", learn_speed_mps);
  const ConfigNode ret = n.section("return");
  // A number fixes the return's speed; "learn" flies each stretch at the speed it was learned
  // at (the follower's speed_source), learn.speed_mps standing for it in the timeout and the
  // GPS return.
  std::string speed;
  ret.read("speed_mps", speed);
  return_speed_learned = speed == "learn";
  if (return_speed_learned) {
    return_speed_mps = learn_speed_mps;
  } else {
    ret.read("speed_mps", return_speed_mps);
  }
  ret.read("altitude_offset_m", return_altitude_offset_m);
  ret.read("control", return_control);
  wind.read(n.section("wind"));
  const ConfigNode gps = n.section("gps_failure");
  if (gps.has("at")) {
    std::string at;
    gps.read("at", at);
    gps.require(at == "route_end" || at == "none", "at",
                "must be route_end or none (or give at_s)");
    gps_failure_at_route_end = at == "route_end";
    gps_never_fails = at == "none";
  }
  if (gps.has("at_s")) {
    gps.read("at_s", gps_failure_at_s);
    gps_failure_at_route_end = false;
  }
  const ConfigNode op = n.section("operator");
  if (op.has("return_at")) {
    std::string at;
    op.read("return_at", at);
    op.require(at == "route_end", "return_at", "must be route_end");
    return_command_at_route_end = true;
  }
  faults.clear();
  for (const ConfigNode& f : n.sections("faults")) {
    FaultSpec spec;
    f.read("type", spec.type);
    f.read("at_s", spec.at_s);
    f.read("duration_s", spec.duration_s);
    f.read("magnitude", spec.magnitude);
    f.read("after", spec.after);
    f.read("expect", spec.expect);
    f.require(FaultSpec::is_anchor(spec.after), "after",
              "must be start, learn, return, gps_loss or bench");
    f.require(!spec.type.empty(), "type", "every fault needs a type");
    f.require(spec.at_s >= 0.0 && spec.duration_s >= 0.0, "at_s", "times must be >= 0");
    faults.push_back(spec);
  }
  const ConfigNode p = n.section("pass");
  p.read("cross_track_max_m", pass.cross_track_max_m);
  p.read("cross_track_rms_m", pass.cross_track_rms_m);
  p.read("home_error_max_m", pass.home_error_max_m);
  p.read("min_localization_rate", pass.min_localization_rate);
  n.read("hover_s", hover_s);
  n.read("timeout_s", timeout_s);
  n.read("perception_latency_ms", perception_latency_ms);
  const ConfigNode site = n.section("world");
  site.read("kind", world.kind);
  int world_seed_value = -1;
  site.read("seed", world_seed_value);
  world_seed = world_seed_value;
  const ConfigNode light = n.section("lighting");
  learn_lighting.read(light.section("learn"));
  return_lighting = learn_lighting;  // the same light both ways unless the return says otherwise
  return_lighting.read(light.section("return"));
  const ConfigNode bench = n.section("bench");
  bench.require(perception == "inline" || perception == "threaded", "perception",
                "must be inline or threaded");
  bench.require(perception_result_latency_frames >= 0 && perception_result_latency_frames <= 30,
                "perception_result_latency_frames", "must be in [0, 30] frames");
  world.read(bench.section("world"));
  camera.read(bench.section("camera"));
  vehicle.read(bench.section("vehicle"));
  gimbal.read(bench.section("gimbal"));
  autopilot.read(bench.section("autopilot"));
  bench.read("perception", perception);
  bench.read("perception_result_latency_frames", perception_result_latency_frames);
}

namespace {

// The bench builds its world along the route: beyond these it would take gigabytes (a 10 km
// route took 2.8 GB and half a minute before it flew).
constexpr double kMaxWaypoint_m = 2000.0;
constexpr double kMaxRoute_m = 5000.0;

// Every number of the route finite and on the bench's ground: a NaN or infinite waypoint hung
// the world's placement of the village, a repeated one made a route of nothing.
void validate_route(const Scenario& sc, const ConfigNode& n) {
  const ConfigNode route = n.section("route");
  route.require(sc.waypoints.size() >= 2, "waypoints", "the route needs at least two waypoints");
  for (std::size_t i = 0; i < sc.waypoints.size(); ++i) {
    const Eigen::Vector2d& w = sc.waypoints[i];
    route.require(w.allFinite() && w.cwiseAbs().maxCoeff() <= kMaxWaypoint_m, "waypoints",
                  "waypoint " + std::to_string(i) + " must be finite and within " +
                      std::to_string(static_cast<int>(kMaxWaypoint_m)) + " m of the start");
    route.require(i == 0 || (w - sc.waypoints[i - 1]).norm() >= 1.0, "waypoints",
                  "waypoint " + std::to_string(i) + " repeats the one before it (under 1 m)");
  }
  route.require(sc.route_length_m() <= kMaxRoute_m, "waypoints",
                "the route is longer than the bench's " +
                    std::to_string(static_cast<int>(kMaxRoute_m)) + " m");
}

// The mission's times and the pass criteria: finite, and a GPS failure or a fault that can
// happen at all (a NaN criterion used to disable itself, a negative time to count as 0).
void validate_mission(const Scenario& sc, const ConfigNode& n) {
  const ConfigNode gps = n.section("gps_failure");
  gps.require(sc.gps_failure_at_s < 0.0 || std::isfinite(sc.gps_failure_at_s), "at_s",
              "must be a time in seconds");
  gps.require(!gps.has("at_s") || sc.gps_failure_at_s >= 0.0, "at_s", "must be >= 0 s");
  n.require(std::isfinite(sc.timeout_s) && sc.timeout_s >= 0.0, "timeout_s", "must be >= 0 s");
  const ConfigNode p = n.section("pass");
  for (const auto& [key, value] :
       {std::pair<const char*, double>{"cross_track_max_m", sc.pass.cross_track_max_m},
        {"cross_track_rms_m", sc.pass.cross_track_rms_m},
        {"home_error_max_m", sc.pass.home_error_max_m}}) {
    p.require(std::isfinite(value) && value > 0.0, key, "must be a positive distance in metres");
  }
  p.require(sc.pass.min_localization_rate >= 0.0 && sc.pass.min_localization_rate <= 1.0,
            "min_localization_rate", "must be in [0, 1]");
  // A fault later than the mission can last is never injected (it was reported at 0 s and the
  // mission passed): its time must fall within the mission's timeout, whatever it counts from.
  const double timeout = sc.effective_timeout_s();
  const auto nodes = n.sections("faults");
  for (std::size_t i = 0; i < sc.faults.size() && i < nodes.size(); ++i) {
    nodes[i].require(std::isfinite(sc.faults[i].at_s) && sc.faults[i].at_s < timeout, "at_s",
                     "is past the mission's end (its timeout is " +
                         std::to_string(static_cast<int>(timeout)) + " s)");
    nodes[i].require(std::isfinite(sc.faults[i].duration_s), "duration_s",
                     "must be a time in seconds");
  }
}

}  // namespace

void Scenario::validate(const ConfigNode& n) const {
  validate_route(*this, n);
  validate_mission(*this, n);
  const ConfigNode route = n.section("route");
  route.require(altitude_m >= 3.0 && altitude_m <= 60.0, "altitude_m", "must be in [3, 60] m");
  n.section("learn").require(learn_speed_mps > 0.5 && learn_speed_mps <= 20.0, "speed_mps",
                             "must be in (0.5, 20] m/s");
  const ConfigNode ret = n.section("return");
  ret.require(return_speed_mps > 0.3 && return_speed_mps <= 20.0, "speed_mps",
              "must be in (0.3, 20] m/s");
  ret.require(return_control == "visual" || return_control == "gps", "control",
              "must be visual or gps");
  ret.require(altitude_m + return_altitude_offset_m >= 3.0, "altitude_offset_m",
              "would bring the return below 3 m");
  ret.require(altitude_m + return_altitude_offset_m <= 60.0, "altitude_offset_m",
              "would take the return above 60 m");
  wind.validate(n.section("wind"));
  n.require(hover_s >= 1.0, "hover_s", "must be at least 1 s");
  n.require(perception_latency_ms >= 0.0 && perception_latency_ms < 500.0, "perception_latency_ms",
            "must be in [0, 500)");
  world.validate(n.section("world"));
  const ConfigNode light = n.section("lighting");
  learn_lighting.validate(light.section("learn"));
  return_lighting.validate(light.section("return"));
  const ConfigNode bench = n.section("bench");
  bench.require(perception == "inline" || perception == "threaded", "perception",
                "must be inline or threaded");
  bench.require(perception_result_latency_frames >= 0 && perception_result_latency_frames <= 30,
                "perception_result_latency_frames", "must be in [0, 30] frames");
  world.validate(bench.section("world"));
  camera.validate(bench.section("camera"));
  vehicle.validate(bench.section("vehicle"));
  gimbal.validate(bench.section("gimbal"));
  autopilot.validate(bench.section("autopilot"));
}

Scenario load_scenario(const std::string& path) { return load_config<Scenario>(path); }

}  // namespace homeward::hil
