// homeward-mission: flies a whole scenario on the bench (take-off, learn under GPS, GPS loss,
// the visual return, the hover at home) and writes report.json, trajectory.csv and the plots.

#include <CLI/CLI.hpp>
#include <algorithm>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <stdexcept>
#include <vector>

#include "homeward/common/config.hpp"
#include "homeward/common/logging.hpp"
#include "homeward/common/output_paths.hpp"
#include "homeward/hil/child_process.hpp"
#include "homeward/hil/fault_injector.hpp"
#include "homeward/hil/fault_matrix.hpp"
#include "homeward/hil/lockstep_mission.hpp"
#include "homeward/hil/mission_report.hpp"
#include "homeward/hil/realtime_mission.hpp"
#include "homeward/hil/report_plots.hpp"
#include "homeward/hil/shipped_file.hpp"

namespace {

void print_summary(const homeward::hil::Scenario& sc, const homeward::hil::MissionOutcome& o,
                   const std::string& dir) {
  const auto& r = o.record;
  const auto xt = homeward::hil::cross_track(r, sc.return_altitude_offset_m);
  const auto ct = homeward::hil::stats_of(xt.error_m);
  int localized = 0;
  for (const auto& k : r.keyframes) {
    localized += k.localized ? 1 : 0;
  }
  std::printf("\n== %s (%s) ==\n", sc.name.c_str(), r.mode.c_str());
  std::printf("result: %s   pass: %s\n", r.result.c_str(), o.pass ? "true" : "false");
  const double back_s = homeward::hil::return_duration_s(r);
  char speed[48];
  std::snprintf(speed, sizeof(speed), "at %.1f m/s", sc.return_speed_mps);
  const auto ground = homeward::hil::return_ground_speed(r);
  std::printf("route: %.0f m at %.0f m, learned at %.1f m/s, returned %s (median %.1f m/s), %s\n",
              sc.route_length_m(), sc.altitude_m, sc.learn_speed_mps,
              sc.return_speed_learned ? "at the learned speed" : speed, ground.p50,
              back_s < 0.0
                  ? "never home"
                  : (std::to_string(std::lround(back_s)) + " s from RETURN to home").c_str());
  if (back_s > 0.0) {
    const auto limits = homeward::hil::return_speed_limits_s(r);
    std::printf(
        "  speed set by: the cruise %.0f s, a slower learned stretch %.0f s, curves %.0f s, "
        "the arrival %.0f s, failing localization %.0f s\n",
        limits[0], limits[1], limits[2], limits[3], limits[4]);
  }
  std::printf("cross-track: rms %.2f m, p95 %.2f m, max %.2f m (limits %.2f / %.2f m)\n", ct.rms,
              ct.p95, ct.max, sc.pass.cross_track_rms_m, sc.pass.cross_track_max_m);
  const auto split = homeward::hil::split_at_corners(xt, r, sc.route_with_home());
  std::printf(
      "  at the corners: max %.2f m, rms %.2f m; on the straights: max %.2f m, rms %.2f m\n",
      split.corners.max, split.corners.rms, split.straights.max, split.straights.rms);
  std::printf("home error: %.2f m (horizontal %.2f m, limit %.2f m)\n", r.home_error_m,
              r.home_error_horizontal_m, sc.pass.home_error_max_m);
  std::printf("localization: %d of %zu return keyframes; VO failures %d of %d frames\n", localized,
              r.keyframes.size(), r.vo_failures, r.vo_frames);
  if (!r.handover_frame_ms.empty()) {
    const auto h = homeward::hil::stats_of(r.handover_frame_ms);
    std::printf(
        "perception over the hand-over (the return's first 10 s): frame p50 %.1f ms, "
        "p99 %.1f ms, max %.1f ms (%zu frames)\n",
        h.p50, h.p99, h.max, h.count);
  }
  std::printf("flight %.0f s simulated in %.0f s wall\n", r.duration_s, r.wall_s);
  std::printf(
      "report: %s/report.json (plots: map.png, cross_track.png, inliers.png, "
      "orientation_error.png, latency.png)\n",
      dir.c_str());
}

// Every scenario in a folder, in name order: one run each, then box plots of the localization
// inliers per keyframe and the cross-track error, one box per scenario (the paper's figures for
// its speed and altitude experiments), and sweep.json with each run's figures.
int sweep(const std::string& folder, const std::string& out, const std::string& control_config,
          bool quiet) {
  namespace fs = std::filesystem;
  std::vector<fs::path> files;
  for (const auto& e : fs::directory_iterator(folder)) {
    if (e.path().extension() == ".yaml") {
      files.push_back(e.path());
    }
  }
  std::sort(files.begin(), files.end());
  if (files.empty()) {
    std::fprintf(stderr, "homeward-mission: no scenarios (*.yaml) in %s\n", folder.c_str());
    return 2;
  }
  fs::create_directories(out);
  std::vector<std::string> names;
  std::vector<std::vector<double>> inliers, errors;
  std::ofstream json(out + "/sweep.json");
  json << "[\n";
  bool all_pass = true;
  for (std::size_t i = 0; i < files.size(); ++i) {
    const auto sc = homeward::hil::load_scenario(files[i].string());
    homeward::hil::MissionOptions options;
    options.out_dir = out + "/" + sc.name;
    options.control_config = control_config;
    options.progress = !quiet;
    std::printf("--- %s (%zu of %zu)\n", sc.name.c_str(), i + 1, files.size());
    const auto o = homeward::hil::run_lockstep_mission(sc, options);
    print_summary(sc, o, options.out_dir);
    all_pass = all_pass && o.pass;
    names.push_back(sc.name);
    std::vector<double> in;
    for (const auto& k : o.record.keyframes) {
      in.push_back(k.inliers);
    }
    inliers.push_back(in);
    errors.push_back(homeward::hil::cross_track(o.record, sc.return_altitude_offset_m).error_m);
    std::string report = o.report_json;
    while (!report.empty() && (report.back() == '\n' || report.back() == ' ')) {
      report.pop_back();
    }
    json << report << (i + 1 < files.size() ? ",\n" : "\n");
  }
  json << "]\n";
  homeward::hil::write_box_plot(out + "/inliers_box.png", "Localization inliers per keyframe",
                                "scenario", "inliers", names, inliers);
  homeward::hil::write_box_plot(out + "/cross_track_box.png", "Cross-track error on the return",
                                "scenario", "error [m]", names, errors);
  std::printf("\nsweep: %zu scenarios, %s; %s/sweep.json, inliers_box.png, cross_track_box.png\n",
              files.size(), all_pass ? "all passed" : "some failed", out.c_str());
  return all_pass ? 0 : 1;
}

// Each kind named in --faults must be one the injector knows.
std::vector<std::string> parse_fault_kinds(const std::string& list) {
  std::vector<std::string> types;
  if (list == "all") {
    return types;
  }
  const auto& known = homeward::hil::fault_kinds();
  std::stringstream ss(list);
  for (std::string t; std::getline(ss, t, ',');) {
    if (std::find(known.begin(), known.end(), t) == known.end()) {
      std::string names;
      for (const auto& k : known) {
        names += (names.empty() ? "" : ", ") + k;
      }
      throw std::runtime_error("--faults: no fault kind '" + t + "'; the kinds are all, " + names);
    }
    types.push_back(t);
  }
  if (types.empty()) {
    throw std::runtime_error("--faults: name at least one kind, or all");
  }
  return types;
}

struct Arguments {
  std::string scenario_path;
  std::string out = "mission-out";
  std::string control_config;
  bool lockstep = false;
  bool realtime = false;
  bool quiet = false;
  bool force = false;
  std::string sweep_dir;
  std::string fault_list;
  std::string autopilot_backend;
  std::string perception;
  std::string log_level = "info";
};

void add_options(CLI::App& app, Arguments& a) {
  auto* one = app.add_option("--scenario", a.scenario_path,
                             "scenario YAML (config/scenarios/); with --faults, the base mission "
                             "(default config/scenarios/faults-base.yaml)");
  app.add_option("--faults", a.fault_list,
                 "fly the fault matrix: all, or kinds separated by commas; writes faults.json "
                 "and faults.md");
  app.add_option("--sweep", a.sweep_dir,
                 "run every scenario in a folder (config/scenarios/speed, .../altitude) and "
                 "draw box plots")
      ->excludes(one);
  app.add_option("--out", a.out,
                 "directory for report.json, trajectory.csv and plots (new or empty)");
  app.add_flag("--force", a.force,
               "write into a --out that holds files, replacing the mission's own");
  app.add_option("--control-config", a.control_config, "homeward-control configuration (YAML)");
  auto* ls = app.add_flag("--lockstep", a.lockstep,
                          "one process on simulated time: deterministic, as fast as the CPU allows "
                          "(the default)");
  app.add_flag("--realtime", a.realtime, "separate processes on the wall clock")->excludes(ls);
  app.add_flag("--quiet", a.quiet, "no progress lines");
  app.add_option("--autopilot", a.autopilot_backend,
                 "the bench's autopilot: sim (written here), sitl (the scenario profile's own "
                 "firmware: ArduPilot's found by HOMEWARD_ARDUPILOT_SITL, PX4's by "
                 "HOMEWARD_PX4_SITL), ardupilot-sitl or px4-sitl (the same, naming the profile "
                 "the scenario must have); default: the scenario's")
      ->check(CLI::IsMember({"sim", "sitl", "ardupilot-sitl", "px4-sitl"}));
  app.add_option("--perception", a.perception,
                 "lockstep: perception's worker, loader and refinement inline on the frame's "
                 "thread or on their own threads as in homeward-perception (deterministic "
                 "either way); default: the scenario's bench.perception (inline)")
      ->check(CLI::IsMember({"inline", "threaded"}));
  app.add_option("--log-level", a.log_level,
                 "the log of the software under test (lockstep): trace, debug, info, warn, "
                 "error, critical or off")
      ->check(CLI::IsMember(homeward::log_level_names()));
}

// The scenario with --autopilot's backend and --perception's mode (overriding the scenario's
// bench.autopilot.backend and bench.perception), checked as the scenario's own are.
homeward::hil::Scenario load_with_backend(const std::string& path, const Arguments& a) {
  homeward::hil::Scenario sc = homeward::hil::load_scenario(path);
  if (!a.autopilot_backend.empty()) {
    const auto dash = a.autopilot_backend.find('-');
    if (dash != std::string::npos && a.autopilot_backend.substr(0, dash) != sc.autopilot.profile) {
      throw std::runtime_error("--autopilot " + a.autopilot_backend + ": scenario " + sc.name +
                               " has profile " + sc.autopilot.profile + " (its parameters are " +
                               sc.autopilot.profile + "'s)");
    }
    sc.autopilot.backend = dash == std::string::npos ? a.autopilot_backend : "sitl";
  }
  if (!a.perception.empty()) {
    if (a.realtime) {
      throw std::runtime_error(
          "--perception is the lockstep bench's: in real time homeward-perception runs its own "
          "threads");
    }
    sc.perception = a.perception;
  }
  return sc;
}

homeward::hil::MissionOptions mission_options(const Arguments& a, const std::string& scenario) {
  homeward::hil::MissionOptions options;
  options.out_dir = a.out;
  options.control_config = a.control_config;
  options.progress = !a.quiet;
  options.scenario_path = scenario;
  return options;
}

int fly_fault_matrix(const Arguments& a) {
  const std::string scenario_path =
      a.scenario_path.empty() ? homeward::hil::shipped_file("config/scenarios/faults-base.yaml")
                              : a.scenario_path;
  const std::vector<std::string> types = parse_fault_kinds(a.fault_list);
  const auto base = load_with_backend(scenario_path, a);
  const auto results =
      homeward::hil::run_fault_matrix(base, mission_options(a, scenario_path), a.realtime, types);
  int failed = 0;
  for (const auto& r : results) {
    failed += r.pass ? 0 : 1;
  }
  std::printf("\nfault matrix: %zu faults, %d failed; %s/faults.md, %s/faults.json\n",
              results.size(), failed, a.out.c_str(), a.out.c_str());
  return failed == 0 ? 0 : 1;
}

int fly_mission(const Arguments& a) {
  const homeward::hil::Scenario scenario = load_with_backend(a.scenario_path, a);
  const homeward::hil::MissionOptions options = mission_options(a, a.scenario_path);
  const auto outcome = a.realtime ? homeward::hil::run_realtime_mission(scenario, options)
                                  : homeward::hil::run_lockstep_mission(scenario, options);
  print_summary(scenario, outcome, a.out);
  return outcome.pass ? 0 : 1;
}

}  // namespace

// Exit codes: 0 the mission (or every one) passed, 1 one failed, 2 it could not be flown.
int main(int argc, char** argv) {
  CLI::App app{"Fly a homeward mission on the hardware-in-the-loop bench"};
  Arguments a;
  add_options(app, a);
  CLI11_PARSE(app, argc, argv);
  homeward::init_logging("homeward-mission", a.log_level);
  try {
    // --out must be new or empty: a mission's files (report, plots, map, logs) would replace
    // a previous run's or mix with someone else's. --force replaces the mission's own there.
    homeward::check_output_directory(a.out, "--out", a.force);
    if (!a.sweep_dir.empty()) {
      return sweep(a.sweep_dir, a.out, a.control_config, a.quiet);
    }
    if (!a.fault_list.empty()) {
      return fly_fault_matrix(a);
    }
    if (a.scenario_path.empty()) {
      std::fprintf(stderr, "homeward-mission: give --scenario FILE, --sweep FOLDER or --faults\n");
      return 2;
    }
    return fly_mission(a);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "homeward-mission: %s\n", e.what());
    return 2;
  }
}
