#include "homeward/hil/px4_sitl_config.hpp"

#include <unistd.h>

#include <cstdlib>
#include <filesystem>

namespace homeward::hil {

void Px4SitlConfig::read(const ConfigNode& n) {
  n.read("binary", binary);
  n.read("model", model);
  n.read("instance", instance);
  n.read("step_timeout_s", step_timeout_s);
  n.read("real_time_factor", real_time_factor);
  n.read("companion", companion);
  frame.read(n.section("frame"));
}

void Px4SitlConfig::validate(const ConfigNode& n) const {
  n.require(!model.empty() && model.find('/') == std::string::npos, "model",
            "must name an airframe (none_iris)");
  // px4-rc.mavlink's ports are 14580 + N etc. and MAV_SYS_ID N + 1: N < 254 keeps them apart.
  n.require(instance >= -1 && instance < 200, "instance", "must be in [-1, 200)");
  n.require(step_timeout_s > 0.0, "step_timeout_s", "must be > 0");
  n.require(real_time_factor >= 0.0 && real_time_factor <= 100.0, "real_time_factor",
            "must be in [0, 100] (0: unpaced)");
  n.require(companion == "auto" || companion == "udp" || companion == "serial", "companion",
            "must be auto, udp or serial");
  frame.validate(n.section("frame"));
}

std::string px4_romfs_of(const std::string& binary) {
  return (std::filesystem::path(binary).parent_path().parent_path() / "etc").string();
}

std::string find_px4_sitl(const Px4SitlConfig& config) {
  namespace fs = std::filesystem;
  std::string candidate = config.binary;
  if (candidate.empty()) {
    const char* env = std::getenv("HOMEWARD_PX4_SITL");
    // Set, it is the only place: a typo must not fall back to another firmware.
    candidate = env != nullptr && *env
                    ? std::string(env)
                    : std::string(HOMEWARD_SOURCE_DIR) + "/../shared/tools/px4-sitl/bin/px4";
  }
  std::error_code ec;
  if (!fs::is_regular_file(candidate, ec) || access(candidate.c_str(), X_OK) != 0 ||
      !fs::is_directory(px4_romfs_of(candidate), ec)) {
    return {};
  }
  return fs::weakly_canonical(candidate, ec).string();
}

std::string px4_airframe_file(const std::string& romfs, const std::string& model) {
  namespace fs = std::filesystem;
  std::error_code ec;
  const fs::path dir = fs::path(romfs) / "init.d-posix" / "airframes";
  for (const auto& entry : fs::directory_iterator(dir, ec)) {
    const std::string name = entry.path().filename().string();
    const auto underscore = name.find('_');
    // N_model, N all digits, as rcS matches PX4_SIM_MODEL against the airframe names.
    if (underscore != std::string::npos && underscore > 0 && name.substr(underscore + 1) == model &&
        name.find_first_not_of("0123456789") == underscore) {
      return entry.path().string();
    }
  }
  return {};
}

}  // namespace homeward::hil
