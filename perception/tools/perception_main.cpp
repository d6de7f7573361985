// homeward-perception --config FILE [--map DIR]
// The perception process. RouDi must be running.

#include <atomic>
#include <csignal>
#include <filesystem>

#include <spdlog/spdlog.h>
#include <CLI/CLI.hpp>

#include "homeward/common/logging.hpp"
#include "homeward/ipc/runtime.hpp"
#include "homeward/perception/perception_process.hpp"

namespace {
std::atomic<bool> g_stop{false};
void on_signal(int) { g_stop = true; }
}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"homeward-perception: VO, the map, localization and the chain"};
  std::string config_path;
  std::string map_dir;
  app.add_option("--config", config_path, "perception configuration (YAML)");
  app.add_option("--map", map_dir, "map directory (overrides map_dir)");
  std::string flight_log;
  app.add_option("--flight-log", flight_log,
                 "write the flight log (ULog) in this directory (overrides flight_log.dir)");
  std::string log_level = "info";
  app.add_option("--log-level", log_level, "trace, debug, info, warn, error, critical or off")
      ->check(CLI::IsMember(homeward::log_level_names()));
  CLI11_PARSE(app, argc, argv);
  homeward::init_logging("homeward-perception", log_level);
  try {
    homeward::perception::PerceptionConfig config;
    if (!config_path.empty()) {
      config = homeward::load_config<homeward::perception::PerceptionConfig>(config_path);
    }
    if (!map_dir.empty()) {
      config.map_dir = map_dir;
    }
    if (!flight_log.empty()) {
      config.flight_log_dir = flight_log;
    }
    // The map directory is checked before anything connects: a file there would fail every
    // write in flight, silently as far as the operator could tell before the learn.
    std::error_code ec;
    if (std::filesystem::exists(config.map_dir, ec) &&
        !std::filesystem::is_directory(config.map_dir, ec)) {
      spdlog::error("perception: map directory {} is not a directory", config.map_dir);
      return 2;
    }
    std::signal(SIGINT, on_signal);
    std::signal(SIGTERM, on_signal);
    // A file-size limit (RLIMIT_FSIZE) must fail the map's write with EFBIG, which the store
    // handles like a full disk, rather than kill the process.
    std::signal(SIGXFSZ, SIG_IGN);
    homeward::perception::PerceptionProcess process(config);  // the map's lock, before RouDi
    homeward::ipc::init_runtime("homeward-perception");
    return process.run(g_stop);
  } catch (const homeward::perception::MapLockError& e) {
    spdlog::error("perception: {}", e.what());
    return 2;
  } catch (const std::exception& e) {
    spdlog::error("perception: {}", e.what());
    return 1;
  }
}
