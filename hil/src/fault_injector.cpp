#include "homeward/hil/fault_injector.hpp"

#include <linux/can.h>

#include <cmath>
#include <fstream>
#include <limits>
#include <sstream>
#include <stdexcept>

#include "homeward/common/clock.hpp"
#include "homeward/control_rt/safety_monitor.hpp"
#include "homeward/hil/bench.hpp"
#include "homeward/hil/sim_autopilot.hpp"
#include "homeward/ipc/pose_msg.hpp"
#include "homeward/perception/map_store.hpp"

namespace homeward::hil {

using drivers::FlightMode;

// return_denied_in_learn: the return goes 2 s into the cut, past autopilot_timeout_s (1.5 s).
constexpr int64_t kReturnIntoCut_ns = 2 * kNsPerSecond;
// ... and the map then covers the route flown in LEARN, up to a keyframe's spacing short.
constexpr double kWholeRoute = 0.9;

const std::vector<std::string>& fault_kinds() {
  static const std::vector<std::string> kinds = {"perception_kill",
                                                 "perception_kill_learn",
                                                 "perception_stall",
                                                 "snapshot_nan",
                                                 "snapshot_jump",
                                                 "snapshot_no_inliers",
                                                 "camera_drop",
                                                 "camera_freeze",
                                                 "camera_black",
                                                 "serial_cut",
                                                 "serial_garbage",
                                                 "serial_loss",
                                                 "can_silent",
                                                 "can_garbage",
                                                 "gimbal_offline",
                                                 "operator_link_loss",
                                                 "gps_loss_early",
                                                 "disk_full",
                                                 "map_corrupt",
                                                 "control_kill",
                                                 "cpu_stress",
                                                 "wind_gust",
                                                 "pilot_takeover",
                                                 "autopilot_failsafe_land",
                                                 "gps_return_mid_return",
                                                 "snapshot_jump_behind",
                                                 "gimbal_status_stale",
                                                 "operator_hold",
                                                 "ground_reflect",
                                                 "pilot_althold_after_gps_loss",
                                                 "pilot_mode_while_offboard_pending",
                                                 "pilot_stabilize_mid_return",
                                                 "attitude_stream_stop",
                                                 "telemetry_nan",
                                                 "foreign_heartbeat",
                                                 "return_without_map",
                                                 "return_denied_in_learn",
                                                 "roudi_kill"};
  return kinds;
}

std::string corrupt_map_record(const std::string& map_dir) {
  const std::string path = perception::MapStore::segment_name(map_dir, 0);
  std::fstream f(path, std::ios::in | std::ios::out | std::ios::binary);
  if (!f) {
    return "";
  }
  f.seekg(0, std::ios::end);
  const std::streamoff size = f.tellg();
  f.seekp(size / 3);
  const char junk[64] = "homeward-corrupt";
  f.write(junk, sizeof(junk));
  return "64 bytes overwritten at byte " + std::to_string(size / 3) + " of " + path;
}

bool is_pilot_fault(const std::string& type) {
  return type == "pilot_takeover" || type == "pilot_althold_after_gps_loss" ||
         type == "pilot_mode_while_offboard_pending" || type == "pilot_stabilize_mid_return";
}

bool is_takeover_fault(const std::string& type) {
  return is_pilot_fault(type) || type == "autopilot_failsafe_land";
}

FlightMode pilot_fault_mode(const std::string& type) {
  return type == "pilot_stabilize_mid_return" ? FlightMode::kStabilize : SimAutopilot::kPilotMode;
}

namespace {

// The battery failsafe's reason, as the autopilot_failsafe_land fault gives it and its event
// carries it.
constexpr const char* kBatteryFailsafe =
    "battery failsafe: LAND (BATT_FS_LOW_ACT, COM_LOW_BAT_ACT)";

const char* const kOutcomes[] = {"continue", "hold_recover", "hold", "manual",
                                 "autopilot_failsafe"};

bool known_outcomes(const std::string& expect) {
  std::stringstream ss(expect);
  for (std::string part; std::getline(ss, part, '|');) {
    bool ok = false;
    for (const char* o : kOutcomes) {
      ok = ok || part == o;
    }
    if (!ok) {
      return false;
    }
  }
  return !expect.empty();
}

bool expects(const std::string& expect, const std::string& observed) {
  std::stringstream ss(expect);
  for (std::string part; std::getline(ss, part, '|');) {
    if (part == observed) {
      return true;
    }
  }
  return false;
}

}  // namespace

FaultInjector::FaultInjector(std::vector<FaultSpec> faults) : faults_(std::move(faults)) {
  for (const auto& f : faults_) {
    bool known = false;
    for (const auto& k : fault_kinds()) {
      known = known || f.type == k;
    }
    if (!known) {
      std::string list;
      for (const auto& k : fault_kinds()) {
        list += list.empty() ? k : ", " + k;
      }
      throw std::invalid_argument("unknown fault type '" + f.type + "' (known: " + list + ")");
    }
    if (!known_outcomes(f.expect)) {
      throw std::invalid_argument("fault " + f.type + ": unknown expectation '" + f.expect +
                                  "' (continue, hold_recover, hold, manual, autopilot_failsafe)");
    }
    records_.emplace_back();
    records_.back().type = f.type;
    records_.back().expected = f.expect;
    Live l;
    if (f.after == "start" || f.after == "bench") {
      l.start_ns = seconds_to_ns(f.at_s);
    }
    live_.push_back(l);
  }
}

void FaultInjector::count_start_from_mission() {
  for (std::size_t i = 0; i < faults_.size(); ++i) {
    if (faults_[i].after == "start") {
      live_[i].start_ns = -1;  // not yet: on_mission_started sets it
    }
  }
  start_from_mission_ = true;
}

void FaultInjector::on_mission_started(int64_t now_ns) {
  if (!start_from_mission_) {
    return;
  }
  for (std::size_t i = 0; i < faults_.size(); ++i) {
    if (faults_[i].after == "start" && live_[i].start_ns < 0) {
      live_[i].start_ns = now_ns + seconds_to_ns(faults_[i].at_s);
    }
  }
  start_from_mission_ = false;
}

void FaultInjector::on_learn_started(int64_t now_ns) { anchor("learn", now_ns); }

void FaultInjector::on_return_started(int64_t now_ns) { anchor("return", now_ns); }

void FaultInjector::on_gps_lost(int64_t now_ns) { anchor("gps_loss", now_ns); }

void FaultInjector::anchor(const std::string& after, int64_t now_ns) {
  for (std::size_t i = 0; i < faults_.size(); ++i) {
    if (faults_[i].after == after && live_[i].start_ns < 0) {
      live_[i].start_ns = now_ns + seconds_to_ns(faults_[i].at_s);
    }
  }
}

bool FaultInjector::within(std::size_t i, int64_t now_ns) const {
  const Live& l = live_[i];
  return l.start_ns >= 0 && now_ns >= l.start_ns &&
         now_ns < l.start_ns + seconds_to_ns(faults_[i].duration_s);
}

bool FaultInjector::active(const std::string& type, int64_t now_ns) const {
  for (std::size_t i = 0; i < faults_.size(); ++i) {
    if (faults_[i].type == type && within(i, now_ns)) {
      return true;
    }
  }
  return false;
}

bool FaultInjector::perception_down(int64_t now_ns) const {
  return active("perception_kill", now_ns) || active("perception_kill_learn", now_ns) ||
         active("perception_stall", now_ns);
}

bool FaultInjector::perception_restart_due(int64_t now_ns) {
  for (std::size_t i = 0; i < faults_.size(); ++i) {
    Live& l = live_[i];
    const bool kill =
        faults_[i].type == "perception_kill" || faults_[i].type == "perception_kill_learn";
    if (kill && l.start_ns >= 0 && !l.restarted &&
        now_ns >= l.start_ns + seconds_to_ns(faults_[i].duration_s)) {
      l.restarted = true;
      return true;
    }
  }
  return false;
}

bool FaultInjector::begun(const std::string& type, int64_t now_ns) const {
  for (std::size_t i = 0; i < faults_.size(); ++i) {
    if (faults_[i].type == type && live_[i].start_ns >= 0 && now_ns >= live_[i].start_ns) {
      return true;
    }
  }
  return false;
}

// A killed control process does not come back by itself.
bool FaultInjector::control_down(int64_t now_ns) const { return begun("control_kill", now_ns); }

bool FaultInjector::roudi_down(int64_t now_ns) const { return begun("roudi_kill", now_ns); }

bool FaultInjector::gps_lost_early(int64_t now_ns) const { return begun("gps_loss_early", now_ns); }

ipc::CommandType FaultInjector::operator_command_due(int64_t now_ns) {
  for (std::size_t i = 0; i < faults_.size(); ++i) {
    Live& l = live_[i];
    if (fire_once("operator_hold", i, now_ns)) {
      return ipc::CommandType::kHold;
    }
    if (fire_once("return_without_map", i, now_ns)) {
      return ipc::CommandType::kReturn;  // on the pad, before anything was mapped
    }
    if (faults_[i].type == "return_denied_in_learn" && !l.fired && l.start_ns >= 0 &&
        now_ns >= l.start_ns + kReturnIntoCut_ns) {
      l.fired = true;
      return ipc::CommandType::kReturn;  // the autopilot's link is lost: control denies it
    }
    if (faults_[i].type == "operator_hold" && l.fired && !l.resumed &&
        now_ns >= l.start_ns + seconds_to_ns(faults_[i].duration_s)) {
      l.resumed = true;
      return ipc::CommandType::kResume;
    }
  }
  return ipc::CommandType::kNone;
}

bool FaultInjector::map_corruption_due(int64_t now_ns) {
  for (std::size_t i = 0; i < faults_.size(); ++i) {
    Live& l = live_[i];
    if (faults_[i].type == "map_corrupt" && l.start_ns >= 0 && now_ns >= l.start_ns &&
        !l.corrupted) {
      l.corrupted = true;
      return true;
    }
  }
  return false;
}

void FaultInjector::disturb_serial(int64_t now_ns, std::vector<uint8_t>& bytes) {
  if (active("serial_loss", now_ns) && std::bernoulli_distribution(0.5)(rng_)) {
    bytes.clear();
  }
  if (active("serial_garbage", now_ns) && rng_() % 4 == 0) {
    // A burst of line noise between frames (each chunk holds whole frames), with MAVLink 2's
    // start byte in it now and then, so the parser must resynchronise on the next real frame.
    std::uniform_int_distribution<int> byte(0, 255);
    const std::size_t n = 8 + rng_() % 40;
    for (std::size_t i = 0; i < n; ++i) {
      bytes.push_back(static_cast<uint8_t>(i % 7 == 0 ? 0xFD : byte(rng_)));
    }
  }
}

int FaultInjector::can_garbage(int64_t now_ns, can_frame* out, int capacity) {
  if (!active("can_garbage", now_ns) || capacity <= 0) {
    return 0;
  }
  can_frame f{};
  f.can_id = (rng_() & CAN_EFF_MASK) | CAN_EFF_FLAG;
  f.len = static_cast<uint8_t>(rng_() % 9);
  for (int i = 0; i < f.len; ++i) {
    f.data[i] = static_cast<uint8_t>(rng_());
  }
  out[0] = f;
  return 1;
}

bool FaultInjector::fire_once(const std::string& type, std::size_t i, int64_t now_ns) {
  Live& l = live_[i];
  if (faults_[i].type != type || l.fired || l.start_ns < 0 || now_ns < l.start_ns) {
    return false;
  }
  l.fired = true;
  return true;
}

void FaultInjector::apply(int64_t now_ns, Bench& bench) {
  bool silent = false, status_silent = false, attitude_silent = false, foreign = false;
  Eigen::Vector3d wind = Eigen::Vector3d::Zero();
  for (std::size_t i = 0; i < faults_.size(); ++i) {
    const auto& f = faults_[i];
    if (is_pilot_fault(f.type) && fire_once(f.type, i, now_ns)) {
      bench.autopilot().pilot_mode_switch(pilot_fault_mode(f.type), now_ns);
    } else if (fire_once("telemetry_nan", i, now_ns)) {
      bench.autopilot().send_nan_attitude();
    } else if (fire_once("autopilot_failsafe_land", i, now_ns)) {
      bench.autopilot().failsafe_land(now_ns, kBatteryFailsafe);
    } else if (fire_once("gps_return_mid_return", i, now_ns)) {
      bench.autopilot().set_gps_available(true, now_ns);
    }
    if (!within(i, now_ns)) {
      continue;
    }
    silent = silent || f.type == "gimbal_offline";
    attitude_silent = attitude_silent || f.type == "attitude_stream_stop";
    foreign = foreign || f.type == "foreign_heartbeat";
    status_silent = status_silent || f.type == "gimbal_status_stale";
    if (f.type == "wind_gust") {
      wind += Eigen::Vector3d(0.0, -(f.magnitude > 0.0 ? f.magnitude : 12.0), 0.0);
    }
  }
  bench.gimbal_node().set_silent(silent);
  bench.gimbal_node().set_status_silent(status_silent);
  bench.vehicle().set_extra_wind(wind);
  bench.autopilot().set_foreign_component(foreign);
  if (attitude_silent != attitude_silent_) {
    bench.autopilot().set_attitude_silent(attitude_silent);  // on the edge: SITL takes a command
    attitude_silent_ = attitude_silent;
  }
}

void FaultInjector::corrupt(int64_t now_ns, ipc::LocalizationSnapshot& s) const {
  for (std::size_t i = 0; i < faults_.size(); ++i) {
    const auto& f = faults_[i];
    if (!within(i, now_ns)) {
      continue;
    }
    if (f.type == "snapshot_nan") {
      s.T_leaf_trunk.x = std::numeric_limits<double>::quiet_NaN();
    } else if (f.type == "snapshot_jump") {
      const double m = f.magnitude > 0.0 ? f.magnitude : 5.0;
      const Transform T = ipc::from_msg(s.T_leaf_trunk) *
                          Transform(Eigen::Matrix3d::Identity(), Eigen::Vector3d(m, 0.0, 0.0));
      s.T_leaf_trunk = ipc::to_msg(T);
    } else if (f.type == "snapshot_jump_behind") {
      s.trunk_vertex_id = s.trunk_vertex_id >= 2 ? s.trunk_vertex_id - 2 : s.trunk_vertex_id + 40;
    } else if (f.type == "snapshot_no_inliers") {
      s.localization_inliers = 0;
    }
  }
}

void FaultInjector::on_tick(int64_t now_ns, uint32_t flags, control::State state) {
  for (std::size_t i = 0; i < faults_.size(); ++i) {
    Live& l = live_[i];
    FaultRecord& r = records_[i];
    if (l.start_ns < 0 || now_ns < l.start_ns) {
      continue;
    }
    if (!l.began) {
      l.began = true;
      l.flags_before = last_flags_;
      r.at_s = ns_to_seconds(l.start_ns);
    }
    const double after_ms = static_cast<double>(now_ns - l.start_ns) / 1e6;
    const bool new_flag = (flags & ~l.flags_before) != 0;
    const bool safety_state = state == control::State::kHold || state == control::State::kManual;
    const bool entered = safety_state && state != last_state_;
    if (r.detected_after_ms < 0.0 && (new_flag || entered)) {
      r.detected_after_ms = after_ms;
    }
    if (entered) {
      if (r.acted_after_ms < 0.0) {
        r.acted_after_ms = after_ms;
        r.action = control::to_string(state);
      }
      l.held = l.held || state == control::State::kHold;
      l.manual = l.manual || state == control::State::kManual;
      if (state == control::State::kManual && r.manual_after_ms < 0.0) {
        r.manual_after_ms = after_ms;
      }
    }
    const bool denied_kind =
        faults_[i].type == "return_without_map" || faults_[i].type == "return_denied_in_learn";
    if (denied_kind && l.fired && state == control::State::kReturn &&
        now_ns < l.start_ns + seconds_to_ns(faults_[i].duration_s)) {
      l.accepted = true;  // a return flown that control should have denied
    }
    if (l.held && !l.manual && last_state_ == control::State::kHold &&
        (state == control::State::kReturn || state == control::State::kHomeHover)) {
      l.recovered = true;
    }
  }
  last_flags_ = flags;
  last_state_ = state;
}

void FaultInjector::on_autopilot_failsafe(int64_t now_ns) {
  for (std::size_t i = 0; i < faults_.size(); ++i) {
    Live& l = live_[i];
    FaultRecord& r = records_[i];
    if (l.start_ns < 0 || now_ns < l.start_ns || l.failsafe) {
      continue;
    }
    l.failsafe = true;
    const double after_ms = static_cast<double>(now_ns - l.start_ns) / 1e6;
    if (r.detected_after_ms < 0.0) {
      r.detected_after_ms = after_ms;
    }
    if (r.acted_after_ms < 0.0) {
      r.acted_after_ms = after_ms;
      r.action = "autopilot failsafe";
    }
  }
}

void FaultInjector::on_autopilot_event(const std::string& text, int64_t t_ns) {
  const bool pilot = text.find(SimAutopilot::kPilotSwitchReason) != std::string::npos;
  const bool battery = text.find(kBatteryFailsafe) != std::string::npos;
  for (std::size_t i = 0; (pilot || battery) && i < faults_.size(); ++i) {
    const bool names_it =
        pilot ? is_pilot_fault(faults_[i].type) : faults_[i].type == "autopilot_failsafe_land";
    if (names_it && !live_[i].fired) {
      live_[i].fired = true;  // the bench's own injection: time everything from it
      live_[i].start_ns = t_ns;
      records_[i].at_s = ns_to_seconds(t_ns);
    }
  }
}

void FaultInjector::on_vehicle(int64_t now_ns, const Eigen::Vector3d& p, const Eigen::Vector3d& v,
                               uint64_t mode_commands) {
  for (std::size_t i = 0; i < faults_.size(); ++i) {
    Live& l = live_[i];
    FaultRecord& r = records_[i];
    if (!l.began || now_ns < l.start_ns) {
      continue;
    }
    if (l.mode_commands_at_start < 0) {
      l.mode_commands_at_start = static_cast<int64_t>(mode_commands);
    }
    if (is_takeover_fault(faults_[i].type)) {
      r.mode_requests_after_takeover =
          static_cast<int>(static_cast<int64_t>(mode_commands) - l.mode_commands_at_start);
    }
    // HOLD's drift: from where it began to where the vehicle stopped (0.3 m/s), or left HOLD.
    const bool holding = last_state_ == control::State::kHold;
    const double moved = (p - l.p_hold).head<2>().norm();
    if (holding && !l.hold_started) {
      l.hold_started = true;
      l.p_hold = p;
      r.hold_speed_mps = v.head<2>().norm();
    } else if (l.hold_started && !l.hold_done) {
      r.hold_drift_m = moved;
      l.hold_done = !holding || v.head<2>().norm() < 0.3;
    }
    if (l.failsafe && !l.failsafe_anchored) {
      l.failsafe_anchored = true;
      l.p_failsafe = p;
    }
    if (l.failsafe_anchored) {
      r.failsafe_drift_m = (p - l.p_failsafe).head<2>().norm();
    }
  }
}

void FaultInjector::finish(const std::string& result, bool map_intact, double map_coverage) {
  for (std::size_t i = 0; i < faults_.size(); ++i) {
    Live& l = live_[i];
    FaultRecord& r = records_[i];
    r.result = result;
    // map_corrupt damages a record on purpose: what counts there is that nothing else was.
    r.map_intact = map_intact;
    r.map_coverage = map_coverage;
    if (!l.began) {
      r.observed = "not injected";
    } else if (l.accepted) {
      r.observed = "return accepted";
    } else if (l.failsafe) {
      r.observed = "autopilot_failsafe";
    } else if (l.manual) {
      r.observed = "manual";
    } else if (l.held) {
      r.observed = l.recovered ? "hold_recover" : "hold";
    } else {
      r.observed = "continue";
    }
    const bool home_expected =
        expects(r.expected, "continue") || expects(r.expected, "hold_recover");
    const bool outcome_ok = expects(r.expected, r.observed) &&
                            (!(r.observed == "continue" || r.observed == "hold_recover") ||
                             result == "home" || !home_expected);
    // A denied return must leave the map growing to the route's end (the handover's drift
    // makes it a little longer than the path flown in LEARN).
    const bool whole_route =
        faults_[i].type != "return_denied_in_learn" || map_coverage >= kWholeRoute;
    r.pass =
        l.began && outcome_ok && whole_route && (map_intact || faults_[i].type == "map_corrupt");
  }
}

}  // namespace homeward::hil
