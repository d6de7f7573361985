#include "homeward/hil/sitl_config.hpp"

#include <unistd.h>

#include <cstdlib>
#include <filesystem>

namespace homeward::hil {

void SitlConfig::read(const ConfigNode& n) {
  n.read("binary", binary);
  n.read("instance", instance);
  n.read("rate_hz", rate_hz);
  n.read("step_timeout_s", step_timeout_s);
  frame.read(n.section("frame"));
}

void SitlConfig::validate(const ConfigNode& n) const {
  n.require(instance >= -1 && instance < 200, "instance", "must be in [-1, 200)");
  // The bench steps at 500 Hz; SITL's steps must divide a bench step and outrun its 400 Hz
  // main loop.
  n.require(rate_hz == 1000 || rate_hz == 1500 || rate_hz == 2000, "rate_hz",
            "must be 1000, 1500 or 2000 (whole SITL steps per 2 ms bench step)");
  n.require(step_timeout_s > 0.0, "step_timeout_s", "must be > 0");
  frame.validate(n.section("frame"));
}

std::string find_ardupilot_sitl(const SitlConfig& config) {
  namespace fs = std::filesystem;
  std::vector<std::string> candidates;
  if (!config.binary.empty()) {
    candidates.push_back(config.binary);
  } else {
    if (const char* env = std::getenv("HOMEWARD_ARDUPILOT_SITL"); env != nullptr && *env) {
      candidates.emplace_back(env);  // set, it is the only place: a typo must not fall back
    } else {
      candidates.push_back(std::string(HOMEWARD_SOURCE_DIR) +
                           "/../shared/tools/ardupilot-sitl/arducopter");
    }
  }
  for (const auto& c : candidates) {
    std::error_code ec;
    if (fs::is_regular_file(c, ec) && access(c.c_str(), X_OK) == 0) {
      return fs::weakly_canonical(c, ec).string();
    }
  }
  return {};
}

}  // namespace homeward::hil
