// homeward-mission: flies a whole scenario on the bench (take-off, learn under GPS, GPS loss,
// the visual return, the hover at home) and writes report.json, trajectory.csv and the plots.

#include <CLI/CLI.hpp>
#include <cstdio>
#include <fstream>

#include "homeward/common/config.hpp"
#include "homeward/hil/lockstep_mission.hpp"
#include "homeward/hil/mission_report.hpp"

namespace {

void print_summary(const homeward::hil::Scenario& sc, const homeward::hil::MissionOutcome& o,
                   const std::string& dir) {
  const auto& r = o.record;
  const auto xt = homeward::hil::cross_track(r, sc.return_altitude_offset_m);
  const auto ct = homeward::hil::stats_of(xt.error_m);
  int localised = 0;
  for (const auto& k : r.keyframes) {
    localised += k.localised ? 1 : 0;
  }
  std::printf("\n== %s (%s) ==\n", sc.name.c_str(), r.mode.c_str());
  std::printf("result: %s   pass: %s\n", r.result.c_str(), o.pass ? "true" : "false");
  std::printf("route: %.0f m at %.0f m, learned at %.1f m/s, returned at %.1f m/s\n",
              sc.route_length_m(), sc.altitude_m, sc.learn_speed_mps, sc.return_speed_mps);
  std::printf("cross-track: rms %.2f m, p95 %.2f m, max %.2f m (limits %.2f / %.2f m)\n", ct.rms,
              ct.p95, ct.max, sc.pass.cross_track_rms_m, sc.pass.cross_track_max_m);
  std::printf("home error: %.2f m (horizontal %.2f m, limit %.2f m)\n", r.home_error_m,
              r.home_error_horizontal_m, sc.pass.home_error_max_m);
  std::printf("localisation: %d of %zu return keyframes; VO failures %d of %d frames\n", localised,
              r.keyframes.size(), r.vo_failures, r.vo_frames);
  std::printf("flight %.0f s simulated in %.0f s wall\n", r.duration_s, r.wall_s);
  std::printf(
      "report: %s/report.json (plots: map.png, cross_track.png, inliers.png, "
      "orientation_error.png)\n",
      dir.c_str());
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"Fly a homeward mission on the hardware-in-the-loop bench"};
  std::string scenario_path;
  std::string out = "mission-out";
  std::string control_config;
  bool lockstep = false;
  bool realtime = false;
  bool quiet = false;
  app.add_option("--scenario", scenario_path, "scenario YAML (config/scenarios/)")->required();
  app.add_option("--out", out, "directory for report.json, trajectory.csv and plots");
  app.add_option("--control-config", control_config, "homeward-control configuration (YAML)");
  auto* ls = app.add_flag("--lockstep", lockstep,
                          "one process on simulated time: deterministic, as fast as the CPU allows "
                          "(the default)");
  app.add_flag("--realtime", realtime, "separate processes on the wall clock")->excludes(ls);
  app.add_flag("--quiet", quiet, "no progress lines");
  CLI11_PARSE(app, argc, argv);

  homeward::hil::Scenario scenario;
  try {
    scenario = homeward::hil::load_scenario(scenario_path);
  } catch (const homeward::ConfigError& e) {
    std::fprintf(stderr, "homeward-mission: %s\n", e.what());
    return 2;
  }
  if (realtime) {
    std::fprintf(stderr,
                 "homeward-mission: --realtime (separate processes) is not built yet; use "
                 "--lockstep\n");
    return 2;
  }
  homeward::hil::MissionOptions options;
  options.out_dir = out;
  options.control_config = control_config;
  options.progress = !quiet;
  try {
    const auto outcome = homeward::hil::run_lockstep_mission(scenario, options);
    print_summary(scenario, outcome, out);
    return outcome.pass ? 0 : 1;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "homeward-mission: %s\n", e.what());
    return 2;
  }
}
