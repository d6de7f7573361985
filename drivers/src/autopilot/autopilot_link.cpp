#include "homeward/drivers/autopilot/autopilot_link.hpp"

#include <cstring>

#include <algorithm>
#include <cmath>
#include <initializer_list>
#include <limits>

#include "homeward/common/clock.hpp"
#include "homeward/drivers/autopilot/frame_conversion.hpp"
#include "homeward/drivers/mavlink/constants.hpp"
#include "homeward/drivers/mavlink/messages.hpp"

namespace homeward::drivers {

using namespace mavlink;

namespace {

// PX4 px4_custom_mode.h: main modes and AUTO sub modes; custom_mode = main << 16 | sub << 24.
constexpr uint32_t kPx4Manual = 1, kPx4Altctl = 2, kPx4Posctl = 3, kPx4Auto = 4, kPx4Acro = 5,
                   kPx4Offboard = 6, kPx4Stabilized = 7;
constexpr uint32_t kPx4AutoLoiter = 3, kPx4AutoMission = 4, kPx4AutoRtl = 5, kPx4AutoLand = 6;
// ArduPilot Copter flight mode numbers (mode.h).
constexpr uint32_t kApStabilize = 0, kApAcro = 1, kApAltHold = 2, kApAuto = 3, kApGuided = 4,
                   kApLoiter = 5, kApRtl = 6, kApLand = 9, kApPosHold = 16, kApGuidedNoGps = 20;

bool all_finite(std::initializer_list<float> values) {
  for (float v : values) {
    if (!std::isfinite(v)) {
      return false;
    }
  }
  return true;
}

}  // namespace

void AutopilotConfig::read(const ConfigNode& n) {
  n.read("device", device);
  n.read("baud", baud);
  std::string p = profile == AutopilotProfile::kPx4 ? "px4" : "ardupilot";
  n.read("profile", p);
  n.require(p == "px4" || p == "ardupilot", "profile", "must be px4 or ardupilot");
  profile = p == "px4" ? AutopilotProfile::kPx4 : AutopilotProfile::kArduPilot;
  n.read_byte("system_id", system_id, 1, 255);
  n.read_byte("component_id", component_id, 1, 255);
  n.read_byte("target_system", target_system, 1, 255);
  n.read_byte("target_component", target_component, 0, 255);
  n.read("setpoint_rate_hz", setpoint_rate_hz);
  n.read("io_priority", io_priority);
  n.read("io_cpu", io_cpu);
  n.read("heartbeat_rate_hz", heartbeat_rate_hz);
  n.read("link_timeout_s", link_timeout_s);
  n.read("setpoint_max_age_s", setpoint_max_age_s);
  n.read("offboard_stream_lead_s", offboard_stream_lead_s);
  n.read("command_retry_s", command_retry_s);
  n.read("command_attempts", command_attempts);
  n.read("heartbeat_hold_s", heartbeat_hold_s);
  n.read("climb_rate_max_up_mps", climb_rate_max_up_mps);
  n.read("climb_rate_max_down_mps", climb_rate_max_down_mps);
  n.read("hover_thrust", hover_thrust);
  n.read("climb_kp", climb_kp);
  n.read("climb_ki", climb_ki);
  n.read("climb_max_age_s", climb_max_age_s);
  n.read("thrust_min", thrust_min);
  n.read("thrust_max", thrust_max);
  n.read("signing_key_hex", signing_key_hex);
  telemetry.read(n.section("telemetry"));
}

void AutopilotConfig::validate(const ConfigNode& n) const {
  n.require(io_priority >= 0 && io_priority <= 99, "io_priority", "must be 0 (normal) to 99");
  n.require(setpoint_rate_hz > 2.0 && setpoint_rate_hz <= 500.0, "setpoint_rate_hz",
            "must be in (2, 500] Hz (PX4 needs more than 2 Hz)");
  n.require(heartbeat_rate_hz >= 1.0, "heartbeat_rate_hz", "must be at least 1 Hz");
  n.require(link_timeout_s > 0.0, "link_timeout_s", "must be > 0");
  n.require(setpoint_max_age_s > 0.0, "setpoint_max_age_s", "must be > 0");
  n.require(command_attempts >= 1, "command_attempts", "must be at least 1");
  n.require(heartbeat_hold_s >= 0.0 && heartbeat_hold_s <= 0.5, "heartbeat_hold_s",
            "must be in [0, 0.5] s");
  n.require(climb_rate_max_up_mps > 0.0 && climb_rate_max_down_mps > 0.0, "climb_rate_max_up_mps",
            "climb rate limits must be > 0");
  n.require(hover_thrust > 0.0 && hover_thrust < 1.0, "hover_thrust", "must be in (0, 1)");
  n.require(climb_max_age_s > 0.0 && climb_max_age_s <= 2.0, "climb_max_age_s",
            "must be in (0, 2] s");
  n.require(thrust_min >= 0.0 && thrust_max <= 1.0 && thrust_min < thrust_max, "thrust_min",
            "need 0 <= thrust_min < thrust_max <= 1");
  SecretKey k{};
  n.require(signing_key_hex.empty() || parse_signing_key(signing_key_hex, k), "signing_key_hex",
            "must be 64 hexadecimal digits");
  telemetry.validate(n.section("telemetry"));
}

uint32_t encode_custom_mode(AutopilotProfile profile, FlightMode mode) {
  if (profile == AutopilotProfile::kPx4) {
    auto px4 = [](uint32_t main, uint32_t sub) { return (main << 16) | (sub << 24); };
    switch (mode) {
      case FlightMode::kStabilize:
        return px4(kPx4Manual, 0);
      case FlightMode::kAltitude:
        return px4(kPx4Altctl, 0);
      case FlightMode::kPosition:
        return px4(kPx4Posctl, 0);
      case FlightMode::kAcro:
        return px4(kPx4Acro, 0);
      case FlightMode::kMission:
        return px4(kPx4Auto, kPx4AutoMission);
      case FlightMode::kOffboard:
        return px4(kPx4Offboard, 0);
      case FlightMode::kLoiter:
        return px4(kPx4Auto, kPx4AutoLoiter);
      case FlightMode::kLand:
        return px4(kPx4Auto, kPx4AutoLand);
      case FlightMode::kReturnToLaunch:
        return px4(kPx4Auto, kPx4AutoRtl);
      default:
        return 0;
    }
  }
  switch (mode) {
    case FlightMode::kStabilize:
      return kApStabilize;
    case FlightMode::kAltitude:
      return kApAltHold;  // flies without GPS, unlike LOITER
    case FlightMode::kPosition:
      return kApPosHold;
    case FlightMode::kAcro:
      return kApAcro;
    case FlightMode::kMission:
      return kApAuto;
    case FlightMode::kOffboard:
      return kApGuidedNoGps;
    case FlightMode::kLoiter:
      return kApLoiter;
    case FlightMode::kLand:
      return kApLand;
    case FlightMode::kReturnToLaunch:
      return kApRtl;
    default:
      return kApStabilize;
  }
}

FlightMode decode_custom_mode(AutopilotProfile profile, uint32_t cm) {
  if (profile == AutopilotProfile::kPx4) {
    const uint32_t main = (cm >> 16) & 0xFF;
    const uint32_t sub = (cm >> 24) & 0xFF;
    switch (main) {
      case kPx4Manual:
      case kPx4Stabilized:
        return FlightMode::kStabilize;
      case kPx4Altctl:
        return FlightMode::kAltitude;
      case kPx4Posctl:
        return FlightMode::kPosition;
      case kPx4Acro:
        return FlightMode::kAcro;
      case kPx4Offboard:
        return FlightMode::kOffboard;
      case kPx4Auto:
        switch (sub) {
          case kPx4AutoMission:
            return FlightMode::kMission;
          case kPx4AutoLoiter:
            return FlightMode::kLoiter;
          case kPx4AutoRtl:
            return FlightMode::kReturnToLaunch;
          case kPx4AutoLand:
            return FlightMode::kLand;
          default:
            return FlightMode::kOther;  // takeoff, follow-me, precision land...
        }
      default:
        return FlightMode::kOther;
    }
  }
  switch (cm) {
    case kApStabilize:
      return FlightMode::kStabilize;
    case kApAcro:
      return FlightMode::kAcro;
    case kApAltHold:
      return FlightMode::kAltitude;
    case kApPosHold:
      return FlightMode::kPosition;
    case kApAuto:
      return FlightMode::kMission;
    case kApGuidedNoGps:
      return FlightMode::kOffboard;
    case kApLoiter:
      return FlightMode::kLoiter;
    case kApRtl:
      return FlightMode::kReturnToLaunch;
    case kApLand:
      return FlightMode::kLand;
    default:
      // GUIDED (it flies to positions, needs GPS, and is not what homeward asks for), CIRCLE,
      // DRIFT, SPORT...: a mode, but never homeward's.
      return FlightMode::kOther;
  }
}

const char* ardupilot_mode_name(uint32_t cm) {
  switch (cm) {
    case kApStabilize:
      return "STABILIZE";
    case kApAcro:
      return "ACRO";
    case kApAltHold:
      return "ALT_HOLD";
    case kApAuto:
      return "AUTO";
    case kApGuided:
      return "GUIDED";
    case kApLoiter:
      return "LOITER";
    case kApRtl:
      return "RTL";
    case kApLand:
      return "LAND";
    case kApPosHold:
      return "POSHOLD";
    case kApGuidedNoGps:
      return "GUIDED_NOGPS";
    default:
      return "MODE?";
  }
}

// PX4's px4_custom_mode.h: main mode in bits 16-23, the AUTO sub mode in bits 24-31; the names
// as commander prints them.
std::string px4_mode_name(uint32_t cm) {
  static constexpr const char* kMain[] = {"MODE?", "MANUAL",   "ALTCTL",     "POSCTL",   "AUTO",
                                          "ACRO",  "OFFBOARD", "STABILIZED", "RATTITUDE"};
  static constexpr const char* kAuto[] = {"?",   "READY", "TAKEOFF", "LOITER",        "MISSION",
                                          "RTL", "LAND",  "RTGS",    "FOLLOW_TARGET", "PRECLAND"};
  const uint32_t main = (cm >> 16) & 0xFF;
  const uint32_t sub = (cm >> 24) & 0xFF;
  if (main >= sizeof(kMain) / sizeof(kMain[0])) {
    return "MODE?";
  }
  if (main != kPx4Auto) {
    return kMain[main];
  }
  return std::string("AUTO.") + (sub < sizeof(kAuto) / sizeof(kAuto[0]) ? kAuto[sub] : "?");
}

void set_mode_params(AutopilotProfile profile, FlightMode mode, float& param2, float& param3) {
  const uint32_t cm = encode_custom_mode(profile, mode);
  if (profile == AutopilotProfile::kPx4) {
    param2 = static_cast<float>((cm >> 16) & 0xFF);
    param3 = static_cast<float>((cm >> 24) & 0xFF);
  } else {
    param2 = static_cast<float>(cm);
    param3 = 0.0f;
  }
}

uint16_t mode_command(AutopilotProfile profile, FlightMode mode) {
  // ArduCopter's AUTO, entered on the ground by DO_SET_MODE, waits for the pilot's throttle
  // before it takes off (ap.auto_armed); MAV_CMD_MISSION_START switches to AUTO and starts the
  // mission in one command (GCS_MAVLINK_Copter::handle_command_long_packet).
  return profile == AutopilotProfile::kArduPilot && mode == FlightMode::kMission ? kCmdMissionStart
                                                                                 : kCmdDoSetMode;
}

AutopilotLink::AutopilotLink(const AutopilotConfig& config)
    : config_(config),
      encoder_(config.system_id, config.component_id),
      mission_(config.target_system, config.target_component),
      streams_(config.telemetry, config.target_system, config.target_component),
      parameters_(config.profile, config.target_system, config.target_component,
                  config.command_retry_s, config.command_attempts),
      climb_up_mps_(config.climb_rate_max_up_mps),
      climb_down_mps_(config.climb_rate_max_down_mps),
      hover_thrust_(config.hover_thrust) {
  SecretKey key{};
  if (!config.signing_key_hex.empty() && parse_signing_key(config.signing_key_hex, key)) {
    encoder_.enable_signing(key, 0);
  }
}

void AutopilotLink::upload_mission(const mission::Mission& m, int64_t now_ns) {
  mission_.start(m, now_ns);
}

void AutopilotLink::on_frame(const Frame& f, int64_t now_ns) {
  if (f.sysid != config_.target_system) {
    return;
  }
  // Only the autopilot's component speaks for the autopilot: a camera, a gimbal or an ADS-B
  // receiver on the vehicle's system id sends HEARTBEATs of its own (MAV_AUTOPILOT_GENERIC,
  // custom_mode 0, which would decode as STABILIZE: a "pilot takeover"). target_component 0
  // (MAV_COMP_ID_ALL) takes any.
  if (config_.target_component != 0 && f.compid != config_.target_component) {
    ++telemetry_.frames_foreign;
    return;
  }
  ++telemetry_.frames_in;
  if (mission_.active() && (f.msgid == MissionRequestInt::kId || f.msgid == MissionRequest::kId ||
                            f.msgid == MissionAck::kId)) {
    mission::Outbox box{encoder_, mission_out_.data() + mission_out_len_,
                        mission_out_.size() - mission_out_len_};
    mission_.on_frame(f, now_ns, box);
    mission_out_len_ += box.used;  // a request beyond the room is asked again on its timeout
    return;
  }
  streams_.on_frame(f, now_ns);
  ParamValue param;
  if (decode(f, param)) {
    if (parameters_.on_value(param)) {
      apply_parameters();
    }
    return;
  }
  MissionCurrent current;
  if (decode(f, current)) {
    telemetry_.mission_seq = current.seq;
    telemetry_.mission_total = current.total;
    telemetry_.mission_t_ns = now_ns;
    return;
  }
  Heartbeat hb;
  Attitude att;
  LocalPositionNed pos;
  GpsRawInt gps;
  SysStatus sys;
  CommandAck ack;
  VfrHud hud;
  if (decode(f, hb)) {
    if (hb.type == kMavTypeGcs || hb.autopilot == kMavAutopilotInvalid) {
      return;  // another companion or a ground station, not the autopilot
    }
    streams_.on_heartbeat(now_ns, seconds_to_ns(config_.link_timeout_s));
    telemetry_.last_heartbeat_ns = now_ns;
    heard_heartbeat_ = true;
    telemetry_.armed = (hb.base_mode & kModeFlagSafetyArmed) != 0;
    telemetry_.custom_mode = hb.custom_mode;
    telemetry_.mode = decode_custom_mode(config_.profile, hb.custom_mode);
    telemetry_.system_status = hb.system_status;
    telemetry_.failsafe_active =
        hb.system_status == kMavStateCritical || hb.system_status == kMavStateEmergency;
  } else if (decode(f, att)) {
    if (!all_finite({att.roll, att.pitch, att.yaw, att.rollspeed, att.pitchspeed, att.yawspeed})) {
      ++telemetry_.frames_nonfinite;
      return;  // the last good attitude stays, and ages: the safety monitor judges its age
    }
    const Eigen::Matrix3d C = attitude_ned_frd_to_enu_flu(Euler{att.roll, att.pitch, att.yaw});
    const Eigen::Quaterniond q(C);
    telemetry_.q_enu_flu[0] = q.w();
    telemetry_.q_enu_flu[1] = q.x();
    telemetry_.q_enu_flu[2] = q.y();
    telemetry_.q_enu_flu[3] = q.z();
    const Euler e = euler_from_rotation(C);
    telemetry_.roll_rad = e.roll;
    telemetry_.pitch_rad = e.pitch;
    telemetry_.yaw_rad = e.yaw;
    const Eigen::Vector3d w =
        frd_to_flu(Eigen::Vector3d(att.rollspeed, att.pitchspeed, att.yawspeed));
    for (int i = 0; i < 3; ++i) {
      telemetry_.rates_flu_rad_s[i] = w[i];
    }
    telemetry_.attitude_t_ns = now_ns;
  } else if (decode(f, pos)) {
    if (!all_finite({pos.x, pos.y, pos.z, pos.vx, pos.vy, pos.vz})) {
      ++telemetry_.frames_nonfinite;
      return;
    }
    const Eigen::Vector3d p = ned_to_enu(Eigen::Vector3d(pos.x, pos.y, pos.z));
    const Eigen::Vector3d v = ned_to_enu(Eigen::Vector3d(pos.vx, pos.vy, pos.vz));
    for (int i = 0; i < 3; ++i) {
      telemetry_.position_enu_m[i] = p[i];
      telemetry_.velocity_enu_mps[i] = v[i];
    }
    telemetry_.position_t_ns = now_ns;
  } else if (decode(f, hud)) {
    if (!all_finite({hud.climb})) {
      ++telemetry_.frames_nonfinite;
      return;
    }
    telemetry_.climb_rate_mps = hud.climb;
    telemetry_.climb_t_ns = now_ns;
  } else if (decode(f, gps)) {
    telemetry_.gps_fix_type = gps.fix_type;
    telemetry_.gps_satellites = gps.satellites_visible;
    telemetry_.gps_ok = gps.fix_type >= kGpsFix3d;
    streams_.set_gps_ok(telemetry_.gps_ok);
    telemetry_.gps_lat_e7 = gps.lat;
    telemetry_.gps_lon_e7 = gps.lon;
    telemetry_.gps_alt_mm = gps.alt;
    telemetry_.gps_t_ns = now_ns;
  } else if (decode(f, sys)) {
    telemetry_.battery_voltage_v = sys.voltage_battery / 1000.0;
    telemetry_.battery_remaining_pct = sys.battery_remaining;
  } else if (decode(f, ack)) {
    on_command_ack(ack, now_ns);
  }
}

void AutopilotLink::on_command_ack(const CommandAck& ack, int64_t now_ns) {
  if (ack.command == kCmdSetMessageInterval) {
    streams_.on_ack(ack.result, now_ns);
  }
  // The answer to our own command: the ACK's target (a MAVLink 2 extension; 0 where the
  // sender left it out) names the system and component that sent the COMMAND_LONG.
  const bool ours = (ack.target_system == 0 || ack.target_system == config_.system_id) &&
                    (ack.target_component == 0 || ack.target_component == config_.component_id);
  if (pending_ && ours && ack.command == mode_command(config_.profile, pending_->request.mode)) {
    const bool ok = ack.result == kResultAccepted;
    // IN_PROGRESS (5) is not final: wait for the real answer. TEMPORARILY_REJECTED is "valid,
    // but cannot be executed at this time" (MAV_RESULT): asked again on the retry schedule
    // while attempts are left. PX4 v1.15.4 answers AUTO.MISSION so for the moment after a
    // mission upload, before its navigator has checked the new mission (SITL on the bench).
    const bool again =
        ack.result == kResultTemporarilyRejected && pending_->attempts < config_.command_attempts;
    if (ack.result != 5 && !again) {
      result_ = ModeResult{pending_->request.id, pending_->request.mode, ok, ack.result};
      pending_.reset();
    }
  }
}

void AutopilotLink::request_mode(const ModeRequest& request, int64_t now_ns) {
  if (pending_) {
    result_ = ModeResult{pending_->request.id, pending_->request.mode, false, 255};
  }
  if (request.mode == FlightMode::kUnknown) {
    pending_.reset();  // withdrawn: no retry goes out after a takeover
    return;
  }
  pending_ = Pending{request, 0, now_ns, 0};
}

float AutopilotLink::thrust_for(double climb_rate_mps, double dt_s, int64_t now_ns) {
  if (config_.profile == AutopilotProfile::kArduPilot) {
    // 0.5 holds altitude; 1 and 0 stand for the maximum climb and descent rates.
    const double t = climb_rate_mps >= 0.0 ? 0.5 + 0.5 * climb_rate_mps / climb_up_mps_
                                           : 0.5 + 0.5 * climb_rate_mps / climb_down_mps_;
    return static_cast<float>(std::clamp(t, 0.0, 1.0));
  }
  // PX4: normalised thrust. PI on the vertical-speed error around the hover thrust, with the
  // tilt's cosine compensated so that tilting to accelerate does not sink the vehicle. The
  // vertical speed is LOCAL_POSITION_NED's while it comes; PX4 stops sending it when the
  // horizontal estimate goes (after GPS loss), and then VFR_HUD's climb, the baro-aided EKF's
  // vertical speed, which stays valid. With neither fresh, the loop does not run on an old
  // error: the integrator is frozen and the thrust is the hover thrust it had learned.
  // The vehicle's own vertical speed limits (MPC_Z_VEL_MAX_UP/DN, those of PX4's position
  // modes) bound the climb rate the loop tracks: a climb the user's airframe is tuned never to
  // fly is not asked for in offboard either.
  climb_rate_mps = std::clamp(climb_rate_mps, -z_vel_max_dn_mps_, z_vel_max_up_mps_);
  double vz = 0.0;
  bool fresh = false;
  const int64_t max_age = seconds_to_ns(config_.climb_max_age_s);
  if (telemetry_.position_t_ns > 0 && now_ns - telemetry_.position_t_ns <= max_age) {
    vz = telemetry_.velocity_enu_mps[2];
    fresh = true;
  } else if (telemetry_.climb_t_ns > 0 && now_ns - telemetry_.climb_t_ns <= max_age) {
    vz = telemetry_.climb_rate_mps;
    fresh = true;
  }
  const double error = fresh ? climb_rate_mps - vz : 0.0;
  if (fresh) {
    climb_integral_ = std::clamp(climb_integral_ + error * dt_s, -2.0, 2.0);
  }
  climb_loop_fresh_ = fresh;
  const double tilt = std::cos(telemetry_.roll_rad) * std::cos(telemetry_.pitch_rad);
  const double raw =
      (hover_thrust_ + config_.climb_kp * error + config_.climb_ki * climb_integral_) /
      std::max(tilt, 0.5);
  return static_cast<float>(std::clamp(raw, config_.thrust_min, config_.thrust_max));
}

std::size_t AutopilotLink::encode_setpoint(int64_t now_ns, uint8_t* out) {
  const AttitudeSetpoint& sp = *setpoint_;
  // Hold the current heading and command its rate: the quaternion carries the measured yaw.
  const Euler enu{sp.roll_rad, sp.pitch_rad, telemetry_.yaw_rad};
  const Euler ned = attitude_enu_flu_to_ned_frd(rotation_from_euler(enu));
  const Eigen::Quaterniond q(rotation_from_euler(ned));
  SetAttitudeTarget m;
  m.time_boot_ms = static_cast<uint32_t>((now_ns - boot_ns_) / kNsPerMs);
  m.q[0] = static_cast<float>(q.w());
  m.q[1] = static_cast<float>(q.x());
  m.q[2] = static_cast<float>(q.y());
  m.q[3] = static_cast<float>(q.z());
  m.body_yaw_rate = static_cast<float>(-sp.yaw_rate_rad_s);  // FLU z up -> FRD z down
  const double dt = last_setpoint_sent_ns_ < 0 ? 1.0 / config_.setpoint_rate_hz
                                               : ns_to_seconds(now_ns - last_setpoint_sent_ns_);
  m.thrust = thrust_for(sp.climb_rate_mps, std::min(dt, 0.1), now_ns);
  last_thrust_ = m.thrust;
  m.target_system = config_.target_system;
  m.target_component = config_.target_component;
  // PX4 takes the yaw rate alone; ArduPilot takes body rates all or none (zero roll and pitch
  // rates with the attitude).
  m.type_mask = config_.profile == AutopilotProfile::kPx4
                    ? static_cast<uint8_t>(kAttBodyRollRateIgnore | kAttBodyPitchRateIgnore)
                    : static_cast<uint8_t>(0);
  last_setpoint_sent_ns_ = now_ns;
  ++telemetry_.setpoints_out;
  return encoder_.encode(m, out);
}

std::size_t AutopilotLink::produce(int64_t now_ns, uint8_t* out) {
  if (boot_ns_ < 0) {
    boot_ns_ = now_ns;
  }
  std::size_t n = 0;
  if (now_ns >= next_heartbeat_ns_) {
    Heartbeat hb;
    hb.type = kMavTypeOnboardController;
    hb.autopilot = kMavAutopilotInvalid;
    hb.system_status = kMavStateActive;
    n += encoder_.encode(hb, out + n);
    next_heartbeat_ns_ = now_ns + static_cast<int64_t>(1e9 / config_.heartbeat_rate_hz);
  }
  const bool fresh =
      setpoint_ && now_ns - setpoint_->t_ns <= seconds_to_ns(config_.setpoint_max_age_s);
  if (!fresh) {
    stream_start_ns_ = -1;  // the stream has stopped: the autopilot's failsafe will act
    climb_integral_ = 0.0;
    setpoint_new_ = false;  // one that came stale is never sent
    last_setpoint_sent_ns_ = -1;
  } else if (setpoint_new_ || now_ns >= next_setpoint_ns_) {
    setpoint_new_ = false;
    if (stream_start_ns_ < 0) {
      stream_start_ns_ = now_ns;
    }
    n += encode_setpoint(now_ns, out + n);
    next_setpoint_ns_ = now_ns + static_cast<int64_t>(1e9 / config_.setpoint_rate_hz);
  }
  n += streams_.produce(now_ns, encoder_, out + n);
  if (streams_.restarts() != parameter_restarts_) {
    parameter_restarts_ = streams_.restarts();  // link-up or a reboot: read them again
    parameters_.restart(now_ns);
    apply_parameters();
  }
  n += parameters_.produce(now_ns, encoder_, out + n);
  if (mission_out_len_ > 0) {
    std::memcpy(out + n, mission_out_.data(), mission_out_len_);
    n += mission_out_len_;
    mission_out_len_ = 0;
  }
  if (mission_.active()) {
    mission::Outbox box{encoder_, out + n, mavlink::kMaxFrameLength};
    mission_.poll(now_ns, box);
    n += box.used;
  }
  if (pending_ && now_ns - pending_->last_sent_ns >= 0) {
    n += produce_mode_command(now_ns, out + n);
  }
  return n;
}

bool AutopilotLink::fresh_heartbeat_held(int64_t now_ns, uint8_t* out, std::size_t& n) {
  Pending& p = *pending_;
  if (p.heartbeat_asked_ns >= 0 && telemetry_.last_heartbeat_ns > p.heartbeat_asked_ns) {
    return now_ns - telemetry_.last_heartbeat_ns >= seconds_to_ns(config_.heartbeat_hold_s);
  }
  if (p.heartbeat_asked_ns < 0 ||
      now_ns - p.heartbeat_asked_ns >= seconds_to_ns(config_.command_retry_s)) {
    CommandLong ask;
    ask.command = kCmdRequestMessage;
    ask.target_system = config_.target_system;
    ask.target_component = config_.target_component;
    ask.param1 = static_cast<float>(Heartbeat::kId);
    n += encoder_.encode(ask, out + n);
    p.heartbeat_asked_ns = now_ns;
  }
  return false;
}

std::size_t AutopilotLink::produce_mode_command(int64_t now_ns, uint8_t* out) {
  std::size_t n = 0;
  const bool needs_stream = pending_->request.mode == FlightMode::kOffboard;
  const bool stream_ready =
      stream_start_ns_ >= 0 && now_ns - stream_start_ns_ >= seconds_to_ns(config_.stream_lead_s());
  if (needs_stream && (!stream_ready || !fresh_heartbeat_held(now_ns, out, n))) {
    return n;
  }
  if (pending_->attempts >= config_.command_attempts) {
    result_ = ModeResult{pending_->request.id, pending_->request.mode, false, 255};
    pending_.reset();
    return n;
  }
  CommandLong cmd;
  cmd.command = mode_command(config_.profile, pending_->request.mode);
  cmd.target_system = config_.target_system;
  cmd.target_component = config_.target_component;
  cmd.confirmation = pending_->confirmation++;
  if (cmd.command == kCmdDoSetMode) {
    cmd.param1 = kModeFlagCustomModeEnabled;
    set_mode_params(config_.profile, pending_->request.mode, cmd.param2, cmd.param3);
  }  // MISSION_START: param1 and param2 0, the whole mission
  n += encoder_.encode(cmd, out + n);
  ++pending_->attempts;
  pending_->last_sent_ns = now_ns + seconds_to_ns(config_.command_retry_s);
  return n;
}

int64_t AutopilotLink::next_due_ns() const {
  int64_t due = next_heartbeat_ns_;
  // A setpoint is due only while it will still be fresh: a stale one is never sent, and a past
  // due time would have the I/O thread spin in poll(0).
  const int64_t stale_at =
      setpoint_ ? setpoint_->t_ns + seconds_to_ns(config_.setpoint_max_age_s) : 0;
  if (setpoint_ && setpoint_new_) {
    due = 0;
  } else if (setpoint_ && next_setpoint_ns_ <= stale_at) {
    due = std::min(due, next_setpoint_ns_);
  }
  if (pending_) {
    // An offboard switch waits for the setpoint stream to have run its lead: due when the lead
    // ends, or (no stream yet) when a setpoint arrives, which wakes the I/O thread by itself.
    // Never the past retry time while it waits: that had the I/O thread spin in poll(0).
    // Then it waits for a fresh HEARTBEAT: due when the one heard has been held, or when the
    // request for one is to be repeated.
    const bool needs_stream = pending_->request.mode == FlightMode::kOffboard;
    const Pending& p = *pending_;
    if (!needs_stream) {
      due = std::min(due, p.last_sent_ns);
    } else if (p.heartbeat_asked_ns >= 0 && telemetry_.last_heartbeat_ns > p.heartbeat_asked_ns) {
      due = std::min(due, std::max(p.last_sent_ns, telemetry_.last_heartbeat_ns +
                                                       seconds_to_ns(config_.heartbeat_hold_s)));
    } else if (p.heartbeat_asked_ns >= 0) {
      due = std::min(due, p.heartbeat_asked_ns + seconds_to_ns(config_.command_retry_s));
    } else if (stream_start_ns_ >= 0) {
      due = std::min(
          due, std::max(p.last_sent_ns, stream_start_ns_ + seconds_to_ns(config_.stream_lead_s())));
    }
  }
  due = std::min(due, parameters_.next_due_ns());
  if (streams_.restarts() != parameter_restarts_) {
    due = 0;
  }
  if (mission_out_len_ > 0) {
    due = 0;
  } else if (mission_.active()) {
    due = std::min(due, mission_.next_due_ns());
  }
  return due;
}

AutopilotTelemetry AutopilotLink::telemetry(int64_t now_ns) const {
  AutopilotTelemetry t = telemetry_;
  t.t_ns = now_ns;
  t.link_ok =
      heard_heartbeat_ && now_ns - t.last_heartbeat_ns <= seconds_to_ns(config_.link_timeout_s);
  t.telemetry_missing = t.link_ok ? streams_.missing_mask() : 0;
  t.parameters = parameters_.table();
  return t;
}

void AutopilotLink::apply_parameters() {
  // cm/s in ArduPilot; a value of 0 would make the mapping divide by zero and is not one the
  // firmware accepts (its range is 10-1000), so it is not used.
  const auto positive = [this](const char* name, double scale, double fallback) {
    const auto v = parameters_.value(name);
    return v && *v > 0.0f ? static_cast<double>(*v) * scale : fallback;
  };
  climb_up_mps_ = positive("WPNAV_SPEED_UP", 0.01, config_.climb_rate_max_up_mps);
  climb_down_mps_ = positive("WPNAV_SPEED_DN", 0.01, config_.climb_rate_max_down_mps);
  const auto hover = parameters_.value("MPC_THR_HOVER");
  hover_thrust_ = hover && *hover > 0.0f && *hover < 1.0f ? *hover : config_.hover_thrust;
  // m/s; unread, the loop is not limited beyond homeward's own follower.
  const double unlimited = std::numeric_limits<double>::infinity();
  z_vel_max_up_mps_ = positive("MPC_Z_VEL_MAX_UP", 1.0, unlimited);
  z_vel_max_dn_mps_ = positive("MPC_Z_VEL_MAX_DN", 1.0, unlimited);
}

bool AutopilotLink::take_mode_result(ModeResult& out) {
  if (!result_) {
    return false;
  }
  out = *result_;
  result_.reset();
  return true;
}

}  // namespace homeward::drivers
