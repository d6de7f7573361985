#pragma once
// What perception is to do, as control decided it (control_rt/perception_mode_selector.hpp):
// perception follows this and nothing else, so that a command control denies, or a state it
// has not yet entered, never changes what perception does.

#include <cstdint>

namespace homeward::ipc {

enum class PerceptionMode : uint8_t {
  kIdle = 0,  // control asks nothing (it has only just started): perception goes on as it was
  kMap,       // build the map of the route being flown (a new one, unless one is in progress)
  kLocalize,  // localize the live view against the map, for the return
};

constexpr const char* to_string(PerceptionMode mode) {
  switch (mode) {
    case PerceptionMode::kIdle:
      return "idle";
    case PerceptionMode::kMap:
      return "map";
    case PerceptionMode::kLocalize:
      return "localize";
  }
  return "?";
}

}  // namespace homeward::ipc
