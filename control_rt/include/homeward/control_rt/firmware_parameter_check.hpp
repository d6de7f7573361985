#pragma once
// What the firmware's parameters, as read at link-up (drivers/autopilot/firmware_parameters.hpp),
// mean for homeward: the values homeward flies by (the position-loss failsafe's mode the
// authority rules excuse, the tilt limit) and whether a value makes the return unsafe, in which
// case start-mission and learn are refused with a message naming the parameter, its value and
// what it must be:
//  - ArduPilot GUID_OPTIONS with bit 3 (thrust as thrust) set: homeward's ArduPilot profile
//    sends a climb rate (thrust 0.5 holds altitude), which the firmware would fly as a thrust;
//  - GUID_TIMEOUT 0 (never levels a vehicle whose companion died) or longer than
//    guid_timeout_max_s (the last attitude target flown that long after homeward-control died);
//  - FS_EKF_ACTION 3: the EKF failsafe lands even in GUIDED_NOGPS, so homeward's return would
//    be landed wherever the GPS failed;
//  - PX4 COM_OF_LOSS_T 0: an offboard loss is never noticed.
// A parameter that never arrived is named and the configured value used, with a warning.
//
// Pure: the table and the configuration in, a verdict out.

#include <cstddef>
#include <cstdint>

#include "homeward/common/config.hpp"
#include "homeward/control_rt/mode_authority.hpp"
#include "homeward/drivers/autopilot/autopilot_types.hpp"

namespace homeward::control {

struct FirmwareCheckConfig {
  // A dead homeward-control leaves the firmware flying its last attitude target for
  // GUID_TIMEOUT: no longer than ArduPilot's default.
  double guid_timeout_max_s = 3.0;

  void read(const ConfigNode& node);
  void validate(const ConfigNode& node) const;
};

enum class FirmwareVerdict : uint8_t {
  kPending,  // not read yet (no link, or the reading is under way)
  kFit,      // read (some perhaps missing, configured values standing in): homeward may fly
  kUnfit,    // a value makes the return unsafe: start-mission and learn are refused
};

struct FirmwareCheck {
  FirmwareVerdict verdict = FirmwareVerdict::kPending;
  char problem[96] = {};  // kUnfit: "GUID_OPTIONS 8: bit 3 (thrust as thrust) must be clear"
  char missing[96] = {};  // names that never arrived, "WPNAV_SPEED_UP, ANGLE_MAX"; empty: none
  // What homeward flies by: the position-loss failsafe (FS_EKF_ACTION, COM_POSCTL_NAVL as read,
  // else configured) and the tilt limit (the smaller of homeward's and ANGLE_MAX).
  AuthorityConfig authority;
  double max_tilt_rad = 0.0;
};

FirmwareCheck check_firmware_parameters(const drivers::FirmwareParameterTable& table,
                                        drivers::AutopilotProfile profile,
                                        const AuthorityConfig& authority, double max_tilt_rad,
                                        const FirmwareCheckConfig& config);

/// The table's received values, "WPNAV_SPEED_UP=250 WPNAV_SPEED_DN=150 ...", for the log.
void describe_parameters(const drivers::FirmwareParameterTable& table, char* out, std::size_t size);

}  // namespace homeward::control
