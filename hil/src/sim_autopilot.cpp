#include "homeward/hil/sim_autopilot.hpp"

#include <cstdio>
#include <cstring>

#include <algorithm>
#include <cmath>
#include <limits>

#include "homeward/common/camera_mount.hpp"
#include "homeward/common/clock.hpp"
#include "homeward/drivers/autopilot/frame_conversion.hpp"
#include "homeward/drivers/mavlink/constants.hpp"
#include "homeward/drivers/mavlink/messages.hpp"

namespace homeward::hil {

using drivers::FlightMode;
namespace mav = drivers::mavlink;

namespace {

// The ArduPilot parameters a scenario may set, each as SITL's parameter file spells it.
constexpr const char* kArduPilotKeys[] = {"GUID_TIMEOUT",   "GUID_OPTIONS", "FS_EKF_ACTION",
                                          "FS_EKF_THRESH",  "ANGLE_MAX",    "WPNAV_SPEED_UP",
                                          "WPNAV_SPEED_DN", "WPNAV_ACCEL_Z"};
constexpr const char* kPx4Keys[] = {
    "COM_OF_LOSS_T", "COM_OBL_RC_ACT",   "COM_POS_FS_DELAY", "COM_POSCTL_NAVL", "EKF2_NOAID_TOUT",
    "MPC_THR_HOVER", "MPC_Z_VEL_MAX_UP", "MPC_Z_VEL_MAX_DN", "MPC_TKO_SPEED",   "MPC_TKO_RAMP_T"};

}  // namespace

std::vector<std::pair<std::string, double>> FirmwareParams::values(bool px4) const {
  if (px4) {
    return {{"COM_OF_LOSS_T", of_loss_timeout_s},   {"COM_OBL_RC_ACT", obl_rc_action},
            {"COM_POS_FS_DELAY", pos_fs_delay_s},   {"COM_POSCTL_NAVL", posctl_navl},
            {"EKF2_NOAID_TOUT", noaid_timeout_us},  {"MPC_THR_HOVER", thr_hover},
            {"MPC_Z_VEL_MAX_UP", z_vel_max_up_mps}, {"MPC_Z_VEL_MAX_DN", z_vel_max_dn_mps},
            {"MPC_TKO_SPEED", tko_speed_mps},       {"MPC_TKO_RAMP_T", tko_ramp_s}};
  }
  return {{"GUID_TIMEOUT", guid_timeout_s},       {"GUID_OPTIONS", guid_options},
          {"FS_EKF_ACTION", fs_ekf_action},       {"FS_EKF_THRESH", fs_ekf_thresh},
          {"ANGLE_MAX", angle_max_cdeg},          {"WPNAV_SPEED_UP", wpnav_speed_up_cms},
          {"WPNAV_SPEED_DN", wpnav_speed_dn_cms}, {"WPNAV_ACCEL_Z", wpnav_accel_z_cmss}};
}

void FirmwareParams::read(const ConfigNode& n) {
  for (const char* k : kArduPilotKeys) {
    if (n.has(k)) {
      ardupilot_given.emplace_back(k);
    }
  }
  for (const char* k : kPx4Keys) {
    if (n.has(k)) {
      px4_given.emplace_back(k);
    }
  }
  n.read("GUID_TIMEOUT", guid_timeout_s);
  n.read("GUID_OPTIONS", guid_options);
  n.read("FS_EKF_ACTION", fs_ekf_action);
  n.read("FS_EKF_THRESH", fs_ekf_thresh);
  n.read("ANGLE_MAX", angle_max_cdeg);
  n.read("WPNAV_SPEED_UP", wpnav_speed_up_cms);
  n.read("WPNAV_SPEED_DN", wpnav_speed_dn_cms);
  n.read("WPNAV_ACCEL_Z", wpnav_accel_z_cmss);
  n.read("COM_OF_LOSS_T", of_loss_timeout_s);
  n.read("COM_OBL_RC_ACT", obl_rc_action);
  n.read("COM_POS_FS_DELAY", pos_fs_delay_s);
  n.read("COM_POSCTL_NAVL", posctl_navl);
  n.read("EKF2_NOAID_TOUT", noaid_timeout_us);
  n.read("MPC_THR_HOVER", thr_hover);
  n.read("MPC_Z_VEL_MAX_UP", z_vel_max_up_mps);
  n.read("MPC_Z_VEL_MAX_DN", z_vel_max_dn_mps);
  n.read("MPC_TKO_SPEED", tko_speed_mps);
  n.read("MPC_TKO_RAMP_T", tko_ramp_s);
}

// The firmware's own ranges (its @Range): a value outside it is a typo, not a test.
void FirmwareParams::validate(const ConfigNode& n) const {
  n.require(guid_timeout_s > 0.1 && guid_timeout_s <= 5.0, "GUID_TIMEOUT",
            "must be in (0.1, 5] s (ArduPilot's range)");
  n.require(guid_options >= 0 && guid_options <= 1023, "GUID_OPTIONS", "must be a bitmask 0..1023");
  n.require(fs_ekf_action >= 1 && fs_ekf_action <= 3, "FS_EKF_ACTION",
            "must be 1 (LAND), 2 (ALT_HOLD) or 3 (LAND even in STABILIZE)");
  n.require(fs_ekf_thresh >= 0.6 && fs_ekf_thresh <= 1.0, "FS_EKF_THRESH", "must be in [0.6, 1]");
  n.require(angle_max_cdeg >= 1000.0 && angle_max_cdeg <= 8000.0, "ANGLE_MAX",
            "must be in [1000, 8000] cdeg");
  n.require(wpnav_speed_up_cms >= 10.0 && wpnav_speed_up_cms <= 1000.0, "WPNAV_SPEED_UP",
            "must be in [10, 1000] cm/s");
  n.require(wpnav_speed_dn_cms >= 10.0 && wpnav_speed_dn_cms <= 500.0, "WPNAV_SPEED_DN",
            "must be in [10, 500] cm/s");
  n.require(wpnav_accel_z_cmss >= 50.0 && wpnav_accel_z_cmss <= 500.0, "WPNAV_ACCEL_Z",
            "must be in [50, 500] cm/s/s (ArduPilot's range)");
  n.require(of_loss_timeout_s > 0.0 && of_loss_timeout_s <= 60.0, "COM_OF_LOSS_T",
            "must be in (0, 60] s");
  n.require(obl_rc_action >= 0 && obl_rc_action <= 5, "COM_OBL_RC_ACT",
            "must be 0..5 (Position, Altitude, Manual, Return, Land, Hold; terminate and disarm "
            "are not modelled)");
  n.require(pos_fs_delay_s >= 0.0 && pos_fs_delay_s <= 100.0, "COM_POS_FS_DELAY",
            "must be in [0, 100] s");
  n.require(noaid_timeout_us >= 5e5 && noaid_timeout_us <= 1e7, "EKF2_NOAID_TOUT",
            "must be in [500000, 10000000] us (PX4's range)");
  n.require(posctl_navl == 0 || posctl_navl == 1, "COM_POSCTL_NAVL",
            "must be 0 (Altitude) or 1 (Land)");
  n.require(thr_hover > 0.05 && thr_hover < 0.95, "MPC_THR_HOVER", "must be in (0.05, 0.95)");
  n.require(z_vel_max_up_mps >= 0.5 && z_vel_max_up_mps <= 8.0 && z_vel_max_dn_mps >= 0.5 &&
                z_vel_max_dn_mps <= 4.0,
            "MPC_Z_VEL_MAX_UP", "must be in [0.5, 8] m/s (MPC_Z_VEL_MAX_DN in [0.5, 4])");
  n.require(tko_speed_mps >= 0.5 && tko_speed_mps <= z_vel_max_up_mps, "MPC_TKO_SPEED",
            "must be in [0.5, MPC_Z_VEL_MAX_UP] m/s");
  n.require(tko_ramp_s >= 0.0 && tko_ramp_s <= 5.0, "MPC_TKO_RAMP_T", "must be in [0, 5] s");
}

std::string firmware_work_dir(const SimAutopilotConfig& autopilot, const std::string& out_dir) {
  return out_dir + (autopilot.profile == "px4" ? "/px4" : "/sitl");
}

void SimAutopilotConfig::read(const ConfigNode& n) {
  n.read("profile", profile);
  n.read("backend", backend);
  sitl.read(n.section("sitl"));
  px4_sitl.read(n.section("px4_sitl"));
  params.read(n.section("params"));
  n.read("gps_sigma_m", gps_sigma_m);
  n.read("gps_vertical_sigma_m", gps_vertical_sigma_m);
  n.read("gps_tau_s", gps_tau_s);
  n.read("ekf_failsafe_after_s", ekf_failsafe_after_s);
  n.read("baro_sigma_m", baro_sigma_m);
  n.read("gps_rate_hz", gps_rate_hz);
  n.read("attitude_rate_hz", attitude_rate_hz);
  n.read("position_rate_hz", position_rate_hz);
  n.read("land_speed_mps", land_speed_mps);
  n.read("position_gain", position_gain);
  n.read("velocity_gain", velocity_gain);
  n.read("altitude_gain", altitude_gain);
  n.read("climb_gain", climb_gain);
  n.read("max_tilt_rad", max_tilt_rad);
  n.read("max_accel_mps2", max_accel_mps2);
  n.read("waypoint_radius_m", waypoint_radius_m);
  n.read("corner_speed_mps", corner_speed_mps);
  n.read("lookahead_m", lookahead_m);
  n.read("max_yaw_rate_rad_s", max_yaw_rate_rad_s);
}

void SimAutopilotConfig::validate(const ConfigNode& n) const {
  n.require(profile == "ardupilot" || profile == "px4", "profile", "must be ardupilot or px4");
  n.require(backend == "sim" || backend == "sitl", "backend", "must be sim or sitl");
  sitl.validate(n.section("sitl"));
  px4_sitl.validate(n.section("px4_sitl"));
  n.require(gps_sigma_m >= 0.0 && gps_vertical_sigma_m >= 0.0 && baro_sigma_m >= 0.0, "gps_sigma_m",
            "noise must be >= 0");
  n.require(gps_tau_s > 0.0, "gps_tau_s", "must be > 0");
  n.require(ekf_failsafe_after_s > 0.0, "ekf_failsafe_after_s", "must be > 0");
  n.require(gps_rate_hz > 0.0 && attitude_rate_hz > 0.0 && position_rate_hz > 0.0, "gps_rate_hz",
            "rates must be > 0");
  params.validate(n.section("params"));
  n.require(max_tilt_rad > 0.05 && max_tilt_rad < 1.0, "max_tilt_rad", "must be in (0.05, 1)");
  n.require(waypoint_radius_m > 0.0 && lookahead_m > 0.0, "waypoint_radius_m", "must be > 0");
}

SimAutopilot::SimAutopilot(const SimAutopilotConfig& config, const VehicleConfig& vehicle,
                           uint32_t seed)
    : config_(config),
      vehicle_(vehicle),
      profile_(config.profile == "px4" ? drivers::AutopilotProfile::kPx4
                                       : drivers::AutopilotProfile::kArduPilot),
      rng_(seed * 134775813u + 1),
      encoder_(1, mav::kCompAutopilot),
      mission_rx_(1, mav::kCompAutopilot) {
  if (profile_ == drivers::AutopilotProfile::kPx4) {
    auto_armed_ = true;  // PX4 takes off on the switch to AUTO.MISSION
    using drivers::TelemetryStream;
    auto every = [](double hz) { return static_cast<int64_t>(1e9 / hz); };
    stream_interval_ns_[static_cast<std::size_t>(TelemetryStream::kAttitude)] =
        every(config_.attitude_rate_hz);
    stream_interval_ns_[static_cast<std::size_t>(TelemetryStream::kLocalPosition)] =
        every(config_.position_rate_hz);
    stream_interval_ns_[static_cast<std::size_t>(TelemetryStream::kGpsRaw)] =
        every(config_.gps_rate_hz);
    stream_interval_ns_[static_cast<std::size_t>(TelemetryStream::kSysStatus)] = kNsPerSecond;
    stream_interval_ns_[static_cast<std::size_t>(TelemetryStream::kVfrHud)] = kNsPerSecond / 4;
  }
  mission_rx_.set_legacy_requests(profile_ == drivers::AutopilotProfile::kArduPilot);
  // An autopilot refuses, in its MISSION_ACK, a mission it cannot fly.
  mission_rx_.set_validator([this](const drivers::mission::Mission& m) {
    return flight_plan(site_, m, item0_is_home()).valid ? drivers::mission::kResultAccepted
                                                        : drivers::mission::kResultUnsupported;
  });
}

uint8_t SimAutopilot::set_message_interval(uint32_t msgid, float interval_us) {
  for (std::size_t i = 0; i < drivers::kTelemetryStreamCount; ++i) {
    if (drivers::message_id(static_cast<drivers::TelemetryStream>(i)) != msgid) {
      continue;
    }
    // common.xml: -1 stops the message, 0 asks for its default rate, else the interval in us.
    stream_interval_ns_[i] = interval_us < 0.0f    ? 0
                             : interval_us == 0.0f ? kNsPerSecond
                                                   : static_cast<int64_t>(interval_us) * 1000;
    return mav::kResultAccepted;
  }
  return mav::kResultFailed;  // a message this autopilot does not stream
}

void SimAutopilot::request_data_stream(uint8_t stream_id, uint16_t rate_hz, bool start) {
  // ArduPilot's stream groups (GCS_Mavlink.cpp's STREAM_* lists); 0 is every group.
  for (std::size_t i = 0; i < drivers::kTelemetryStreamCount; ++i) {
    if (stream_id == 0 ||
        drivers::data_stream(static_cast<drivers::TelemetryStream>(i)) == stream_id) {
      stream_interval_ns_[i] = start && rate_hz > 0 ? kNsPerSecond / rate_hz : 0;
    }
  }
}

bool SimAutopilot::stream_due(drivers::TelemetryStream stream, int64_t now_ns,
                              int64_t& next_ns) const {
  const int64_t interval = stream_interval_ns_[static_cast<std::size_t>(stream)];
  if (interval <= 0 || now_ns < next_ns) {
    return false;
  }
  next_ns = now_ns + interval;
  return true;
}

void SimAutopilot::set_mission(const std::vector<Eigen::Vector3d>& waypoints, double speed_mps) {
  mission_ = waypoints;
  mission_speed_ = speed_mps;
  leg_ = 0;
  taking_off_ = true;
  takeoff_start_ns_ = -1;
  mission_done_ = false;
  // A mission set by the bench (preloaded, or the GPS return's) is its waypoints alone; an
  // upload's item count replaces this (accept_uploaded_mission).
  mission_items_ = static_cast<uint16_t>(waypoints.size());
}

void SimAutopilot::accept_uploaded_mission(int64_t now_ns) {
  drivers::mission::Mission m;
  if (!mission_rx_.take_mission(m)) {
    return;
  }
  const FlightPlan plan = flight_plan(site_, m, item0_is_home());
  set_mission(plan.waypoints, plan.speed_mps);
  mission_items_ = m.count;
  char line[96];
  std::snprintf(line, sizeof(line), "mission of %zu waypoints at %.1f m/s uploaded",
                plan.waypoints.size(), plan.speed_mps);
  events_.push_back(AutopilotEvent{now_ns, line, false});
}

void SimAutopilot::restart_mission(const std::vector<Eigen::Vector3d>& waypoints, double speed_mps,
                                   const std::vector<double>& leg_yaw, int64_t now_ns) {
  set_mission(waypoints, speed_mps);
  leg_yaw_ = leg_yaw;
  taking_off_ = false;
  set_mode(drivers::FlightMode::kMission, now_ns, "new mission uploaded and started", false);
}

void SimAutopilot::set_mode(FlightMode mode, int64_t now_ns, const std::string& why,
                            bool failsafe) {
  if (mode == mode_ && !failsafe) {
    return;
  }
  events_.push_back(AutopilotEvent{
      now_ns,
      std::string(drivers::to_string(mode_)) + " -> " + drivers::to_string(mode) + ": " + why,
      failsafe});
  mode_ = mode;
  hold_init_ = false;
  climb_target_ = v_est_.z();  // the shaping starts from the climb rate the vehicle has
  last_offboard_ns_ = -1;
  if (profile_ == drivers::AutopilotProfile::kArduPilot) {
    // ArduCopter sends a HEARTBEAT at once when its mode changes, not only at 1 Hz: seen in
    // SITL, where a pilot's mode switch reached the companion within one control period.
    next_heartbeat_ns_ = now_ns;
  }
  if (mode != FlightMode::kOffboard) {
    failsafe_ = mode == FlightMode::kLand && failsafe ? Failsafe::kLand : Failsafe::kNone;
  } else if (profile_ == drivers::AutopilotProfile::kArduPilot) {
    // ModeGuided::angle_control_start: the target starts level at the current heading with zero
    // climb, timed now (GUID_TIMEOUT counts from here); a target sent before the switch is gone.
    setpoint_ = drivers::AttitudeSetpoint{};
    setpoint_thrust_ = 0.5;
    setpoint_ns_ = now_ns;
  }
  if (failsafe) {
    status_critical_ = true;
  } else if (profile_ == drivers::AutopilotProfile::kPx4) {
    // PX4's failsafe ends when a mode is selected that the lost condition does not affect
    // (an external or a pilot's switch); ArduPilot's failsafe.ekf stays while the EKF's
    // variance is bad, whatever the mode.
    status_critical_ = false;
  }
}

void SimAutopilot::set_gps_available(bool available, int64_t now_ns) {
  if (available == gps_ok_) {
    return;
  }
  gps_ok_ = available;
  gps_lost_ns_ = available ? -1 : now_ns;
  if (available && ekf_failsafe_) {
    ekf_failsafe_ = false;  // the variance recovers with the fix
    status_critical_ = failsafe_ == Failsafe::kLand;
  }
  events_.push_back(AutopilotEvent{now_ns, available ? "GPS: 3D fix" : "GPS: no fix", false});
}

namespace {

bool needs_position(FlightMode m) {
  return m == FlightMode::kLoiter || m == FlightMode::kMission || m == FlightMode::kReturnToLaunch;
}

}  // namespace

double SimAutopilot::offboard_loss_timeout_s() const {
  return profile_ == drivers::AutopilotProfile::kPx4 ? config_.params.of_loss_timeout_s
                                                     : config_.params.guid_timeout_s;
}

void SimAutopilot::check_position_failsafe(int64_t now_ns) {
  if (gps_ok_ || gps_lost_ns_ < 0) {
    return;
  }
  const bool px4 = profile_ == drivers::AutopilotProfile::kPx4;
  // PX4: the EKF's dead reckoning, then the failsafe's own delay; ArduPilot: as measured.
  const double delay = px4 ? config_.params.noaid_timeout_us * 1e-6 + config_.params.pos_fs_delay_s
                           : config_.ekf_failsafe_after_s;
  if (now_ns - gps_lost_ns_ < seconds_to_ns(delay)) {
    return;
  }
  if (!px4 && !ekf_failsafe_) {
    // ekf_check.cpp raises failsafe.ekf on the variance in any mode (the HEARTBEAT goes
    // MAV_STATE_CRITICAL); only a mode that needs a position is then left.
    ekf_failsafe_ = true;
    status_critical_ = true;
    events_.push_back(AutopilotEvent{now_ns, "EKF variance: EKF failsafe", false});
  }
  if (!needs_position(mode_)) {
    return;
  }
  if (px4) {
    set_mode(config_.params.posctl_navl == 0 ? FlightMode::kAltitude : FlightMode::kLand, now_ns,
             "EKF: no position estimate (COM_POSCTL_NAVL)", true);
  } else {
    set_mode(config_.params.fs_ekf_action == 2 ? FlightMode::kAltitude : FlightMode::kLand, now_ns,
             "EKF failsafe, no position (FS_EKF_ACTION)", true);
  }
}

bool SimAutopilot::pilot_mode_switch(FlightMode mode, int64_t now_ns) {
  if (needs_position(mode) && !gps_ok_) {
    events_.push_back(AutopilotEvent{now_ns,
                                     std::string("RC mode switch to ") + drivers::to_string(mode) +
                                         " refused: no position estimate",
                                     false});
    return false;
  }
  set_mode(mode, now_ns, kPilotSwitchReason, false);
  return true;
}

void SimAutopilot::failsafe_land(int64_t now_ns, const std::string& why) {
  set_mode(FlightMode::kLand, now_ns, why, true);
}

void SimAutopilot::receive(const uint8_t* data, std::size_t n, int64_t now_ns) {
  std::size_t off = 0;
  mav::Frame f;
  while (off < n) {
    off += parser_.push(data + off, n - off);
    while (parser_.next(f)) {
      handle(f, now_ns);
    }
  }
}

// PARAM_REQUEST_READ by name, answered from the modelled parameters as the firmware does:
// ArduPilot casts every value to PARAM_VALUE's float, PX4 sends an integer's bytes; a name the
// model does not have is not answered (the firmware's answer to an unknown name is silence).
void SimAutopilot::answer_parameter(const mav::ParamRequestRead& r) {
  const std::string name(r.param_id, strnlen(r.param_id, sizeof(r.param_id)));
  const bool px4 = profile_ == drivers::AutopilotProfile::kPx4;
  const auto values = config_.params.values(px4);
  for (std::size_t i = 0; i < values.size(); ++i) {
    if (values[i].first != name) {
      continue;
    }
    mav::ParamValue v;
    std::memcpy(v.param_id, r.param_id, sizeof(v.param_id));
    v.param_count = static_cast<uint16_t>(values.size());
    v.param_index = static_cast<uint16_t>(i);
    const double x = values[i].second;
    const bool integer = px4 && x == std::floor(x) && name != "MPC_THR_HOVER" &&
                         name.rfind("MPC_Z_VEL", 0) != 0 && name != "COM_OF_LOSS_T" &&
                         name != "COM_POS_FS_DELAY";
    if (integer) {
      v.param_type = 6;  // MAV_PARAM_TYPE_INT32, PARAM_ENCODE_BYTEWISE
      const auto bits = static_cast<int32_t>(x);
      std::memcpy(&v.param_value, &bits, sizeof(bits));
    } else {
      v.param_type = 9;  // REAL32 (ArduPilot: every type cast to float)
      v.param_value = static_cast<float>(x);
    }
    uint8_t buf[mav::kMaxFrameLength];
    const std::size_t len = encoder_.encode(v, buf);
    pending_out_.insert(pending_out_.end(), buf, buf + len);
    return;
  }
}

void SimAutopilot::handle(const mav::Frame& f, int64_t now_ns) {
  mav::SetAttitudeTarget sp;
  mav::CommandLong cmd;
  if (f.msgid == mav::MissionCount::kId || f.msgid == mav::MissionItemInt::kId) {
    drivers::mission::append_frames(encoder_, pending_out_, [&](drivers::mission::Outbox& box) {
      mission_rx_.on_frame(f, now_ns, box);
    });
    accept_uploaded_mission(now_ns);
    return;
  }
  mav::ParamRequestRead param;
  if (mav::decode(f, param)) {
    answer_parameter(param);
    return;
  }
  mav::RequestDataStream rds;
  if (mav::decode(f, rds)) {
    request_data_stream(rds.req_stream_id, rds.req_message_rate, rds.start_stop != 0);
    return;
  }
  if (mav::decode(f, sp)) {
    const Eigen::Quaterniond q(sp.q[0], sp.q[1], sp.q[2], sp.q[3]);
    const drivers::Euler ned = drivers::euler_from_rotation(q.normalized().toRotationMatrix());
    const drivers::Euler enu =
        drivers::euler_from_rotation(drivers::attitude_ned_frd_to_enu_flu(ned));
    setpoint_.roll_rad = enu.roll;
    setpoint_.pitch_rad = enu.pitch;
    setpoint_.yaw_rate_rad_s = -sp.body_yaw_rate;  // FRD z down -> FLU z up
    setpoint_thrust_ = sp.thrust;
    setpoint_ns_ = now_ns;
    if (mode_ == FlightMode::kOffboard && failsafe_ == Failsafe::kLevel) {
      failsafe_ = Failsafe::kNone;  // GUID_TIMEOUT: a new target is flown at once
      events_.push_back(AutopilotEvent{now_ns, "attitude targets resumed", false});
    }
  } else if (mav::decode(f, cmd)) {
    uint8_t result = mav::kResultAccepted;
    if (cmd.command == mav::kCmdDoSetMode) {
      ++mode_commands_;
      uint32_t custom = 0;
      if (profile_ == drivers::AutopilotProfile::kPx4) {
        custom =
            (static_cast<uint32_t>(cmd.param2) << 16) | (static_cast<uint32_t>(cmd.param3) << 24);
      } else {
        custom = static_cast<uint32_t>(cmd.param2);
      }
      const FlightMode wanted = drivers::decode_custom_mode(profile_, custom);
      const bool needs_gps = needs_position(wanted);
      // PX4 refuses OFFBOARD without a live setpoint stream; ArduPilot's GUIDED_NOGPS needs
      // none (ModeGuidedNoGPS::init always succeeds).
      const bool offboard_ready =
          wanted != FlightMode::kOffboard || profile_ == drivers::AutopilotProfile::kArduPilot ||
          (setpoint_ns_ >= 0 && now_ns - setpoint_ns_ <= seconds_to_ns(offboard_loss_timeout_s()));
      if (wanted == FlightMode::kUnknown || wanted == FlightMode::kOther) {
        result = mav::kResultUnsupported;
      } else if ((needs_gps && !gps_ok_) || !armed_ || !offboard_ready) {
        result = mav::kResultDenied;
      } else {
        set_mode(wanted, now_ns, "commanded by the companion", false);
        failsafe_ = Failsafe::kNone;
      }
    } else if (cmd.command == mav::kCmdSetMessageInterval) {
      result = set_message_interval(static_cast<uint32_t>(cmd.param1), cmd.param2);
    } else if (cmd.command == mav::kCmdRequestMessage) {
      // MAV_CMD_REQUEST_MESSAGE: both firmwares send the message once, at once
      // (GCS_MAVLINK::handle_command_request_message; PX4 MavlinkReceiver). HEARTBEAT only here.
      if (static_cast<uint32_t>(cmd.param1) == mav::Heartbeat::kId) {
        next_heartbeat_ns_ = now_ns;
      } else {
        result = mav::kResultUnsupported;
      }
    } else if (cmd.command == mav::kCmdComponentArmDisarm) {
      armed_ = cmd.param1 > 0.5f;
    } else if (cmd.command == mav::kCmdMissionStart) {
      ++mode_commands_;  // a mode switch too: to AUTO
      if (gps_ok_ && armed_ && !mission_.empty()) {
        auto_armed_ = true;
        set_mode(FlightMode::kMission, now_ns, "MISSION_START from the companion", false);
        failsafe_ = Failsafe::kNone;
      } else {
        result = mav::kResultDenied;
      }
    } else {
      result = mav::kResultUnsupported;
    }
    mav::CommandAck ack;
    ack.command = cmd.command;
    ack.result = result;
    ack.target_system = f.sysid;
    ack.target_component = f.compid;
    uint8_t buf[mav::kMaxFrameLength];
    const std::size_t len = encoder_.encode(ack, buf);
    pending_out_.insert(pending_out_.end(), buf, buf + len);
  }
}

void SimAutopilot::estimate(const VehicleTruth& truth, double dt) {
  std::normal_distribution<double> n01(0.0, 1.0);
  const double a = std::exp(-dt / config_.gps_tau_s);
  const double b = std::sqrt(1.0 - a * a);
  gps_error_ = a * gps_error_ + b * Eigen::Vector3d(config_.gps_sigma_m * n01(rng_),
                                                    config_.gps_sigma_m * n01(rng_),
                                                    config_.gps_vertical_sigma_m * n01(rng_));
  const double baro = truth.p_enu.z() + config_.baro_sigma_m * n01(rng_);
  if (gps_ok_ || !estimate_init_) {
    p_est_ = truth.p_enu + gps_error_;
    v_est_ = truth.v_enu;
    estimate_init_ = true;
  }
  // Altitude from the barometer (blended with GPS by a real EKF; the baro alone is enough here).
  p_est_.z() = baro;
  v_est_.z() = truth.v_enu.z();
}

ActuatorCommand SimAutopilot::vertical(double roll, double pitch, double yaw_rate, double climb,
                                       const VehicleTruth& truth) const {
  ActuatorCommand c;
  c.roll_rad = roll;
  c.pitch_rad = pitch;
  c.yaw_rate_rad_s = yaw_rate;
  const double tilt = std::max(0.5, std::cos(truth.roll) * std::cos(truth.pitch));
  c.thrust_n = vehicle_.mass_kg *
               (VehicleModel::kGravity + config_.climb_gain * (climb - v_est_.z())) / tilt;
  return c;
}

ActuatorCommand SimAutopilot::position_control(const Eigen::Vector3d& p_target,
                                               const Eigen::Vector3d& v_ff, double yaw_target,
                                               bool have_yaw, const VehicleTruth& truth) {
  Eigen::Vector2d v_d =
      v_ff.head<2>() + config_.position_gain * (p_target.head<2>() - p_est_.head<2>());
  const double v_max = std::max(2.0, v_ff.head<2>().norm() * 1.2);
  if (v_d.norm() > v_max) {
    v_d *= v_max / v_d.norm();
  }
  // Drag feed-forward (the autopilot is tuned for its airframe), then the velocity loop.
  const double k = vehicle_.drag_linear_per_s + vehicle_.drag_quadratic_per_m * v_d.norm();
  Eigen::Vector2d a = k * v_d + config_.velocity_gain * (v_d - v_est_.head<2>());
  if (a.norm() > config_.max_accel_mps2) {
    a *= config_.max_accel_mps2 / a.norm();
  }
  const double psi = truth.yaw;
  const double a_forward = a.x() * std::cos(psi) + a.y() * std::sin(psi);
  const double a_left = -a.x() * std::sin(psi) + a.y() * std::cos(psi);
  const double g = VehicleModel::kGravity;
  const double pitch =
      std::clamp(std::atan(a_forward / g), -config_.max_tilt_rad, config_.max_tilt_rad);
  const double roll =
      std::clamp(std::atan(-a_left / g), -config_.max_tilt_rad, config_.max_tilt_rad);
  double yaw_rate = 0.0;
  if (have_yaw) {
    yaw_rate = std::clamp(1.5 * std::remainder(yaw_target - psi, 2.0 * M_PI),
                          -config_.max_yaw_rate_rad_s, config_.max_yaw_rate_rad_s);
  }
  const double climb = std::clamp(config_.altitude_gain * (p_target.z() - p_est_.z()) + v_ff.z(),
                                  -climb_down_mps(), climb_up_mps());
  return vertical(roll, pitch, yaw_rate, climb, truth);
}

// The take-off's height target. ArduCopter climbs at WPNAV_SPEED_UP (climb_up_mps); PX4's
// take-off climbs at MPC_TKO_SPEED, reached over MPC_TKO_RAMP_T (FlightTaskAuto's smooth
// take-off), not at MPC_Z_VEL_MAX_UP: v1.15.4 SITL took 12.4 s from "Takeoff detected" to
// 11.5 m, the simulation at 3 m/s 4.7 s. A target that leads the vehicle by the climb rate over
// the altitude gain asks for that rate, and for less once it is near the mission's height.
double SimAutopilot::takeoff_height(int64_t now_ns) {
  const double final_z = mission_.front().z();
  if (profile_ != drivers::AutopilotProfile::kPx4) {
    return final_z;
  }
  if (takeoff_start_ns_ < 0) {
    takeoff_start_ns_ = now_ns;
  }
  const double ramp_s = config_.params.tko_ramp_s;
  const double since_s = ns_to_seconds(now_ns - takeoff_start_ns_);
  const double climb =
      config_.params.tko_speed_mps * (ramp_s > 0.0 ? std::min(1.0, since_s / ramp_s) : 1.0);
  return std::min(final_z, p_est_.z() + climb / config_.altitude_gain);
}

// The firmware's vertical speed limits: ArduPilot's WPNAV_SPEED_UP / DN (the climb rates
// thrust 1 and 0 stand for, and AUTO's), PX4's MPC_Z_VEL_MAX_UP / DN.
double SimAutopilot::climb_up_mps() const {
  return profile_ == drivers::AutopilotProfile::kPx4 ? config_.params.z_vel_max_up_mps
                                                     : config_.params.wpnav_speed_up_cms / 100.0;
}

double SimAutopilot::climb_down_mps() const {
  return profile_ == drivers::AutopilotProfile::kPx4 ? config_.params.z_vel_max_dn_mps
                                                     : config_.params.wpnav_speed_dn_cms / 100.0;
}

ActuatorCommand SimAutopilot::control(int64_t now_ns, const VehicleTruth& truth, double dt) {
  estimate(truth, dt);
  check_position_failsafe(now_ns);
  return fly(now_ns, truth);
}

ActuatorCommand SimAutopilot::fly(int64_t now_ns, const VehicleTruth& truth) {
  if (!armed_) {
    return ActuatorCommand{};
  }
  if (!hold_init_) {
    hold_target_ = p_est_;
    hold_yaw_ = truth.yaw;
    hold_init_ = true;
  }
  const double g = VehicleModel::kGravity;
  switch (mode_) {
    case FlightMode::kLoiter:
      if (truth.landed) {
        return ActuatorCommand{0.0, 0.0, 0.0, 0.5 * vehicle_.mass_kg * g};  // idle on the pad
      }
      return position_control(hold_target_, Eigen::Vector3d::Zero(), hold_yaw_, true, truth);
    case FlightMode::kMission: {
      if (mission_.empty()) {
        return position_control(hold_target_, Eigen::Vector3d::Zero(), hold_yaw_, true, truth);
      }
      if (taking_off_ && truth.landed && !auto_armed_) {
        // ArduCopter's AUTO entered on the pad by DO_SET_MODE waits for the pilot's throttle
        // (ap.auto_armed); MISSION_START starts it.
        return ActuatorCommand{0.0, 0.0, 0.0, 0.5 * vehicle_.mass_kg * g};
      }
      if (taking_off_) {
        const Eigen::Vector3d target(hold_target_.x(), hold_target_.y(), takeoff_height(now_ns));
        if (std::abs(p_est_.z() - mission_.front().z()) < 0.5) {
          taking_off_ = false;
          events_.push_back(AutopilotEvent{now_ns, "mission: take-off complete", false});
        }
        return position_control(target, Eigen::Vector3d::Zero(), hold_yaw_, true, truth);
      }
      if (mission_done_ || leg_ + 1 >= mission_.size()) {
        if (!mission_done_) {
          mission_done_ = true;
          events_.push_back(AutopilotEvent{now_ns, "mission: last waypoint reached", false});
          if (profile_ == drivers::AutopilotProfile::kPx4) {
            // PX4's navigator holds once the last item is reached, in AUTO.LOITER ("Mission
            // finished, loitering"; v1.15.4 SITL on the bench); ArduCopter stays in AUTO.
            set_mode(FlightMode::kLoiter, now_ns, "mission finished, loitering", false);
            return position_control(mission_.back(), Eigen::Vector3d::Zero(), hold_yaw_, true,
                                    truth);
          }
        }
        return position_control(mission_.back(), Eigen::Vector3d::Zero(), hold_yaw_, false, truth);
      }
      const Eigen::Vector3d& a = mission_[leg_];
      const Eigen::Vector3d& b = mission_[leg_ + 1];
      const Eigen::Vector2d ab = (b - a).head<2>();
      const double len = std::max(ab.norm(), 1e-6);
      const Eigen::Vector2d dir = ab / len;
      const double s = std::clamp((p_est_.head<2>() - a.head<2>()).dot(dir), 0.0, len);
      const Eigen::Vector2d carrot = a.head<2>() + dir * std::min(len, s + config_.lookahead_m);
      const double to_end = (b.head<2>() - p_est_.head<2>()).norm();
      double speed = mission_speed_;
      if (leg_ + 2 < mission_.size()) {
        // Slow for the corner: v^2 = v_corner^2 + 2 a d.
        speed = std::min(speed, std::sqrt(config_.corner_speed_mps * config_.corner_speed_mps +
                                          2.0 * 1.2 * std::max(0.0, to_end - 1.0)));
      } else {
        speed = std::min(speed, std::sqrt(2.0 * 1.0 * to_end) + 0.3);
      }
      const Eigen::Vector2d towards = carrot - p_est_.head<2>();
      const Eigen::Vector2d v = towards.norm() > 1e-6
                                    ? Eigen::Vector2d(towards.normalized() * speed)
                                    : Eigen::Vector2d::Zero();
      const double z = a.z() + (b.z() - a.z()) * s / len;
      hold_yaw_ = leg_ < leg_yaw_.size() ? leg_yaw_[leg_] : std::atan2(dir.y(), dir.x());
      if (to_end < config_.waypoint_radius_m) {
        ++leg_;
      }
      // The carrot sets the velocity; the position term only holds the leg's altitude.
      ActuatorCommand c =
          position_control(Eigen::Vector3d(p_est_.x(), p_est_.y(), z),
                           Eigen::Vector3d(v.x(), v.y(), 0.0), hold_yaw_, true, truth);
      hold_target_ = p_est_;
      return c;
    }
    case FlightMode::kOffboard:
      return offboard(now_ns, truth);
    case FlightMode::kAltitude:
      return vertical(0.0, 0.0, 0.0,
                      std::clamp(config_.altitude_gain * (hold_target_.z() - p_est_.z()),
                                 -climb_down_mps(), climb_up_mps()),
                      truth);
    case FlightMode::kLand:
      if (truth.landed) {
        if (armed_) {
          armed_ = false;
          events_.push_back(AutopilotEvent{now_ns, "landed: disarmed", false});
        }
        return ActuatorCommand{};
      }
      if (gps_ok_) {
        ActuatorCommand c =
            position_control(hold_target_, Eigen::Vector3d::Zero(), hold_yaw_, false, truth);
        return vertical(c.roll_rad, c.pitch_rad, 0.0, -config_.land_speed_mps, truth);
      }
      return vertical(0.0, 0.0, 0.0, -config_.land_speed_mps, truth);
    default:
      return vertical(0.0, 0.0, 0.0, 0.0, truth);
  }
}

void SimAutopilot::offboard_lost(int64_t now_ns) {
  if (profile_ == drivers::AutopilotProfile::kArduPilot) {
    // GUID_TIMEOUT: level, zero climb, and GUIDED_NOGPS stays the mode.
    failsafe_ = Failsafe::kLevel;
    events_.push_back(AutopilotEvent{
        now_ns, "no attitude target for GUID_TIMEOUT: level, zero climb, mode unchanged", true});
    return;
  }
  // COM_OBL_RC_ACT, with PX4's fallback for the modes that need a position it does not have.
  FlightMode to = FlightMode::kAltitude;  // Position (0) and Altitude (1) fly as ALTCTL; Manual (2)
  switch (config_.params.obl_rc_action) {
    case 3:
      to = gps_ok_ ? FlightMode::kReturnToLaunch : FlightMode::kLand;
      break;
    case 4:
      to = FlightMode::kLand;
      break;
    case 5:
      to = gps_ok_ ? FlightMode::kLoiter : FlightMode::kAltitude;
      break;
    default:
      to = gps_ok_ && config_.params.obl_rc_action == 0 ? FlightMode::kLoiter
                                                        : FlightMode::kAltitude;
      break;
  }
  set_mode(to, now_ns, "offboard setpoints lost for COM_OF_LOSS_T (COM_OBL_RC_ACT)", true);
}

ActuatorCommand SimAutopilot::offboard(int64_t now_ns, const VehicleTruth& truth) {
  const bool stale =
      setpoint_ns_ < 0 || now_ns - setpoint_ns_ > seconds_to_ns(offboard_loss_timeout_s());
  if (stale && failsafe_ == Failsafe::kNone) {
    offboard_lost(now_ns);
    if (mode_ != FlightMode::kOffboard) {
      return fly(now_ns, truth);  // the failsafe's mode flies from now
    }
  }
  if (failsafe_ == Failsafe::kLevel) {
    return vertical(0.0, 0.0, 0.0, 0.0, truth);
  }
  if (profile_ == drivers::AutopilotProfile::kArduPilot) {
    // GUID_OPTIONS bit 3 clear: thrust is a climb rate, 0.5 holding altitude.
    const double t = setpoint_thrust_ - 0.5;
    const double climb = t >= 0.0 ? 2.0 * t * climb_up_mps() : 2.0 * t * climb_down_mps();
    // The firmware's position controller shapes the climb rate it is given: at most
    // WPNAV_ACCEL_Z of change per second (input_vel_accel_z, with the limits
    // ModeGuided::angle_control_start sets from AC_WPNav). In SITL a reversal from +1.5 to
    // -1.5 m/s took over a second, which the simulation must show too.
    const double dt = last_offboard_ns_ < 0 ? 0.0 : ns_to_seconds(now_ns - last_offboard_ns_);
    last_offboard_ns_ = now_ns;
    const double step = config_.params.wpnav_accel_z_cmss / 100.0 * dt;
    climb_target_ += std::clamp(climb - climb_target_, -step, step);
    return vertical(setpoint_.roll_rad, setpoint_.pitch_rad, setpoint_.yaw_rate_rad_s,
                    climb_target_, truth);
  }
  ActuatorCommand c;
  c.roll_rad = setpoint_.roll_rad;
  c.pitch_rad = setpoint_.pitch_rad;
  c.yaw_rate_rad_s = setpoint_.yaw_rate_rad_s;
  c.thrust_n =
      setpoint_thrust_ / config_.params.thr_hover * vehicle_.mass_kg * VehicleModel::kGravity;
  return c;
}

// PX4's MISSION_CURRENT (mavlink_mission.cpp: on each change and once a second): the item
// flown to, the last one from the start of the last leg on; the waypoints are the mission's
// last items.
mav::MissionCurrent SimAutopilot::mission_current() const {
  mav::MissionCurrent c;
  c.total = mission_items_;
  const std::size_t first_waypoint =
      mission_items_ - std::min<std::size_t>(mission_items_, mission_.size());
  const std::size_t target =
      mission_done_ || taking_off_ ? (mission_done_ ? mission_.size() - 1 : 0) : leg_ + 1;
  c.seq = static_cast<uint16_t>(std::min<std::size_t>(first_waypoint + target, mission_items_ - 1));
  return c;
}

void SimAutopilot::transmit(int64_t now_ns, const VehicleTruth& truth, std::vector<uint8_t>& out) {
  if (boot_ns_ < 0) {
    boot_ns_ = now_ns;
  }
  // Re-requests a lost item.
  drivers::mission::append_frames(
      encoder_, out, [&](drivers::mission::Outbox& box) { mission_rx_.poll(now_ns, box); });
  out.insert(out.end(), pending_out_.begin(), pending_out_.end());
  pending_out_.clear();
  uint8_t buf[mav::kMaxFrameLength];
  auto put = [&](std::size_t len) { out.insert(out.end(), buf, buf + len); };
  const uint32_t boot_ms = static_cast<uint32_t>((now_ns - boot_ns_) / kNsPerMs);
  if (now_ns >= next_heartbeat_ns_) {
    mav::Heartbeat hb;
    hb.type = mav::kMavTypeQuadrotor;
    hb.autopilot = profile_ == drivers::AutopilotProfile::kPx4 ? mav::kMavAutopilotPx4
                                                               : mav::kMavAutopilotArdupilotmega;
    hb.base_mode = static_cast<uint8_t>(mav::kModeFlagCustomModeEnabled |
                                        (armed_ ? mav::kModeFlagSafetyArmed : 0));
    hb.custom_mode = drivers::encode_custom_mode(profile_, mode_);
    // MAV_STATE_CRITICAL while a failsafe is active, as both firmwares report it.
    hb.system_status = !armed_            ? mav::kMavStateStandby
                       : status_critical_ ? mav::kMavStateCritical
                                          : mav::kMavStateActive;
    put(encoder_.encode(hb, buf));
    next_heartbeat_ns_ = now_ns + kNsPerSecond;
  }
  foreign_.transmit(now_ns, out);
  using drivers::TelemetryStream;
  if (stream_due(TelemetryStream::kAttitude, now_ns, next_attitude_ns_) && !attitude_silent_) {
    mav::Attitude att;
    att.time_boot_ms = boot_ms;
    const drivers::Euler ned = drivers::attitude_enu_flu_to_ned_frd(
        rotation_from_euler(truth.roll, truth.pitch, truth.yaw));
    att.roll = static_cast<float>(ned.roll);
    att.pitch = static_cast<float>(ned.pitch);
    att.yaw = static_cast<float>(ned.yaw);
    const Eigen::Vector3d w = drivers::flu_to_frd(truth.rates_flu);
    att.rollspeed = static_cast<float>(w.x());
    att.pitchspeed = static_cast<float>(w.y());
    att.yawspeed = static_cast<float>(w.z());
    if (nan_attitude_pending_) {
      att.yaw = std::numeric_limits<float>::quiet_NaN();  // telemetry_nan: one bad message
      nan_attitude_pending_ = false;
    }
    put(encoder_.encode(att, buf));
  }
  if (gps_ok_ && stream_due(TelemetryStream::kLocalPosition, now_ns, next_position_ns_)) {
    mav::LocalPositionNed pos;
    pos.time_boot_ms = boot_ms;
    const Eigen::Vector3d p = drivers::enu_to_ned(p_est_);
    const Eigen::Vector3d v = drivers::enu_to_ned(v_est_);
    pos.x = static_cast<float>(p.x());
    pos.y = static_cast<float>(p.y());
    pos.z = static_cast<float>(p.z());
    pos.vx = static_cast<float>(v.x());
    pos.vy = static_cast<float>(v.y());
    pos.vz = static_cast<float>(v.z());
    put(encoder_.encode(pos, buf));
  }
  if (stream_due(TelemetryStream::kVfrHud, now_ns, next_hud_ns_)) {
    // VFR_HUD: altitude and vertical speed from the baro-aided estimate, which GPS loss
    // leaves valid.
    mav::VfrHud hud;
    hud.groundspeed = static_cast<float>(v_est_.head<2>().norm());
    hud.alt = static_cast<float>(site_.alt0_m + p_est_.z());
    hud.climb = static_cast<float>(v_est_.z());
    hud.heading = static_cast<int16_t>(std::lround(
        std::fmod(90.0 - truth.yaw * 180.0 / M_PI + 720.0, 360.0)));  // compass: 0 north, cw
    put(encoder_.encode(hud, buf));
  }
  if (stream_due(TelemetryStream::kGpsRaw, now_ns, next_gps_ns_)) {
    mav::GpsRawInt gps;
    gps.time_usec = static_cast<uint64_t>((now_ns - boot_ns_) / 1000);
    const Eigen::Vector3d p = truth.p_enu + gps_error_;
    enu_to_lat_lon(site_, p.x(), p.y(), gps.lat, gps.lon);
    gps.alt = static_cast<int32_t>((site_.alt0_m + p.z()) * 1000.0);
    gps.fix_type = gps_ok_ ? mav::kGpsFix3d : mav::kGpsFixNone;
    gps.satellites_visible = gps_ok_ ? 14 : 0;
    gps.eph = gps_ok_ ? 80 : 9999;
    gps.epv = gps_ok_ ? 120 : 9999;
    put(encoder_.encode(gps, buf));
  }
  if (profile_ == drivers::AutopilotProfile::kPx4 && mission_items_ > 0 &&
      now_ns >= next_mission_current_ns_) {
    put(encoder_.encode(mission_current(), buf));
    next_mission_current_ns_ = now_ns + kNsPerSecond;
  }
  if (stream_due(TelemetryStream::kSysStatus, now_ns, next_sys_ns_)) {
    mav::SysStatus sys;
    const double hours = ns_to_seconds(now_ns - boot_ns_) / 3600.0;
    sys.voltage_battery = static_cast<uint16_t>(std::max(21.0, 25.2 - 6.0 * hours) * 1000.0);
    sys.battery_remaining = static_cast<int8_t>(std::max(0.0, 100.0 - 150.0 * hours));
    sys.current_battery = 3500;
    put(encoder_.encode(sys, buf));
  }
}

}  // namespace homeward::hil
