// homeward-control --config FILE [--serial DEVICE] [--can BUS]
// The hard-real-time control process. RouDi must be running.

#include <spdlog/spdlog.h>

#include <atomic>
#include <csignal>

#include <CLI/CLI.hpp>

#include "homeward/control_rt/control_config.hpp"
#include "homeward/control_rt/control_process.hpp"
#include "homeward/ipc/runtime.hpp"

namespace {
std::atomic<bool> g_stop{false};
void on_signal(int) { g_stop = true; }
}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"homeward-control: path following, gimbal control and safety at 50 Hz"};
  std::string config_path;
  std::string serial;
  std::string can;
  app.add_option("--config", config_path, "control configuration (YAML)")->required();
  app.add_option("--serial", serial, "autopilot serial device (overrides autopilot.device)");
  app.add_option("--can", can, "gimbal CAN bus: socketcan:IFACE or ucan:PATH");
  CLI11_PARSE(app, argc, argv);
  try {
    auto config = homeward::control::load_control_config(config_path);
    if (!serial.empty()) {
      config.autopilot.device = serial;
    }
    if (!can.empty()) {
      config.gimbal.bus = can;
    }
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
