// homeward-control --config FILE [--serial DEVICE] [--can BUS] [--return-speed V]
//                  [--altitude-offset M] [--profile ardupilot|px4]
// homeward-control --check [--config FILE] [--roudi-config FILE]
// The hard-real-time control process. RouDi must be running.

#include <unistd.h>

#include <atomic>
#include <cerrno>
#include <chrono>
#include <csignal>
#include <cstdio>
#include <cstring>
#include <optional>
#include <thread>

#include <spdlog/spdlog.h>
#include <CLI/CLI.hpp>

#include "homeward/common/cli_checks.hpp"
#include "homeward/common/logging.hpp"
#include "homeward/control_rt/control_config.hpp"
#include "homeward/control_rt/control_process.hpp"
#include "homeward/control_rt/rt_readiness.hpp"
#include "homeward/drivers/mavlink/signing_key_file.hpp"
#include "homeward/drivers/serial/tcp_stream.hpp"
#include "homeward/ipc/runtime.hpp"

namespace {
std::atomic<bool> g_stop{false};
void on_signal(int) { g_stop = true; }

// --return-speed: "learn", or a speed in m/s that fixes it. The follower's validation checks
// the number's range.
void apply_return_speed(const std::string& value, homeward::control::PathFollowerConfig& f) {
  if (value == "learn") {
    f.speed_source = "learn";
    return;
  }
  std::size_t used = 0;
  double v = 0.0;
  try {
    v = std::stod(value, &used);
  } catch (const std::exception&) {
    used = 0;
  }
  if (used != value.size()) {
    throw std::runtime_error("--return-speed: expected a speed in m/s or learn, got '" + value +
                             "'");
  }
  f.speed_source = "fixed";
  f.speed_mps = v;
}

// The autopilot's device is there and this user may open it. (Checked with access(2), not by
// opening it: closing a pty's last slave descriptor would hang up the other end.)
bool device_usable(const std::string& device) {
  return homeward::drivers::is_tcp_device(device) || ::access(device.c_str(), R_OK | W_OK) == 0;
}

// Waits, up to wait_s, until RouDi answers and the autopilot's device can be opened; one line a
// second says what is still missing. Returns at once when both are there (or wait_s is 0).
void wait_for_start(const std::string& device, double wait_s) {
  const auto start = std::chrono::steady_clock::now();
  for (int second = 0;; ++second) {
    const bool roudi = homeward::ipc::roudi_reachable();
    const bool port = device_usable(device);
    const double waited =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    if ((roudi && port) || waited >= wait_s) {
      if (second > 0) {
        spdlog::info("control: waited {:.0f} s at start: RouDi {}, {} {}", waited,
                     roudi ? "up" : "still missing", device, port ? "there" : "still missing");
      }
      return;
    }
    spdlog::info("control: waiting for {}{}{} ({:.0f} of {:.0f} s)", roudi ? "" : "RouDi",
                 !roudi && !port ? " and " : "", port ? "" : device, waited, wait_s);
    std::this_thread::sleep_for(std::chrono::seconds(1));
  }
}

// A device that is not there, or that this user may not open, is an error now rather than a
// link that silently never comes up.
void require_device(const std::string& device) {
  if (!device_usable(device)) {
    throw std::runtime_error("autopilot device " + device +
                             " cannot be used: " + std::strerror(errno) +
                             (errno == ENOENT ? " (is the autopilot connected? --serial names "
                                                "another port)"
                                              : ""));
  }
}

// homeward-control --check: one line per fact, its verdict and the fix.
int print_rt_check(const std::string& config_path, std::string roudi_config) {
  homeward::control::ControlConfig config;
  if (!config_path.empty()) {
    config = homeward::control::load_control_config(config_path);
  }
  if (::access(roudi_config.c_str(), R_OK) != 0 && ::access("config/roudi.toml", R_OK) == 0) {
    roudi_config = "config/roudi.toml";  // the source tree's, when run from it
  }
  const auto facts =
      homeward::control::gather_rt_facts(config.rt.priority, config.rt.cpu, roudi_config);
  bool ready = true;
  for (const auto& c : homeward::control::judge_rt_readiness(facts)) {
    using V = homeward::control::RtCheck::Verdict;
    const char* verdict = c.verdict == V::kOk ? "ok  " : c.verdict == V::kWarn ? "warn" : "FAIL";
    std::printf("%s  %-24s %s\n", verdict, c.name.c_str(), c.value.c_str());
    if (!c.advice.empty()) {
      std::printf("      %-24s -> %s\n", "", c.advice.c_str());
    }
    ready = ready && c.verdict != V::kFail;
  }
  std::printf("%s\n", ready ? "ready: the loop can get SCHED_FIFO and locked memory here"
                            : "not ready: fix the FAIL lines first");
  return ready ? 0 : 1;
}
// What the command line sets over the configuration file (empty: the file's).
struct Overrides {
  std::string serial, can, ground_key, ground_bind, ground_peer, flight_log, profile;
  // Optional values, applied over the file's and then validated with them: -5 was ignored
  // (a "> 0 means given" test) and nan passed.
  std::optional<std::string> return_speed;
  std::optional<double> altitude_offset;
  bool allow_non_rt = false;
};

void set_if_given(const std::string& value, std::string& setting) {
  if (!value.empty()) {
    setting = value;
  }
}

// The configuration file with the command line's values applied, validated together, and the
// ground key checked (a regular file, 0600, 64 hex digits) before anything is waited on, so
// that a wrong one is said at once; the process reads it again when it serves the link.
homeward::control::ControlConfig configured(const std::string& path, const Overrides& o) {
  auto config = homeward::control::load_control_config(path);
  config.rt.allow_non_rt = config.rt.allow_non_rt || o.allow_non_rt;
  set_if_given(o.flight_log, config.flight_log_dir);
  set_if_given(o.serial, config.autopilot.device);
  set_if_given(o.ground_key, config.ground.key_file);
  set_if_given(o.ground_bind, config.ground.bind);
  set_if_given(o.ground_peer, config.ground.ground);
  set_if_given(o.can, config.gimbal.bus);
  if (o.return_speed) {
    apply_return_speed(*o.return_speed, config.follower);
  }
  if (o.altitude_offset) {
    config.follower.altitude_offset_m = *o.altitude_offset;
  }
  if (!o.profile.empty()) {
    config.autopilot.profile = o.profile == "px4" ? homeward::drivers::AutopilotProfile::kPx4
                                                  : homeward::drivers::AutopilotProfile::kArduPilot;
  }
  config.apply_safety_timeouts();
  config.validate(homeward::ConfigNode::parse("", path + " with the command line"));
  if (!config.ground.key_file.empty()) {
    homeward::drivers::mavlink::read_signing_key_file(config.ground.key_file);
  }
  return config;
}
}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"homeward-control: path following, gimbal control and safety at 50 Hz"};
  std::string config_path;
  Overrides o;
  app.add_option("--config", config_path, "control configuration (YAML)");
  bool check = false;
  app.add_flag("--check", check,
               "judge this machine for the real-time loop (kernel, isolated CPUs, limits, "
               "governors) and exit: 0 ready, 1 not");
  std::string roudi_config = "/etc/homeward/roudi.toml";
  app.add_option("--roudi-config", roudi_config,
                 "with --check: RouDi's pool configuration, to size the memlock limit");
  app.add_option("--serial", o.serial, "autopilot serial device (overrides autopilot.device)");
  app.add_option("--can", o.can, "gimbal CAN bus: socketcan:IFACE or ucan:PATH");
  app.add_option_function<std::string>(
      "--return-speed", [&](const std::string& v) { o.return_speed = v; },
      "speed along the route on the way home: m/s (follower.speed_source fixed at that "
      "speed_mps) or learn (each stretch at the speed it was learned at)");
  app.add_option_function<double>(
      "--altitude-offset", [&](double v) { o.altitude_offset = v; },
      "fly the return this many metres above the taught path (overrides "
      "follower.altitude_offset_m)");
  app.add_option("--profile", o.profile, "autopilot profile: ardupilot | px4")
      ->check(CLI::IsMember({"ardupilot", "px4"}));
  app.add_option("--ground-key", o.ground_key,
                 "serve the ground link with this signing key file (overrides ground.key_file)");
  app.add_option("--ground-bind", o.ground_bind, "the ground link's address, host:port");
  app.add_option("--ground-peer", o.ground_peer,
                 "where the ground link's status goes, host:port (default: whoever sent last)");
  std::string log_level = "info";
  app.add_option("--flight-log", o.flight_log,
                 "write the flight log (ULog) in this directory (overrides flight_log.dir)");
  app.add_flag("--allow-non-rt", o.allow_non_rt,
               "fly even without SCHED_FIFO and locked memory (a bench, never a vehicle)");
  double startup_wait_s = 0.0;
  app.add_option("--wait", startup_wait_s,
                 "at start, wait up to this many seconds for RouDi and the autopilot's device "
                 "(the systemd unit: 60)")
      ->check(homeward::finite_range(0.0, 600.0));
  app.add_option("--log-level", log_level, "trace, debug, info, warn, error, critical or off")
      ->check(CLI::IsMember(homeward::log_level_names()));
  CLI11_PARSE(app, argc, argv);
  // The log is for the operator and the service manager: stderr, as every homeward process.
  homeward::init_logging("homeward-control", log_level);
  if (check) {
    // The unit runs --check before the loop: a missing or bad file must be a line naming it and
    // exit 1, not an abort.
    try {
      return print_rt_check(config_path, roudi_config);
    } catch (const std::exception& e) {
      spdlog::error("homeward-control --check: {}", e.what());
      return 1;
    }
  }
  if (config_path.empty()) {
    spdlog::error("homeward-control: --config is required");
    return 2;
  }
  try {
    const auto config = configured(config_path, o);
    // At boot the autopilot's port and RouDi may come up after this unit: wait for both, a
    // bounded time and said each second, rather than exit and stay down.
    wait_for_start(config.autopilot.device, startup_wait_s);
    require_device(config.autopilot.device);
    std::signal(SIGINT, on_signal);
    std::signal(SIGTERM, on_signal);
    homeward::ipc::init_runtime("homeward-control");
    spdlog::info("control: {} Hz, autopilot on {}, gimbal on {}", config.rt.rate_hz,
                 config.autopilot.device, config.gimbal.bus);
    homeward::control::ControlProcess process(config);
    return process.run(g_stop);
  } catch (const std::exception& e) {
    spdlog::error("homeward-control: {}", e.what());
    return 1;
  }
}
