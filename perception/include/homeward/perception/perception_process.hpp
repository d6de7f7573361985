#pragma once
// homeward-perception's shell: frames from iceoryx (a WaitSet wake-up per frame), VO on each,
// the map built while control says LEARN and localization against it while it says RETURN,
// HOLD or HOME_HOVER, and a LocalizationSnapshot published for every frame. Restarted in the
// middle of a return it reloads the map from disk and finds the trunk again by searching the
// route.

#include <atomic>
#include <string>

#include "homeward/perception/perception_core.hpp"

namespace homeward::perception {

class PerceptionProcess {
 public:
  explicit PerceptionProcess(const PerceptionConfig& config) : config_(config) {}
  /// Runs until stop becomes true. iceoryx's runtime must be initialised.
  int run(const std::atomic<bool>& stop);

 private:
  PerceptionConfig config_;
};

}  // namespace homeward::perception
