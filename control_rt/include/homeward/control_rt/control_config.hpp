#pragma once
// homeward-control's configuration: one YAML file, one section per component.

#include <string>

#include "homeward/common/camera_mount.hpp"
#include "homeward/common/config.hpp"
#include "homeward/control_rt/firmware_parameter_check.hpp"
#include "homeward/control_rt/gimbal_controller.hpp"
#include "homeward/control_rt/ground_link.hpp"
#include "homeward/control_rt/mode_authority.hpp"
#include "homeward/control_rt/path_follower.hpp"
#include "homeward/control_rt/safety_monitor.hpp"
#include "homeward/drivers/autopilot/autopilot_link.hpp"
#include "homeward/drivers/gimbal/gimbal_link.hpp"

namespace homeward::control {

struct RtConfig {
  double rate_hz = 50.0;
  int priority = 80;  // SCHED_FIFO
  int cpu = -1;       // pin the loop to this CPU; -1 leaves it free
  bool lock_memory = true;
  int prefault_stack_kib = 256;
  /// Fly (learn, return, take authority) even when the loop got no SCHED_FIFO or no locked
  /// memory: for a desk or a bench, never for a vehicle (homeward-control --allow-non-rt).
  bool allow_non_rt = false;

  void read(const ConfigNode& node);
  void validate(const ConfigNode& node) const;
};

struct MissionLogicConfig {
  double gps_loss_confirm_s = 0.5;  // GPS bad this long in LEARN starts the return
  double arrival_radius_m = 1.5;    // leaf within this of the route's start: HOME_HOVER
  double status_rate_hz = 10.0;
  // A return from IDLE (control restarted in the air) needs the vehicle this high above its
  // arming point, armed, with a map: never from the pad.
  double min_return_altitude_m = 1.0;

  void read(const ConfigNode& node);
  void validate(const ConfigNode& node) const;
};

struct ControlConfig {
  RtConfig rt;
  MissionLogicConfig mission;
  PathFollowerConfig follower;
  GimbalControllerConfig gimbal_controller;
  SafetyConfig safety;
  AuthorityConfig authority;
  FirmwareCheckConfig firmware_check;
  drivers::AutopilotConfig autopilot;
  drivers::GimbalConfig gimbal;
  GroundLinkConfig ground;
  CameraMount mount;
  /// Where the flight log (ULog, one file per run) goes; empty: none (--flight-log DIR).
  std::string flight_log_dir;

  void read(const ConfigNode& node);
  void validate(const ConfigNode& node) const;
  /// The drivers' liveness timeouts are the safety monitor's: one knob per concept. Called by
  /// read(); call it again after changing safety's in code.
  void apply_safety_timeouts();
};

/// When the autopilot driver reports a mode switch failed at the latest: the offboard stream's
/// lead (PX4's; stream_lead_s), a fresh HEARTBEAT (at worst the autopilot's own period) held
/// heartbeat_hold_s, then command_attempts tries command_retry_s apart, the last one's answer
/// awaited as long again.
double mode_switch_schedule_s(const drivers::AutopilotConfig& autopilot);

/// Loads and validates a control configuration file; errors name file, key and problem.
ControlConfig load_control_config(const std::string& path);

}  // namespace homeward::control
