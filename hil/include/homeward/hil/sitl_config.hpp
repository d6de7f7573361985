#pragma once
// How the bench runs ArduPilot's firmware in SITL (scenario: bench.autopilot.sitl).

#include <string>

#include "homeward/common/config.hpp"
#include "homeward/hil/quad_frame.hpp"

namespace homeward::hil {

struct SitlConfig {
  // The arducopter binary; empty: $HOMEWARD_ARDUPILOT_SITL, else
  // ../shared/tools/ardupilot-sitl/arducopter beside the source tree.
  std::string binary;
  int instance = -1;             // -I N (ports + 10 N); -1: chosen from the process id
  int rate_hz = 1000;            // SIM_RATE_HZ: physics steps per second, above the main loop
  double step_timeout_s = 10.0;  // SITL silent this long (wall) is an error
  QuadFrameConfig frame;

  void read(const ConfigNode& node);
  void validate(const ConfigNode& node) const;
};

/// The arducopter binary config.binary names, else $HOMEWARD_ARDUPILOT_SITL (when set, the only
/// place looked at), else ../shared/tools/ardupilot-sitl/arducopter; empty if it is not there.
std::string find_ardupilot_sitl(const SitlConfig& config);

}  // namespace homeward::hil
