#pragma once
// The iceoryx service descriptions of DESIGN.md's messages, one place for every process.

namespace homeward::ipc {

struct Topic {
  const char* service;
  const char* instance;
  const char* event;
};

namespace topics {
inline constexpr Topic kStereoFrame{"homeward", "camera", "StereoFrame"};
inline constexpr Topic kVehicleState{"homeward", "control", "VehicleState"};
inline constexpr Topic kLocalizationSnapshot{"homeward", "perception", "LocalizationSnapshot"};
inline constexpr Topic kOperatorCommand{"homeward", "ground", "OperatorCommand"};
inline constexpr Topic kControlStatus{"homeward", "control", "ControlStatus"};
}  // namespace topics

}  // namespace homeward::ipc
