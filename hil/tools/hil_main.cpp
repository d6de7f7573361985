// homeward-hil: the bench in real time, beside the real homeward-perception and
// homeward-control (RouDi must run). homeward-mission --realtime starts it; to fly by hand:
//   homeward-hil --scenario config/scenarios/ci-short.yaml
//   homeward-control --config config/control.yaml --serial /tmp/homeward-hil-autopilot
//                    --can ucan:/tmp/homeward-hil-can.sock
// With ArduPilot's firmware on the wall clock instead of the simulated autopilot, add
//   --autopilot sitl --autopilot-dir /tmp/homeward-hil-sitl --mission-from-operator

#include <CLI/CLI.hpp>
#include <atomic>
#include <cmath>
#include <csignal>
#include <cstdio>
#include <sstream>
#include <stdexcept>
#include <vector>

#include <spdlog/spdlog.h>

#include "homeward/common/logging.hpp"
#include "homeward/common/parse_number.hpp"
#include "homeward/control_rt/control_config.hpp"
#include "homeward/hil/realtime_bench.hpp"
#include "homeward/hil/scenario.hpp"
#include "homeward/ipc/runtime.hpp"

namespace {
std::atomic<bool> g_stop{false};
void on_signal(int) { g_stop = true; }

// A number of --fault TYPE,AFTER,AT_S,DURATION_S[,MAGNITUDE]: finite, >= 0, all of the text.
double fault_number(const std::string& fault, const char* what, const std::string& text) {
  const auto v = homeward::parse_double(text);
  if (!v || !std::isfinite(*v) || *v < 0.0) {
    throw std::invalid_argument("--fault " + fault + ": " + what + " '" + text +
                                "' is not a number >= 0");
  }
  return *v;
}
}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"homeward-hil: vehicle, autopilot, gimbal and camera in real time"};
  std::string scenario_path;
  std::string control_config;
  homeward::hil::RealtimeBenchOptions options;
  app.add_option("--scenario", scenario_path, "scenario YAML")->required();
  app.add_option("--pty-link", options.pty_link, "symlink to the autopilot's serial port");
  app.add_option("--can", options.can_bus, "gimbal bus: ucan:PATH (served here) or socketcan:IF");
  app.add_option("--control-config", control_config,
                 "homeward-control's configuration, for the camera mount (default: built-in)");
  app.add_flag("--mission-from-operator", options.mission_from_operator,
               "start the autopilot without a mission (the operator uploads one through the "
               "companion); default: the scenario's route is already on it");
  std::string autopilot_backend;
  app.add_option("--autopilot", autopilot_backend,
                 "the autopilot: sim (written here) or sitl (ArduPilot's firmware on the wall "
                 "clock); default: the scenario's bench.autopilot.backend")
      ->check(CLI::IsMember({"sim", "sitl"}));
  app.add_option("--autopilot-dir", options.autopilot_dir,
                 "SITL's working directory (its eeprom, parameters and arducopter.log)");
  std::vector<std::string> extra_faults;
  bool no_file_faults = false;
  app.add_flag("--no-file-faults", no_file_faults,
               "ignore the scenario file's faults (use only those given with --fault)");
  app.add_option(
      "--fault", extra_faults,
      "add a fault to the scenario's: TYPE,AFTER(start|learn|return|gps_loss|bench),AT_S,DURATION_S"
      "[,MAGNITUDE] (the runner's fault matrix passes its entry this way)");
  std::string log_level = "info";
  app.add_option("--log-level", log_level, "trace, debug, info, warn, error, critical or off")
      ->check(CLI::IsMember(homeward::log_level_names()));
  CLI11_PARSE(app, argc, argv);
  homeward::init_logging("homeward-hil", log_level);
  try {
    auto scenario = homeward::hil::load_scenario(scenario_path);
    if (!autopilot_backend.empty()) {
      scenario.autopilot.backend = autopilot_backend;
    }
    if (no_file_faults) {
      scenario.faults.clear();
    }
    for (const auto& text : extra_faults) {
      std::stringstream ss(text);
      std::vector<std::string> f;
      for (std::string part; std::getline(ss, part, ',');) {
        f.push_back(part);
      }
      if (f.size() < 4 || !homeward::hil::FaultSpec::is_anchor(f[1])) {
        throw std::invalid_argument(
            "--fault " + text +
            ": expected TYPE,start|learn|return|gps_loss|bench,AT_S,DURATION_S[,MAGNITUDE]");
      }
      homeward::hil::FaultSpec spec;
      spec.type = f[0];
      spec.after = f[1];
      spec.at_s = fault_number(text, "AT_S", f[2]);
      spec.duration_s = fault_number(text, "DURATION_S", f[3]);
      spec.magnitude = f.size() > 4 ? fault_number(text, "MAGNITUDE", f[4]) : 0.0;
      scenario.faults.push_back(spec);
    }
    if (!control_config.empty()) {
      options.mount = homeward::control::load_control_config(control_config).mount;
    }
    std::signal(SIGINT, on_signal);
    std::signal(SIGTERM, on_signal);
    homeward::ipc::init_runtime("homeward-hil");
    homeward::hil::RealtimeBenchStats stats;
    const int rc = homeward::hil::run_realtime_bench(scenario, options, g_stop, stats);
    spdlog::info("{} frames rendered, render p50 {:.1f} ms p99 {:.1f} ms, {} late physics steps",
                 stats.frames, stats.render_p50_ms, stats.render_p99_ms, stats.physics_overruns);
    return rc;
  } catch (const std::exception& e) {
    spdlog::error("{}", e.what());
    return 1;
  }
}
