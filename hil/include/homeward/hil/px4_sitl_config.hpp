#pragma once
// How the bench runs PX4's firmware in SITL (scenario: bench.autopilot.px4_sitl): the
// px4_sitl_default binary with its ROMFS (`etc/` beside `bin/`), the airframe it boots
// (PX4_SIM_MODEL, whose rotor geometry the bench then flies: px4_airframe.hpp) and the instance
// (-i N: the simulator link on TCP 4560 + N, the companion's UDP 14580 + N).

#include <string>

#include "homeward/common/config.hpp"
#include "homeward/hil/quad_frame.hpp"

namespace homeward::hil {

struct Px4SitlConfig {
  // The px4 binary; empty: $HOMEWARD_PX4_SITL, else ../shared/tools/px4-sitl/bin/px4 beside the
  // source tree.
  std::string binary;
  std::string model = "none_iris";  // PX4_SIM_MODEL: an airframe of etc/init.d-posix/airframes
  int instance = -1;                // -i N; -1: chosen from the process id
  double step_timeout_s = 10.0;     // PX4 silent this long (wall) is an error
  // At most this many simulated seconds per wall-clock second once PX4 is in lockstep (0: as
  // fast as PX4 and the bench go). PX4's MAVLink threads run on the wall clock, not on the
  // lockstep clock (its rcS scales the link-loss timeouts by PX4_SIM_SPEED_FACTOR for that):
  // faster than real time, each answer to homeward comes later in simulated time than a
  // vehicle's would. 1 is what a vehicle does, and what Gazebo runs PX4 at by default.
  double real_time_factor = 1.0;
  QuadFrameConfig frame;  // the motors' lag and the hover command (MPC_THR_HOVER)
  // homeward's link to PX4: "udp", PX4's onboard instance on UDP 14580 + N (as MAVSDK
  // companions connect); "serial", a pseudo-terminal PX4 opens as a serial device, as a flight
  // controller's TELEM2 (px4_sitl_physics.hpp); "auto", UDP in lockstep and serial on the wall
  // clock (the real-time bench, where homeward-control's own serial line is a pty too).
  std::string companion = "auto";

  void read(const ConfigNode& node);
  void validate(const ConfigNode& node) const;
};

/// The px4 binary config.binary names, else $HOMEWARD_PX4_SITL (when set, the only place looked
/// at), else ../shared/tools/px4-sitl/bin/px4; empty if it is not there or has no etc/ beside.
std::string find_px4_sitl(const Px4SitlConfig& config);
/// The ROMFS of a px4 binary: its bin/'s sibling etc/.
std::string px4_romfs_of(const std::string& binary);
/// The airframe file PX4_SIM_MODEL `model` boots in that ROMFS (etc/init.d-posix/airframes/
/// N_model); empty if there is none.
std::string px4_airframe_file(const std::string& romfs, const std::string& model);

}  // namespace homeward::hil
