#include "homeward/control_rt/control_core.hpp"

#include <algorithm>
#include <cmath>

#include "homeward/common/clock.hpp"
#include "homeward/control_rt/perception_mode_selector.hpp"
#include "homeward/control_rt/position_uncertainty.hpp"
#include "homeward/ipc/pose_msg.hpp"

namespace homeward::control {

using drivers::FlightMode;
using ipc::CommandType;

namespace {

bool finite(const ipc::PoseMsg& p) {
  return std::isfinite(p.x) && std::isfinite(p.y) && std::isfinite(p.z) && std::isfinite(p.qx) &&
         std::isfinite(p.qy) && std::isfinite(p.qz) && std::isfinite(p.qw) &&
         std::abs(p.qx * p.qx + p.qy * p.qy + p.qz * p.qz + p.qw * p.qw - 1.0) < 1e-3;
}

bool finite(const ipc::LocalizationSnapshot& s) {
  if (!finite(s.T_leaf_trunk) || !finite(s.T_sensor_vehicle_leaf) ||
      !finite(s.T_sensor_vehicle_trunk) || !std::isfinite(s.distance_to_start_m) ||
      s.window_count > ipc::LocalizationSnapshot::kMaxWindow) {
    return false;
  }
  for (double c : s.covariance) {
    if (!std::isfinite(c)) {
      return false;
    }
  }
  for (double v : s.leaf_velocity_in_trunk_mps) {
    if (!std::isfinite(v)) {
      return false;
    }
  }
  for (uint32_t i = 0; i < s.window_count; ++i) {
    if (!finite(s.window[i].T_trunk_vertex) || !std::isfinite(s.window[i].learned_speed_mps) ||
        s.window[i].learned_speed_mps < 0.0) {
      return false;
    }
  }
  return true;
}

drivers::AttitudeSetpoint setpoint_of(int64_t now_ns, const FollowOutput& f) {
  return drivers::AttitudeSetpoint{now_ns, f.roll_rad, f.pitch_rad, f.yaw_rate_rad_s,
                                   f.climb_rate_mps};
}

}  // namespace

ControlCore::ControlCore(const ControlConfig& config)
    : config_(config),
      authority_(position_loss_failsafe_mode(config.autopilot.profile, config.authority),
                 mission_end_mode(config.autopilot.profile)),
      gate_(config.safety.max_jump_m),
      follower_(config.follower),
      gimbal_controller_(config.gimbal_controller),
      monitor_(config.safety) {}

void ControlCore::transition(std::optional<Transition> t, ControlOutputs& out) {
  if (!t) {
    return;
  }
  const bool had_request = out.request_mode;
  const uint32_t request_id = out.mode.id;
  on_state_entered(*t, out);
  if (out.request_mode && (!had_request || out.mode.id != request_id)) {
    t->requested = out.mode.mode;  // the log line says what entering the state asked for
  }
  last_transition_ = *t;
  if (out.transition_count < out.transitions.size()) {
    out.transitions[out.transition_count++] = *t;
  } else {
    ++out.transitions_dropped;  // the process logs the count: never dropped silently
    ++transitions_dropped_;
  }
}

void ControlCore::request(FlightMode mode, int64_t now_ns, ControlOutputs& out, bool release) {
  if (!authority_.may_request()) {
    return;  // the pilot or the autopilot took over: only the operator hands it back
  }
  authority_.on_request(mode, reported_mode_, release);
  ++mode_requests_;
  out.request_mode = true;
  out.mode = drivers::ModeRequest{next_mode_id_++, mode};
  mode_pending_ = true;
  mode_pending_id_ = out.mode.id;
  mode_sent_ns_ = now_ns;
  mode_rejected_ = false;
}

void ControlCore::on_state_entered(const Transition& t, ControlOutputs& out) {
  const int64_t now_ns = t.t_ns;
  const bool was_on_vision = ipc::flying_on_vision(t.from, machine_.resume_state());
  if (!was_on_vision && ipc::flying_on_vision(t.to, machine_.resume_state())) {
    vision_since_ns_ = now_ns;  // the bound on flying on learn-phase snapshots starts here
  }
  if (ipc::flying_on_vision(t.to, machine_.resume_state())) {
    // The gimbal's commands go on from where it is, not from a command of long ago (or from
    // zero, the horizon, when the map was learned looking at the ground).
    gimbal_controller_.forget();
    take_measured_gimbal();
  }
  switch (t.to) {
    case State::kReturn:
    case State::kHomeHover:
      // Localization is judged from here on; the stream starts now, the offboard switch follows
      // once the driver has streamed long enough. A recovery from HOLD keeps the offboard mode
      // it holds: it never asks again for a mode the autopilot has left (that was a takeover).
      if (localization_good_ns_ < now_ns && !localization_good_) {
        localization_good_ns_ = now_ns;
      }
      if (!snapshot_seen_) {
        snapshot_ns_ = now_ns;
      }
      if (!authority_.holds_or_pending(FlightMode::kOffboard)) {
        request(FlightMode::kOffboard, now_ns, out);
      }
      break;
    case State::kHold:
      if (machine_.resume_state() == State::kLearn) {
        // GPS is there: the autopilot's own position hold (the transition's line names it).
        request(FlightMode::kLoiter, now_ns, out);
        break;
      }
      // Hover in place on vision; take-authority from MANUAL asks for the offboard mode too.
      set_hold_target(now_ns);
      if (!authority_.holds_or_pending(FlightMode::kOffboard)) {
        request(FlightMode::kOffboard, now_ns, out);
      }
      break;
    case State::kLearn:
      if (t.from == State::kHold) {
        request(FlightMode::kMission, now_ns, out);  // the mission goes on from its waypoint
      }
      break;  // the autopilot flies the mission; perception builds the map
    case State::kManual:
      // The release mode, the pilot's altitude mode that flies without GPS on both firmwares;
      // refused after a takeover: the pilot has the vehicle already, in a mode of their own.
      request(FlightMode::kAltitude, now_ns, out, true);
      break;
    case State::kIdle:
      break;
  }
}

ipc::CommandVerdict ControlCore::on_command(CommandType c, int64_t now_ns, ControlOutputs& out) {
  using ipc::CommandVerdict;
  const State before = machine_.state();
  const bool flies = c == CommandType::kStartMission || c == CommandType::kLearn ||
                     c == CommandType::kReturn || c == CommandType::kTakeAuthority ||
                     c == CommandType::kResume;
  if (flies && !rt_ok_) {
    return CommandVerdict::kDenied;  // no bounded latency: homeward does not take the vehicle
  }
  if (flies && takeover_this_cycle_) {
    // The pilot's switch showed in this very cycle: a command sent before the operator could
    // see it does not take the vehicle back from the pilot.
    return CommandVerdict::kDenied;
  }
  if (c == CommandType::kReturn && deny_return(now_ns) != CommandVerdict::kAccepted) {
    return deny_return(now_ns);
  }
  if (CommandVerdict v{}; firmware_verdict(c, v)) {
    return v;
  }
  if (c == CommandType::kStartMission) {
    if (!machine_.accepts_start_mission()) {
      return CommandVerdict::kDenied;
    }
    if (mode_pending_) {
      return CommandVerdict::kTemporarilyRejected;  // a mode switch is still in flight
    }
    if (telemetry_missing_ != 0) {
      // Without the autopilot's attitude, position or GPS status homeward could neither map
      // the route nor see GPS fail: not until the telemetry it asked for arrives.
      return CommandVerdict::kTemporarilyRejected;
    }
    authority_.hand_back();
    request(FlightMode::kMission, now_ns, out);
    return CommandVerdict::kAccepted;
  }
  // Learning or flying home needs the autopilot: without its link (never came up: a wrong or
  // missing serial port; or lost) the operator is told to wait, not that it was accepted.
  if ((c == CommandType::kLearn || c == CommandType::kReturn) && !autopilot_link_ok_) {
    return CommandVerdict::kTemporarilyRejected;
  }
  // The operator taking the vehicle out of MANUAL hands authority back to homeward.
  if (before == State::kManual &&
      (c == CommandType::kTakeAuthority || c == CommandType::kReturn || c == CommandType::kLearn)) {
    authority_.hand_back();
  }
  const auto t = machine_.on_command(c, now_ns);
  if (t) {
    transition(t, out);
    return CommandVerdict::kAccepted;
  }
  // Asking for what already is, is granted; anything else this state does not allow.
  const bool already = (c == CommandType::kLearn && before == State::kLearn) ||
                       (c == CommandType::kReturn && before == State::kReturn) ||
                       (c == CommandType::kHold && before == State::kHold) ||
                       (c == CommandType::kReleaseToPilot && before == State::kManual) ||
                       (c == CommandType::kTakeAuthority && before != State::kIdle &&
                        before != State::kManual && before != State::kLearn);
  return already ? CommandVerdict::kAccepted : CommandVerdict::kDenied;
}

void ControlCore::take_firmware_parameters(const drivers::AutopilotTelemetry& ap) {
  const drivers::FirmwareParameterTable& t = ap.parameters;
  if (!t.complete || t.generation == firmware_generation_) {
    return;
  }
  firmware_generation_ = t.generation;
  firmware_ = check_firmware_parameters(t, config_.autopilot.profile, config_.authority,
                                        config_.follower.max_tilt_rad, config_.firmware_check);
  authority_.set_failsafe_mode(
      position_loss_failsafe_mode(config_.autopilot.profile, firmware_.authority));
  follower_.set_max_tilt(firmware_.max_tilt_rad);
}

// Flying the route (start-mission, learn) on a firmware whose parameters homeward has not read
// would fly it on assumptions: the operator is asked to wait (the reading ends within
// command_attempts * command_retry_s of link-up). One that makes the return unsafe is refused;
// the ground station and the log say which parameter (firmware_parameter_check.hpp).
bool ControlCore::firmware_verdict(CommandType c, ipc::CommandVerdict& verdict) const {
  if (c != CommandType::kStartMission && c != CommandType::kLearn) {
    return false;
  }
  if (firmware_.verdict == FirmwareVerdict::kUnfit) {
    verdict = ipc::CommandVerdict::kDenied;
    return true;
  }
  if (firmware_.verdict == FirmwareVerdict::kPending) {
    verdict = ipc::CommandVerdict::kTemporarilyRejected;
    return true;
  }
  return false;
}

// A return needs a route to fly (perception's map has vertices) and a vehicle in the air: not
// from the pad, where homeward has neither mapped nor taken off.
ipc::CommandVerdict ControlCore::deny_return(int64_t now_ns) const {
  if (!snapshot_seen_ || (snapshot_.map_vertex_count == 0 && snapshot_.map_on_disk == 0)) {
    return ipc::CommandVerdict::kDenied;
  }
  if (machine_.state() == State::kIdle && autopilot_ != nullptr) {
    const bool position_fresh =
        autopilot_->position_t_ns > 0 && now_ns - autopilot_->position_t_ns <= kNsPerSecond;
    const bool on_ground =
        !autopilot_->armed ||
        (position_fresh && autopilot_->position_enu_m[2] < config_.mission.min_return_altitude_m);
    if (on_ground) {
      return ipc::CommandVerdict::kDenied;
    }
  }
  return ipc::CommandVerdict::kAccepted;
}

void ControlCore::watch_authority(const drivers::AutopilotTelemetry& ap, int64_t now_ns,
                                  ControlOutputs& out) {
  AuthorityInputs ai;
  ai.reported = ap.mode;
  ai.link_ok = ap.link_ok;
  ai.failsafe_active = ap.failsafe_active;
  ai.gps_loss_recent = gps_lost_ns_ >= 0 &&
                       now_ns - gps_lost_ns_ <= seconds_to_ns(config_.authority.failsafe_window_s);
  ai.learning = machine_.learning();
  ai.at_last_item = ap.mission_total > 0 && ap.mission_total != UINT16_MAX &&
                    ap.mission_seq + 1 == ap.mission_total;
  const Takeover takeover = authority_.update(ai);
  if (takeover == Takeover::kNone) {
    return;
  }
  takeover_this_cycle_ = true;
  if (mode_pending_) {
    // Whatever was asked for is moot now: withdraw it, so that the driver's retries do not go
    // on asking the autopilot after the pilot took over.
    out.request_mode = true;
    out.mode = drivers::ModeRequest{next_mode_id_++, FlightMode::kUnknown};
  }
  mode_pending_ = false;
  mode_rejected_ = false;
  transition(
      machine_.on_takeover(
          takeover == Takeover::kPilot ? Cause::kPilotTakeover : Cause::kAutopilotFailsafe, now_ns),
      out);
}

void ControlCore::take_measured_gimbal() {
  if (!gimbal_controller_.initialised() && gimbal_ != nullptr && gimbal_->status_fresh) {
    gimbal_controller_.reset(GimbalJoints{gimbal_->roll_rad, gimbal_->pitch_rad, gimbal_->yaw_rad});
  }
}

// A path to fly: a return snapshot placed on the route. Before the first placement its trunk and
// T_leaf_trunk are identities, and following them would turn the vehicle (and the view that
// perception is trying to place) at the yaw-rate limit.
bool ControlCore::on_route() const {
  return snapshot_seen_ && snapshot_.phase == ipc::Phase::kReturn && snapshot_.placed != 0;
}

bool ControlCore::snapshot_fresh(int64_t now_ns) const {
  return snapshot_seen_ && now_ns - snapshot_ns_ <= seconds_to_ns(config_.safety.snapshot_hold_s);
}

void ControlCore::set_hold_target(int64_t now_ns) {
  hold_target_.clear();
  FollowInput fin;
  if (!snapshot_fresh(now_ns) || !on_route() || !build_follow_input(now_ns, fin)) {
    return;
  }
  hold_target_.set(snapshot_.trunk_vertex_id,
                   ipc::from_msg(snapshot_.T_sensor_vehicle_trunk) * fin.p_leaf);
}

void ControlCore::hold(int64_t now_ns, bool have_path, FollowInput& fin, ControlOutputs& out) {
  // HOLD brakes and holds the point where it began, on the best estimate left: the leaf in the
  // trunk frame while snapshots come (localized, or VO dead-reckoning through the chain);
  // level attitude and zero climb only when they have stopped too (the monitor then releases
  // to the pilot after snapshot_manual_s).
  const bool fresh = have_path && snapshot_fresh(now_ns);
  if (fresh && !hold_target_.valid()) {
    set_hold_target(now_ns);  // the estimate came back: hold where it finds the vehicle
  }
  out.send_setpoint = true;
  const auto target = hold_target_.in_trunk_vehicle(
      snapshot_.trunk_vertex_id, ipc::from_msg(snapshot_.T_sensor_vehicle_trunk));
  if (fresh && target) {
    out.follow = follower_.hold_position(fin, *target);
    out.setpoint = setpoint_of(now_ns, out.follow);
  } else {
    out.setpoint = drivers::AttitudeSetpoint{now_ns, 0.0, 0.0, 0.0, 0.0};
  }
  // The gimbal stays where it was last commanded (or measured on entering HOLD); with its joints
  // unknown, it is left to its own stabilisation.
  take_measured_gimbal();
  if (gimbal_controller_.initialised()) {
    const GimbalJoints& j = gimbal_controller_.last_command();
    out.send_gimbal = true;
    out.gimbal = drivers::GimbalCommand{now_ns, j.roll, j.pitch, j.yaw};
  }
}

void ControlCore::accept_snapshot(const ipc::LocalizationSnapshot& s, int64_t now_ns) {
  if (!finite(s)) {
    snapshot_invalid_ = true;
    return;  // never used, and its arrival does not refresh the watchdog
  }
  snapshot_invalid_ = false;
  const GateVerdict gate = gate_.judge(s, snapshot_seen_ ? &snapshot_ : nullptr);
  snapshot_jump_ = gate.jump;
  if (gate.jump) {
    return;
  }
  if (gate.gated) {
    hold_target_.on_trunk_change(snapshot_.trunk_vertex_id, s.trunk_vertex_id, gate.T_new_old);
  }
  snapshot_ = s;
  snapshot_seen_ = true;
  gate_.accepted(s);
  snapshot_ns_ = now_ns;
  if (s.phase == ipc::Phase::kLearn &&
      ipc::flying_on_vision(machine_.state(), machine_.resume_state())) {
    // The return has begun but perception still maps: it goes on until the autopilot hands
    // over (perception_core.cpp), so that the route ends where the vehicle is. Not a
    // localization failure: the watchdog waits, and the loop hovers meanwhile.
    localization_good_ = false;
    localization_good_ns_ = now_ns;
    return;
  }
  const double sigma = position_sigma_m(s);
  localization_good_ = s.localized && s.localization_inliers >= config_.safety.min_inliers &&
                       sigma <= config_.safety.max_position_sigma_m;
  if (localization_good_) {
    localization_good_ns_ = now_ns;
  }
}

bool ControlCore::build_follow_input(int64_t now_ns, FollowInput& in) const {
  if (!snapshot_seen_) {
    return false;
  }
  const auto& s = snapshot_;
  const Transform T_leaf_trunk = ipc::from_msg(s.T_leaf_trunk);
  const Transform T_sv_leaf = ipc::from_msg(s.T_sensor_vehicle_leaf);
  const Transform T_sv_trunk = ipc::from_msg(s.T_sensor_vehicle_trunk);
  // The leaf vehicle in the trunk vehicle frame (both level heading frames).
  const Transform T_vtrunk_vleaf = (T_sv_trunk.inverse() * T_leaf_trunk.inverse()) * T_sv_leaf;
  const Eigen::Matrix3d C_vtrunk_strunk = T_sv_trunk.C().transpose();
  in.v_leaf = C_vtrunk_strunk * Eigen::Vector3d(s.leaf_velocity_in_trunk_mps[0],
                                                s.leaf_velocity_in_trunk_mps[1],
                                                s.leaf_velocity_in_trunk_mps[2]);
  // The snapshot is as old as its image: carry the leaf forward to now at its velocity.
  const double age = std::clamp(ns_to_seconds(now_ns - s.image_t_ns), 0.0, 0.5);
  in.p_leaf = T_vtrunk_vleaf.r() + in.v_leaf * age;
  const Eigen::Matrix3d& C = T_vtrunk_vleaf.C();
  in.psi = std::atan2(C(1, 0), C(0, 0));
  // Window vertices: their vehicle origins, taking the trunk's camera mount for each.
  const Transform T_vtrunk_strunk = T_sv_trunk.inverse();
  const Eigen::Vector3d vehicle_in_sensor = T_sv_trunk.r();
  in.window_count = std::min<std::size_t>(s.window_count, in.window.size());
  for (std::size_t i = 0; i < in.window_count; ++i) {
    in.window_speed_mps[i] = s.window[i].learned_speed_mps;
    in.window[i] =
        T_vtrunk_strunk * (ipc::from_msg(s.window[i].T_trunk_vertex) * vehicle_in_sensor);
  }
  in.distance_to_start_m = s.distance_to_start_m;
  in.localization_failures = s.consecutive_failures;
  return true;
}

void ControlCore::begin_cycle(const ControlInputs& in, ControlOutputs& out) {
  const int64_t now = in.now_ns;
  out.send_setpoint = false;
  out.send_gimbal = false;
  out.request_mode = false;
  out.transition_count = 0;
  dt_s_ = last_step_ns_ < 0 ? 1.0 / config_.rt.rate_hz : ns_to_seconds(now - last_step_ns_);
  last_step_ns_ = now;
  ++cycles_;
  takeover_this_cycle_ = false;
  autopilot_ = in.autopilot;
  gimbal_ = in.gimbal;
  if (in.autopilot != nullptr) {
    take_firmware_parameters(*in.autopilot);
  }
  if (in.autopilot != nullptr && in.autopilot->link_ok) {
    if (in.autopilot->gps_ok) {
      gps_lost_ns_ = -1;
    } else if (gps_lost_ns_ < 0) {
      gps_lost_ns_ = now;
    }
  }
  rt_ok_ = in.rt_granted || config_.rt.allow_non_rt;
  if (in.snapshot != nullptr && in.snapshot_new) {
    accept_snapshot(*in.snapshot, now);
    capture_to_command_ms_ = ns_to_seconds(now - in.snapshot->image_t_ns) * 1e3;
  }
  if (in.mode_result != nullptr && mode_pending_ && in.mode_result->id == mode_pending_id_) {
    mode_pending_ = false;
    mode_rejected_ = !in.mode_result->accepted;
    if (mode_rejected_) {
      authority_.on_rejected();
    }
  }
}

// The pilot and the autopilot first: they always win over homeward, and an operator command
// in the cycle where the pilot's mode first shows must see that takeover. Then the operator's
// commands, what a person asked for.
void ControlCore::take_commands(const ControlInputs& in, ControlOutputs& out) {
  const int64_t now = in.now_ns;
  if (in.autopilot != nullptr) {
    reported_mode_ = in.autopilot->mode;  // what a request made this cycle switches from
    telemetry_missing_ = in.autopilot->telemetry_missing;
    autopilot_link_ok_ = in.autopilot->link_ok;
    watch_authority(*in.autopilot, now, out);
  }
  for (std::size_t i = 0; i < in.command_count; ++i) {
    const ipc::OperatorCommand& c = in.commands[i];
    if (c.type == CommandType::kNone) {
      continue;  // a ground heartbeat: the operator is there, nothing to judge
    }
    const ipc::CommandVerdict v = on_command(c.type, now, out);
    verdicts_[verdict_count_ % ipc::ControlStatus::kVerdicts] =
        ipc::ControlStatus::Verdict{c.sequence, c.source, static_cast<uint8_t>(v), 0};
    ++verdict_count_;
  }
}

// GPS loss in the learn phase starts the return by itself.
void ControlCore::watch_gps(const ControlInputs& in, ControlOutputs& out) {
  if (in.autopilot == nullptr || !machine_.learning()) {
    return;
  }
  const int64_t now = in.now_ns;
  if (!in.autopilot->gps_ok && in.autopilot->link_ok) {
    if (gps_bad_since_ns_ < 0) {
      gps_bad_since_ns_ = now;
    }
    if (now - gps_bad_since_ns_ >= seconds_to_ns(config_.mission.gps_loss_confirm_s)) {
      transition(machine_.on_gps_lost(now), out);
    }
  } else {
    gps_bad_since_ns_ = -1;
  }
}

SafetyInputs ControlCore::safety_inputs(const ControlInputs& in) const {
  SafetyInputs si;
  si.now_ns = in.now_ns;
  si.vision_required = ipc::flying_on_vision(machine_.state(), machine_.resume_state());
  si.snapshot_seen = snapshot_seen_ || si.vision_required;
  si.snapshot_ns = snapshot_ns_;
  si.snapshot_invalid = snapshot_invalid_;
  si.snapshot_jump = snapshot_jump_;
  si.localization_good = localization_good_;
  si.localization_good_ns = localization_good_ns_;
  if (in.autopilot != nullptr && in.autopilot->last_heartbeat_ns != 0) {
    // The link lives while anything valid arrives: on a lossy radio the 50 Hz attitude still
    // gets through when two 1 Hz heartbeats in a row do not.
    si.autopilot_seen = true;
    si.autopilot_ns = std::max(in.autopilot->last_heartbeat_ns, in.autopilot->attitude_t_ns);
  }
  if (in.autopilot != nullptr && in.autopilot->attitude_t_ns != 0) {
    si.attitude_seen = true;
    si.attitude_ns = in.autopilot->attitude_t_ns;
  }
  si.learn_snapshots =
      si.vision_required && snapshot_seen_ && snapshot_.phase == ipc::Phase::kLearn;
  si.vision_since_ns = vision_since_ns_;
  if (in.gimbal != nullptr && in.gimbal->last_node_status_ns != 0) {
    si.gimbal_seen = true;
    si.gimbal_ns = in.gimbal->last_node_status_ns;
  }
  if (in.gimbal != nullptr && in.gimbal->last_status_ns != 0) {
    si.gimbal_status_seen = true;
    si.gimbal_status_ns = in.gimbal->last_status_ns;
  }
  si.operator_seen = in.operator_heard_ns != 0;
  si.operator_ns = in.operator_heard_ns;
  si.mode_pending = mode_pending_;
  si.mode_sent_ns = mode_sent_ns_;
  si.mode_rejected = mode_rejected_;
  si.telemetry_missing = in.autopilot != nullptr ? in.autopilot->telemetry_missing : 0;
  return si;
}

// Arrival at the start of the route.
void ControlCore::watch_arrival(int64_t now, bool have_path, const FollowInput& fin,
                                ControlOutputs& out) {
  // The trunk's distance along the route to its start, plus the leaf's own offset from the
  // trunk (the leaf can be metres short of the trunk). Not the vertices left in the window: a
  // route can start with several at one place (PX4 turns to its first waypoint over the
  // take-off point), and the distance left is what says home.
  if (machine_.state() == State::kReturn && have_path && localization_good_ &&
      std::max(0.0, fin.distance_to_start_m) + fin.p_leaf.head<2>().norm() <=
          config_.mission.arrival_radius_m) {
    transition(machine_.on_arrived_home(now), out);
  }
}

// The commands for the state the vehicle is in: follow the route, hover over its start, hold.
void ControlCore::command(const ControlInputs& in, bool have_path, FollowInput& fin,
                          ControlOutputs& out) {
  const int64_t now = in.now_ns;
  const double body_roll = in.autopilot != nullptr ? in.autopilot->roll_rad : 0.0;
  const double body_pitch = in.autopilot != nullptr ? in.autopilot->pitch_rad : 0.0;
  const State state = machine_.state();
  out.follow = FollowOutput{};
  const bool on_vision_path = state == State::kReturn || state == State::kHomeHover;
  fin.yaw_enu_rad = in.autopilot != nullptr ? in.autopilot->yaw_rad : 0.0;
  fin.dt_s = on_vision_path ? dt_s_ : 0.0;  // HOLD freezes the integral, other states forget it
  if (!on_vision_path && state != State::kHold) {
    follower_.reset();
  }
  if (on_vision_path && have_path) {
    if (state == State::kReturn) {
      out.follow = follower_.follow(fin);
    } else {
      // Hover over the start of the route: the first vertex, the trunk or the last in the window.
      const Eigen::Vector3d target =
          fin.window_count > 0 ? fin.window[fin.window_count - 1] : Eigen::Vector3d::Zero();
      out.follow = follower_.hold_position(fin, target);
    }
    out.send_setpoint = true;
    out.setpoint = setpoint_of(now, out.follow);
    take_measured_gimbal();
    const GimbalOutput g = gimbal_controller_.step(ipc::from_msg(snapshot_.T_leaf_trunk),
                                                   ipc::from_msg(snapshot_.T_sensor_vehicle_leaf),
                                                   body_roll, body_pitch, dt_s_);
    out.send_gimbal = g.valid;
    out.gimbal = drivers::GimbalCommand{now, g.joints.roll, g.joints.pitch, g.joints.yaw};
  } else if (state == State::kHold && machine_.resume_state() != State::kLearn) {
    hold(now, have_path, fin, out);
  } else if ((state == State::kReturn || state == State::kHomeHover) && !have_path) {
    out.send_setpoint = true;  // no snapshot yet: hover while the first one comes
    out.setpoint = drivers::AttitudeSetpoint{now, 0.0, 0.0, 0.0, 0.0};
  }
}

// Nothing non-finite leaves the loop: a NaN in the follower (its integral above all, which a NaN
// would keep for good) resets it, and the autopilot gets a level hover instead; a non-finite
// gimbal command is not sent (the gimbal holds its last).
void ControlCore::guard_finite(int64_t now_ns, ControlOutputs& out) {
  const auto& sp = out.setpoint;
  if (out.send_setpoint &&
      !(std::isfinite(sp.roll_rad) && std::isfinite(sp.pitch_rad) &&
        std::isfinite(sp.yaw_rate_rad_s) && std::isfinite(sp.climb_rate_mps))) {
    ++nonfinite_commands_;
    follower_.reset();
    out.follow = FollowOutput{};
    out.setpoint = drivers::AttitudeSetpoint{now_ns, 0.0, 0.0, 0.0, 0.0};
  }
  const auto& g = out.gimbal;
  if (out.send_gimbal &&
      !(std::isfinite(g.roll_rad) && std::isfinite(g.pitch_rad) && std::isfinite(g.yaw_rad))) {
    ++nonfinite_commands_;
    out.send_gimbal = false;
  }
}

void ControlCore::fill_status(const ControlInputs& in, const SafetyVerdict& verdict,
                              uint8_t telemetry_missing, ControlOutputs& out) const {
  const int64_t now = in.now_ns;
  auto& st = out.status;
  st.version = ipc::ControlStatus::kVersion;
  st.state = machine_.state();
  st.previous_state = last_transition_.from;
  st.resume_state = machine_.resume_state();
  st.perception_mode = perception_mode_;
  st.last_transition_cause = static_cast<uint16_t>(last_transition_.cause);
  st.last_transition_t_ns = last_transition_.t_ns;
  st.safety_flags = verdict.flags;
  st.telemetry_missing = telemetry_missing;
  st.rt_granted = in.rt_granted ? 1 : 0;
  st.t_ns = now;
  st.cross_track_m = out.follow.cross_track_m;
  st.speed_limit = static_cast<uint8_t>(out.follow.speed_limit);
  st.distance_to_home_m = snapshot_seen_ ? snapshot_.distance_to_start_m : 0.0;
  st.cmd_roll_rad = out.send_setpoint ? out.setpoint.roll_rad : 0.0;
  st.cmd_pitch_rad = out.send_setpoint ? out.setpoint.pitch_rad : 0.0;
  st.cmd_yaw_rate_rad_s = out.send_setpoint ? out.setpoint.yaw_rate_rad_s : 0.0;
  st.cmd_climb_rate_mps = out.send_setpoint ? out.setpoint.climb_rate_mps : 0.0;
  st.cmd_gimbal_pitch_rad = out.send_gimbal ? out.gimbal.pitch_rad : 0.0;
  st.cmd_gimbal_yaw_rad = out.send_gimbal ? out.gimbal.yaw_rad : 0.0;
  st.snapshot_age_ms = snapshot_seen_ ? ns_to_seconds(now - snapshot_.image_t_ns) * 1e3 : -1.0;
  st.cycles = cycles_;
  st.capture_to_command_ms = capture_to_command_ms_;
  for (uint32_t i = 0; i < ipc::ControlStatus::kVerdicts; ++i) {
    st.verdicts[i] = verdicts_[i];
  }
  st.verdict_count = verdict_count_;
  st.map_storage_failed = snapshot_seen_ ? snapshot_.map_storage_failed : 0;
  st.map_vertices = snapshot_seen_ ? snapshot_.map_vertex_count : 0;
  st.map_vertices_durable = snapshot_seen_ ? snapshot_.map_vertices_durable : 0;
}

void ControlCore::step(const ControlInputs& in, ControlOutputs& out) {
  begin_cycle(in, out);
  take_commands(in, out);
  watch_gps(in, out);
  const SafetyInputs si = safety_inputs(in);
  const SafetyVerdict verdict = monitor_.evaluate(si);
  transition(machine_.on_safety(verdict, in.now_ns), out);
  FollowInput fin;
  const bool have_path = on_route() && build_follow_input(in.now_ns, fin);
  watch_arrival(in.now_ns, have_path, fin, out);
  command(in, have_path, fin, out);
  guard_finite(in.now_ns, out);
  perception_mode_ = next_perception_mode(perception_mode_, machine_.state(),
                                          machine_.resume_state(), reported_mode_);
  fill_status(in, verdict, si.telemetry_missing, out);
}

}  // namespace homeward::control
