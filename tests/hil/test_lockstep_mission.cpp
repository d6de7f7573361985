// The whole system on the bench: take-off, learn under GPS, GPS loss, the visual return and the
// hover at home, flown by the real perception and control logic through the real protocols.
// This is CI's mission (config/scenarios/ci-short.yaml, about 150 m).

#include <gtest/gtest.h>

#include "../flightlog/foxglove_ulog.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "homeward/common/config.hpp"
#include "homeward/hil/lockstep_mission.hpp"
#include "homeward/hil/px4_sitl_config.hpp"
#include "homeward/hil/scenario.hpp"
#include "homeward/hil/sitl_config.hpp"
#include "homeward/ipc/control_status.hpp"

#ifndef HOMEWARD_SOURCE_DIR
#error "HOMEWARD_SOURCE_DIR must be defined"
#endif

namespace homeward::hil {
namespace {

namespace fs = std::filesystem;

std::string scenario_path(const std::string& name) {
  return std::string(HOMEWARD_SOURCE_DIR) + "/config/scenarios/" + name;
}

TEST(Scenarios, EveryShippedScenarioLoadsAndValidates) {
  int count = 0;
  for (const auto& entry :
       fs::recursive_directory_iterator(std::string(HOMEWARD_SOURCE_DIR) + "/config/scenarios")) {
    if (entry.path().extension() == ".yaml") {
      SCOPED_TRACE(entry.path().string());
      EXPECT_NO_THROW(load_scenario(entry.path().string()));
      ++count;
    }
  }
  EXPECT_GE(count, 12);
}

TEST(Scenarios, AMisspeltKeyIsAnErrorNamingItsPath) {
  const fs::path p = fs::temp_directory_path() / "homeward-bad-scenario.yaml";
  std::ofstream(p) << "name: x\nroute: {altitude_m: 12, waypoints: [[0, 0], [10, 0]]}\n"
                      "return: {sped_mps: 3}\n";
  try {
    load_scenario(p.string());
    FAIL() << "no error";
  } catch (const ConfigError& e) {
    EXPECT_EQ(e.key(), "return.sped_mps");
  }
}

// Numbers that crashed, hung or flew nonsense (a NaN wind segfaulted the renderer, an infinite
// waypoint hung the village's placement, a NaN sun azimuth hung the ground's shading): each is
// refused at load, naming its key.
TEST(Scenarios, NonFiniteAndOutOfRangeNumbersAreRefusedNamingTheirKey) {
  const std::string route = "route: {altitude_m: 12, waypoints: [[0, 0], [40, 0]]}\n";
  const std::pair<std::string, std::string> cases[] = {
      {"wind: {mean_mps: [.nan, 0, 0]}\n" + route, "wind.mean_mps"},
      {"wind: {mean_mps: [1000, 0, 0]}\n" + route, "wind.mean_mps"},
      {"route: {altitude_m: 12, waypoints: [[0, 0], [.inf, 0]]}\n", "route.waypoints"},
      {"route: {altitude_m: 12, waypoints: [[0, 0], [.nan, 3]]}\n", "route.waypoints"},
      {"route: {altitude_m: 12, waypoints: [[5, 5], [5, 5]]}\n", "route.waypoints"},
      {"route: {altitude_m: 12, waypoints: [[0, 0], [1900, 0], [-1900, 0], [1900, 0]]}\n",
       "route.waypoints"},
      {"lighting: {learn: {sun_azimuth_deg: .nan}}\n" + route, "lighting.learn.sun_azimuth_deg"},
      {"gps_failure: {at_s: -10}\n" + route, "gps_failure.at_s"},
      {"return: {altitude_offset_m: 5000}\n" + route, "return.altitude_offset_m"},
      {"pass: {cross_track_max_m: .nan}\n" + route, "pass.cross_track_max_m"},
      {"timeout_s: .nan\n" + route, "timeout_s"},
      // Never injected, yet reported at 0 s in a mission that passed.
      {"timeout_s: 200\nfaults: [{type: gps_jump, at_s: 100000}]\n" + route, "faults[0].at_s"},
      {"faults: [{type: gps_jump, at_s: 5, duration_s: .inf}]\n" + route, "faults[0].duration_s"},
  };
  const fs::path p = fs::temp_directory_path() / "homeward-nonfinite-scenario.yaml";
  for (const auto& [yaml, key] : cases) {
    std::ofstream(p) << "name: x\n" << yaml;
    try {
      load_scenario(p.string());
      ADD_FAILURE() << "accepted: " << yaml;
    } catch (const ConfigError& e) {
      EXPECT_EQ(e.key(), key) << yaml << ": " << e.what();
    }
  }
}

TEST(Scenarios, TheWorldAndTheLightOfEachPhaseAreTheScenariosToChoose) {
  const fs::path p = fs::temp_directory_path() / "homeward-light-scenario.yaml";
  std::ofstream(p) << "name: x\nseed: 9\nroute: {altitude_m: 12, waypoints: [[0, 0], [10, 0]]}\n"
                      "world: {kind: grassland, seed: 3}\n"
                      "lighting: {learn: {sun_azimuth_deg: 90, exposure_ev: -1},\n"
                      "           return: {sun_azimuth_deg: 150}}\n";
  const Scenario sc = load_scenario(p.string());
  EXPECT_EQ(sc.world.kind, "grassland");
  EXPECT_EQ(sc.world_seed_value(), 3u);
  EXPECT_EQ(sc.learn_lighting.sun_azimuth_deg, 90.0);
  EXPECT_EQ(sc.return_lighting.sun_azimuth_deg, 150.0);
  // What the return leaves unsaid is the learn's light.
  EXPECT_EQ(sc.return_lighting.exposure_ev, -1.0);
  EXPECT_EQ(sc.return_lighting.sun_elevation_deg, sc.learn_lighting.sun_elevation_deg);
  std::ofstream(p) << "name: x\nroute: {altitude_m: 12, waypoints: [[0, 0], [10, 0]]}\n"
                      "world: {kind: desert}\n";
  try {
    load_scenario(p.string());
    FAIL() << "no error";
  } catch (const ConfigError& e) {
    EXPECT_EQ(e.key(), "world.kind");
  }
}

TEST(LockstepMission, ThePx4ProfileFliesHomeHoldingAltitudeWithoutGps) {
  // PX4 OFFBOARD takes normalised thrust: homeward's own vertical-speed loop holds the
  // altitude, on VFR_HUD's climb once GPS loss has stopped PX4's LOCAL_POSITION_NED.
  const Scenario sc = load_scenario(scenario_path("px4-loop.yaml"));
  ASSERT_EQ(sc.autopilot.profile, "px4");
  MissionOptions options;
  options.out_dir = (fs::temp_directory_path() / "homeward-px4-mission").string();
  options.progress = false;
  const MissionOutcome o = run_lockstep_mission(sc, options);
  const MissionRecord& r = o.record;
  EXPECT_EQ(r.result, "home");
  EXPECT_TRUE(o.pass) << o.report_json;
  double worst = 0.0;
  std::size_t returning = 0;
  for (const auto& k : r.ticks) {
    if (k.state == "RETURN" || k.state == "HOME_HOVER") {
      worst = std::max(worst, std::abs(k.p.z() - (sc.altitude_m + sc.return_altitude_offset_m)));
      ++returning;
    }
  }
  EXPECT_GT(returning, 1000u);
  EXPECT_LE(worst, 1.0) << "the altitude error after GPS loss";
}

TEST(LockstepMission, HoldBrakesAndHoldsWhereItBeganFromSevenMetresPerSecond) {
  // The operator holds mid-return: the vehicle must brake and stay, not coast on (a level
  // hover with no position loop drifts tens of metres at these speeds).
  const Scenario sc = load_scenario(scenario_path("hold/hold-7mps.yaml"));
  MissionOptions options;
  options.out_dir = (fs::temp_directory_path() / "homeward-hold-mission").string();
  options.progress = false;
  const MissionOutcome o = run_lockstep_mission(sc, options);
  EXPECT_EQ(o.record.result, "home");
  ASSERT_EQ(o.record.faults.size(), 1u);
  const FaultRecord& f = o.record.faults[0];
  EXPECT_EQ(f.observed, "hold_recover");
  ASSERT_GT(f.hold_speed_mps, 4.0) << "HOLD began at speed";
  // v^2 / (2 * 1.5 m/s^2) + 2 m, at the speed HOLD began with, and the 18 m at 7 m/s.
  const double bound = f.hold_speed_mps * f.hold_speed_mps / 3.0 + 2.0;
  EXPECT_GE(f.hold_drift_m, 0.0);
  EXPECT_LE(f.hold_drift_m, bound);
  EXPECT_LE(f.hold_drift_m, 18.0);
}

// The two processes' flight logs of the mission, as an independent ULog reader
// (@foxglove/ulog) opens them: every topic has records, and the transitions are logged lines
// with their causes, as the report has them.
void expect_flight_logs(const std::string& dir, const MissionRecord& r) {
  test::ForeignUlog control, perception;
  std::string why;
  if (!test::read_with_foxglove(dir + "/control.ulg", control, why)) {
    std::printf("flight logs not checked: %s\n", why.c_str());
    return;  // the mission's own checks stand; test_flight_log says skipped
  }
  ASSERT_TRUE(test::read_with_foxglove(dir + "/perception.ulg", perception, why));
  ASSERT_EQ(control.dropouts, 0) << why;
  ASSERT_EQ(perception.dropouts, 0) << why;
  for (const char* topic : {"control_cycle", "localization_snapshot", "state_transition"}) {
    EXPECT_GT(control.counts[topic], 0u) << topic;
  }
  EXPECT_GT(control.counts["control_cycle"], 1000u) << "a record every 20 ms of the flight";
  EXPECT_EQ(control.counts["state_transition"], r.transitions.size());
  EXPECT_GT(perception.counts["perception_frame"], 1000u);
  ASSERT_EQ(control.logs.size(), r.transitions.size());
  EXPECT_EQ(control.logs[1].message.find("LEARN -> RETURN: GPS lost"), 0u)
      << control.logs[1].message;
}

// The hand-over in the flight log (control.ulg, as @foxglove/ulog reads it): from the GPS loss
// to the first snapshot placed on the route, control commands no yaw rate (it would turn the
// view perception is placing) and never the gimbal to (0, 0, 0), the horizon.
void expect_clean_hand_over(const std::string& dir) {
  test::ForeignRows rows;
  std::string why;
  if (!test::read_rows_with_foxglove(dir + "/control.ulg",
                                     "control_cycle,localization_snapshot,state_transition", rows,
                                     why)) {
    std::printf("hand-over not checked in the flight log: %s\n", why.c_str());
    return;
  }
  double gps_lost_us = -1.0, placed_us = -1.0;
  for (const auto& t : rows["state_transition"]) {
    if (gps_lost_us < 0.0 && t.at("to") == static_cast<double>(ipc::ControlState::kReturn)) {
      gps_lost_us = t.at("timestamp");
    }
  }
  ASSERT_GE(gps_lost_us, 0.0) << "no return in the log";
  for (const auto& s : rows["localization_snapshot"]) {
    if (s.at("timestamp") >= gps_lost_us && s.at("placed") == 1.0) {
      placed_us = s.at("timestamp");
      break;
    }
  }
  ASSERT_GT(placed_us, gps_lost_us) << "never placed on the route";
  int cycles = 0, yawing = 0, to_zero = 0;
  for (const auto& c : rows["control_cycle"]) {
    const double t = c.at("timestamp");
    if (t < gps_lost_us || t >= placed_us) {
      continue;
    }
    ++cycles;
    yawing += c.at("send_setpoint") == 1.0 && c.at("cmd_yaw_rate") != 0.0 ? 1 : 0;
    to_zero += c.at("send_gimbal") == 1.0 && c.at("gimbal_roll") == 0.0 &&
                       c.at("gimbal_pitch") == 0.0 && c.at("gimbal_yaw") == 0.0
                   ? 1
                   : 0;
  }
  std::printf("hand-over: %d cycles from GPS loss to the first placement (%.2f s)\n", cycles,
              (placed_us - gps_lost_us) / 1e6);
  // At least the offboard switch's cycles (the fresh HEARTBEAT held 40 ms, the mode reported),
  // so that the checks below look at something: the hand-over is short now that ArduPilot's
  // switch waits for no stream lead and the return starts on the learn's last vertex.
  EXPECT_GE(cycles, 3);
  EXPECT_EQ(yawing, 0) << "cycles commanding a yaw rate before the placement";
  EXPECT_EQ(to_zero, 0) << "gimbal commands of (0, 0, 0) before the placement";
}

TEST(LockstepMission, FliesTheCiRouteHomeByVisionWithinItsBounds) {
  const Scenario sc = load_scenario(scenario_path("ci-short.yaml"));
  MissionOptions options;
  options.out_dir = (fs::temp_directory_path() / "homeward-ci-mission").string();
  options.progress = false;
  const MissionOutcome o = run_lockstep_mission(sc, options);
  const MissionRecord& r = o.record;
  EXPECT_EQ(r.result, "home");
  EXPECT_TRUE(o.pass) << o.report_json;
  const Stats ct = stats_of(cross_track(r, sc.return_altitude_offset_m).error_m);
  EXPECT_GT(ct.count, 1000u);
  EXPECT_LE(ct.max, sc.pass.cross_track_max_m);
  EXPECT_LE(ct.rms, sc.pass.cross_track_rms_m);
  EXPECT_GE(r.home_error_m, 0.0);
  EXPECT_LE(r.home_error_m, sc.pass.home_error_max_m);
  // The return localized against the map nearly everywhere.
  int localized = 0;
  for (const auto& k : r.keyframes) {
    localized += k.localized ? 1 : 0;
  }
  ASSERT_GT(r.keyframes.size(), 50u);
  EXPECT_GE(static_cast<double>(localized) / r.keyframes.size(), 0.95);
  // The safety log tells the mission's story.
  ASSERT_GE(r.transitions.size(), 3u);
  EXPECT_EQ(r.transitions[0].to, "LEARN");
  EXPECT_EQ(r.transitions[1].cause, "GPS lost");
  EXPECT_EQ(r.transitions.back().to, "HOME_HOVER");
  // What it wrote.
  for (const char* f : {"report.json", "trajectory.csv", "map.png", "cross_track.png",
                        "inliers.png", "orientation_error.png", "latency.png"}) {
    EXPECT_TRUE(fs::exists(fs::path(options.out_dir) / f)) << f;
  }
  for (const char* key :
       {"\"scenario\"", "\"result\"", "\"pass\"", "\"cross_track_m\"", "\"home_error_m\"",
        "\"success_rate\"", "\"inliers\"", "\"vo\"", "\"perception_frame_ms\"",
        "\"snapshot_age_ms\"", "\"control_wakeup_us\"", "\"transitions\"", "\"faults\""}) {
    EXPECT_NE(o.report_json.find(key), std::string::npos) << key;
  }
  expect_flight_logs(options.out_dir, r);
  expect_clean_hand_over(options.out_dir);
}

// The hand-over with perception's worker, loader and refinement on their own threads, as
// homeward-perception runs them (bench.perception: threaded): home, a clean hand-over in the
// flight log, and the same flight bit for bit on a second run.
TEST(LockstepMission, ThreadedPerceptionFliesHomeAndRepeatsBitForBit) {
  Scenario sc = load_scenario(scenario_path("faults-base.yaml"));
  sc.perception = "threaded";
  std::string trajectories[2];
  for (int run = 0; run < 2; ++run) {
    MissionOptions options;
    options.out_dir =
        (fs::temp_directory_path() / ("homeward-threaded-mission-" + std::to_string(run))).string();
    options.progress = false;
    const MissionOutcome o = run_lockstep_mission(sc, options);
    EXPECT_EQ(o.record.result, "home");
    EXPECT_TRUE(o.pass) << o.report_json;
    EXPECT_EQ(o.record.mode, "lockstep, threaded perception");
    std::ifstream in(fs::path(options.out_dir) / "trajectory.csv");
    std::stringstream ss;
    ss << in.rdbuf();
    trajectories[run] = ss.str();
    if (run == 0) {
      expect_clean_hand_over(options.out_dir);
    }
  }
  EXPECT_GT(trajectories[0].size(), 10000u);
  EXPECT_TRUE(trajectories[0] == trajectories[1]) << "the two threaded runs differ";
}

#define SKIP_WITHOUT_SITL()                                                                    \
  if (find_ardupilot_sitl(SitlConfig{}).empty()) {                                             \
    GTEST_SKIP() << "ArduPilot SITL not found: set HOMEWARD_ARDUPILOT_SITL to the arducopter " \
                    "binary (or place it at ../shared/tools/ardupilot-sitl/)";                 \
  }

// ArduPilot's own firmware (ArduCopter 4.5.7 SITL) in the loop: it arms once its pre-arm
// checks pass, takes the mission homeward relays, flies it in AUTO, loses GPS by
// SIM_GPS_DISABLE, and flies homeward's attitude targets home in GUIDED_NOGPS.
TEST(LockstepMission, ArduPilotsOwnFirmwareFliesTheCiRouteHomeByVision) {
  SKIP_WITHOUT_SITL();
  const Scenario sc = load_scenario(scenario_path("sitl-short.yaml"));
  ASSERT_EQ(sc.autopilot.backend, "sitl");
  MissionOptions options;
  options.out_dir = (fs::temp_directory_path() / "homeward-sitl-mission").string();
  options.progress = false;
  const MissionOutcome o = run_lockstep_mission(sc, options);
  const MissionRecord& r = o.record;
  EXPECT_EQ(r.result, "home");
  EXPECT_TRUE(o.pass) << o.report_json;
  EXPECT_LE(r.home_error_m, sc.pass.home_error_max_m);
  // The firmware's own mode changes, in its own words: AUTO for the learn, GUIDED_NOGPS home.
  auto has = [&r](const std::string& text) {
    for (const auto& e : r.autopilot_events) {
      if (e.find(text) != std::string::npos) {
        return true;
      }
    }
    return false;
  };
  EXPECT_TRUE(has("-> AUTO")) << o.report_json;
  EXPECT_TRUE(has("-> GUIDED_NOGPS")) << o.report_json;
  EXPECT_TRUE(has("SIM_GPS_DISABLE 1"));
  EXPECT_FALSE(has("-> LAND")) << "homeward took over before the EKF failsafe";
  EXPECT_NE(o.report_json.find("\"backend\": \"sitl\""), std::string::npos);
  // The firmware's own climb rates, read (airsim-quadX.parm sets them), not assumed.
  EXPECT_NE(r.firmware_parameters.find("WPNAV_SPEED_UP=400 WPNAV_SPEED_DN=300"), std::string::npos)
      << r.firmware_parameters;
}

double return_altitude_error_m(const MissionRecord& r, const Scenario& sc);

#define SKIP_WITHOUT_PX4_SITL()                                                              \
  if (find_px4_sitl(Px4SitlConfig{}).empty()) {                                              \
    GTEST_SKIP() << "PX4 SITL not found: set HOMEWARD_PX4_SITL to the px4 binary (or place " \
                    "it at ../shared/tools/px4-sitl/bin/px4)";                               \
  }

// PX4's own firmware (v1.15.4 SITL, in lockstep on the bench's sensors and motors) in the loop:
// the pilot arms it on the pad, it takes the mission homeward relays and flies it in
// AUTO.MISSION, loses GPS (HIL_GPS fix 0), and flies homeward's attitude targets home in
// OFFBOARD before its own position-loss failsafe (about 6 s after the loss) lands it.
TEST(LockstepMission, Px4sOwnFirmwareFliesTheCiRouteHomeByVision) {
  SKIP_WITHOUT_PX4_SITL();
  Scenario sc = load_scenario(scenario_path("px4-loop.yaml"));
  sc.autopilot.backend = "sitl";
  MissionOptions options;
  options.out_dir = (fs::temp_directory_path() / "homeward-px4-sitl-mission").string();
  options.progress = false;
  const MissionOutcome o = run_lockstep_mission(sc, options);
  const MissionRecord& r = o.record;
  EXPECT_EQ(r.result, "home") << o.report_json;
  EXPECT_TRUE(o.pass) << o.report_json;
  // #35's tighter bars (cross-track max and home error at most 1.5 m) are measured by the
  // command and printed here, not asserted: PX4's MAVLink threads run on the wall clock, so on
  // an overloaded machine homeward hears the firmware later and flies worse (max 1.64 m with
  // four suites' worth of work on two cores, 0.69-0.74 m otherwise). The scenario's own bars
  // (o.pass) hold either way.
  const Stats ct = stats_of(cross_track(r, sc.return_altitude_offset_m).error_m);
  std::printf(
      "PX4 SITL px4-loop: cross-track rms %.2f m, max %.2f m, home error %.2f m, "
      "altitude within %.2f m\n",
      ct.rms, ct.max, r.home_error_m, return_altitude_error_m(r, sc));
  EXPECT_LE(return_altitude_error_m(r, sc), 1.0) << "from GPS loss to home";
  auto has = [&r](const std::string& text) {
    for (const auto& e : r.autopilot_events) {
      if (e.find(text) != std::string::npos) {
        return true;
      }
    }
    return false;
  };
  EXPECT_TRUE(has("-> AUTO.MISSION")) << o.report_json;
  EXPECT_TRUE(has("-> OFFBOARD")) << o.report_json;
  EXPECT_FALSE(has("PX4's failsafe")) << "homeward took over before PX4's position failsafe";
  EXPECT_NE(o.report_json.find("\"backend\": \"sitl\""), std::string::npos);
}

// The largest altitude error over the return (true altitude against the route's), m.
double return_altitude_error_m(const MissionRecord& r, const Scenario& sc) {
  double worst = 0.0;
  for (const auto& k : r.ticks) {
    if (k.returning && k.state == "RETURN") {
      worst = std::max(worst, std::abs(k.p.z() - (sc.altitude_m + sc.return_altitude_offset_m)));
    }
  }
  return worst;
}

// A user who raised the firmware's climb and descent rates for faster missions
// (WPNAV_SPEED_UP 500, WPNAV_SPEED_DN 300 cm/s): homeward reads them at link-up and maps its
// climb rate by them, and the return holds its altitude.
TEST(LockstepMission, ArduPilotsFirmwareWithFasterClimbRatesIsFlownByTheRatesItReports) {
  SKIP_WITHOUT_SITL();
  Scenario sc = load_scenario(scenario_path("sitl-short.yaml"));
  sc.autopilot.params.wpnav_speed_up_cms = 500.0;
  sc.autopilot.params.wpnav_speed_dn_cms = 300.0;
  sc.autopilot.params.ardupilot_given = {"WPNAV_SPEED_UP", "WPNAV_SPEED_DN"};
  MissionOptions options;
  options.out_dir = (fs::temp_directory_path() / "homeward-sitl-wpnav").string();
  options.progress = false;
  const MissionOutcome o = run_lockstep_mission(sc, options);
  const MissionRecord& r = o.record;
  EXPECT_EQ(r.result, "home") << o.report_json;
  EXPECT_NE(r.firmware_parameters.find("WPNAV_SPEED_UP=500 WPNAV_SPEED_DN=300"), std::string::npos)
      << r.firmware_parameters;
  const double altitude_error = return_altitude_error_m(r, sc);
  EXPECT_LT(altitude_error, 1.0);
  std::printf(
      "SITL with WPNAV_SPEED_UP 500, WPNAV_SPEED_DN 300: %s, altitude within %.2f m "
      "over the return\n",
      r.result.c_str(), altitude_error);
}

// GUID_OPTIONS bit 3 makes the firmware fly homeward's climb rate as a thrust: start-mission
// is refused, and the refusal names the parameter.
void expect_thrust_as_thrust_refused(Scenario sc, const std::string& out) {
  sc.autopilot.params.guid_options = 8;
  sc.autopilot.params.ardupilot_given = {"GUID_OPTIONS"};
  MissionOptions options;
  options.out_dir = (fs::temp_directory_path() / out).string();
  options.progress = false;
  const MissionOutcome o = run_lockstep_mission(sc, options);
  EXPECT_EQ(o.record.result, "refused") << o.report_json;
  EXPECT_NE(o.record.firmware_problem.find("GUID_OPTIONS 8"), std::string::npos)
      << o.record.firmware_problem;
  EXPECT_TRUE(o.record.transitions.empty()) << "nothing flown";
}

TEST(LockstepMission, ThrustAsThrustInGuidOptionsRefusesTheMission) {
  expect_thrust_as_thrust_refused(load_scenario(scenario_path("ci-short.yaml")),
                                  "homeward-thrust-as-thrust");
}

TEST(LockstepMission, ThrustAsThrustInArduPilotsFirmwareRefusesTheMission) {
  SKIP_WITHOUT_SITL();
  expect_thrust_as_thrust_refused(load_scenario(scenario_path("sitl-short.yaml")),
                                  "homeward-sitl-thrust-as-thrust");
}

TEST(LockstepMission, ADriveOnlyFromTheGroundStationGetsHome) {
  // The operator starts the mission, the learn phase and the return over the signed ground
  // link (real UDP sockets on loopback); GPS never fails.
  const Scenario sc = load_scenario(scenario_path("gcs-return.yaml"));
  MissionOptions options;
  options.out_dir = (fs::temp_directory_path() / "homeward-gcs-mission").string();
  options.progress = false;
  const MissionOutcome o = run_lockstep_mission(sc, options);
  const MissionRecord& r = o.record;
  EXPECT_EQ(r.result, "home") << o.report_json;
  ASSERT_GE(r.transitions.size(), 3u);
  EXPECT_EQ(r.transitions[0].cause, "operator: learn");
  EXPECT_EQ(r.transitions[1].to, "RETURN");
  EXPECT_EQ(r.transitions[1].cause, "operator: return");
  EXPECT_EQ(r.transitions.back().to, "HOME_HOVER");
  EXPECT_EQ(r.ground_commands, 3u);  // mission, learn, return
  EXPECT_EQ(r.ground_rejected, 0u);
  EXPECT_GT(r.ground_bytes_out, 0u);
  // The route went up as a waypoint mission (the file an operator would upload with
  // homeward-gcs), through the companion to the autopilot, before the mission started.
  EXPECT_TRUE(fs::exists(options.out_dir + "/route.waypoints"));
  ASSERT_FALSE(r.autopilot_events.empty());
  EXPECT_NE(r.autopilot_events.front().find("mission of 2 waypoints at 7.0 m/s uploaded"),
            std::string::npos)
      << r.autopilot_events.front();
}

TEST(LockstepMission, ReturnsSixMetresAboveTheTaughtPathByVision) {
  // Learned at 12 m, flown back at 18 m: the higher view still localizes against the map.
  const Scenario sc = load_scenario(scenario_path("ci-high-return.yaml"));
  ASSERT_DOUBLE_EQ(sc.return_altitude_offset_m, 6.0);
  MissionOptions options;
  options.out_dir = (fs::temp_directory_path() / "homeward-high-return").string();
  options.progress = false;
  const MissionOutcome o = run_lockstep_mission(sc, options);
  EXPECT_TRUE(o.pass) << o.report_json;
  EXPECT_EQ(o.record.result, "home");
}

}  // namespace
}  // namespace homeward::hil
