#pragma once
// homeward-perception's shell: frames from iceoryx (a WaitSet wake-up per frame), VO on each,
// the map built while control says LEARN and localisation against it while it says RETURN,
// HOLD or HOME_HOVER, and a LocalizationSnapshot published for every frame. Restarted in the
// middle of a return it reloads the map from disk and finds the trunk again by searching the
// route.

#include <atomic>
#include <string>

#include "homeward/common/config.hpp"
#include "homeward/perception/localization_chain.hpp"
#include "homeward/perception/map_localizer.hpp"
#include "homeward/perception/visual_odometry.hpp"

namespace homeward::perception {

struct PerceptionConfig {
  std::string map_dir = "/tmp/homeward-map";
  VoConfig vo;
  int resident_keyframes = 12;
  int snapshot_window = 8;  // upcoming privileged vertices in each snapshot (at most 16)

  void read(const ConfigNode& node);
  void validate(const ConfigNode& node) const;
};

class PerceptionProcess {
 public:
  explicit PerceptionProcess(const PerceptionConfig& config) : config_(config) {}
  /// Runs until stop becomes true. iceoryx's runtime must be initialised.
  int run(const std::atomic<bool>& stop);

 private:
  PerceptionConfig config_;
};

}  // namespace homeward::perception
