#pragma once
// homeward-perception's shell: frames from iceoryx (a WaitSet wake-up per frame), VO on each,
// the map built while control says LEARN and localization against it while it says RETURN,
// HOLD or HOME_HOVER, and a LocalizationSnapshot published for every frame. Restarted in the
// middle of a return it reloads the map from disk and finds the trunk again by searching the
// route.

#include <atomic>
#include <memory>
#include <string>

#include "homeward/perception/perception_core.hpp"

namespace homeward::perception {

class PerceptionProcess {
 public:
  /// Takes the map's writer lock at once (PerceptionCore::claim_map), before anything
  /// connects: throws MapLockError when another process writes the map, and goes on without
  /// the lock (warned) when it cannot be made, a read-only disk.
  explicit PerceptionProcess(const PerceptionConfig& config);
  /// Runs until stop becomes true. iceoryx's runtime must be initialised.
  int run(const std::atomic<bool>& stop);

 private:
  PerceptionConfig config_;
  PerceptionCore core_;
};

}  // namespace homeward::perception
