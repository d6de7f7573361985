#include "homeward/control_rt/mode_authority.hpp"

namespace homeward::control {

void AuthorityConfig::read(const ConfigNode& n) {
  n.read("fs_ekf_action", fs_ekf_action);
  n.read("com_posctl_navl", com_posctl_navl);
  n.read("failsafe_window_s", failsafe_window_s);
}

void AuthorityConfig::validate(const ConfigNode& n) const {
  n.require(fs_ekf_action >= 1 && fs_ekf_action <= 3, "fs_ekf_action",
            "must be ArduPilot's 1 (LAND), 2 (ALT_HOLD) or 3 (LAND even in STABILIZE)");
  n.require(com_posctl_navl == 0 || com_posctl_navl == 1, "com_posctl_navl",
            "must be PX4's 0 (Altitude) or 1 (Land)");
  n.require(failsafe_window_s > 0.0, "failsafe_window_s", "must be > 0");
}

FlightMode position_loss_failsafe_mode(drivers::AutopilotProfile profile,
                                       const AuthorityConfig& c) {
  if (profile == drivers::AutopilotProfile::kPx4) {
    return c.com_posctl_navl == 1 ? FlightMode::kLand : FlightMode::kAltitude;
  }
  return c.fs_ekf_action == 2 ? FlightMode::kAltitude : FlightMode::kLand;
}

FlightMode mission_end_mode(drivers::AutopilotProfile profile) {
  return profile == drivers::AutopilotProfile::kPx4 ? FlightMode::kLoiter : FlightMode::kUnknown;
}

void ModeAuthority::on_request(FlightMode mode, FlightMode reported, bool release) {
  if (release) {
    clear();  // released to the pilot
    return;
  }
  state_ = reported == mode ? State::kHeld : State::kPending;
  mode_ = mode;
  before_ = reported;
}

void ModeAuthority::on_rejected() { clear(); }

bool ModeAuthority::is_position_loss_failsafe(const AuthorityInputs& in) const {
  return in.reported == failsafe_mode_ && in.failsafe_active && in.gps_loss_recent &&
         (in.learning || state_ == State::kPending);
}

bool ModeAuthority::is_mission_end(const AuthorityInputs& in) const {
  return mission_end_mode_ != FlightMode::kUnknown && in.reported == mission_end_mode_ &&
         mode_ == FlightMode::kMission && state_ == State::kHeld && in.learning && in.at_last_item;
}

Takeover ModeAuthority::update(const AuthorityInputs& in) {
  if (!in.link_ok || in.reported == FlightMode::kUnknown || state_ == State::kNone) {
    return Takeover::kNone;
  }
  if (in.reported == mode_) {
    state_ = State::kHeld;
    return Takeover::kNone;
  }
  // While the request is in flight the autopilot still reports the mode it was in; any other
  // mode is someone else's choice.
  if (state_ == State::kPending && (in.reported == before_ || before_ == FlightMode::kUnknown)) {
    before_ = in.reported;  // the first mode heard since the request, if it was not known then
    return Takeover::kNone;
  }
  if (is_position_loss_failsafe(in)) {
    ++failsafes_excused_;
    if (state_ == State::kPending) {
      before_ = in.reported;  // the request goes on from the failsafe's mode
    } else {
      clear();  // the learn's mission is over; homeward may ask for the return's mode
    }
    return Takeover::kNone;
  }
  if (is_mission_end(in)) {
    // The mission homeward started goes on as the firmware's hold: still homeward's, so that
    // the pilot's next switch is a takeover, and the return may ask for its mode.
    ++missions_ended_;
    mode_ = in.reported;
    return Takeover::kNone;
  }
  clear();
  locked_out_ = true;
  ++takeovers_;
  return in.reported == FlightMode::kLand || in.reported == FlightMode::kReturnToLaunch
             ? Takeover::kAutopilotFailsafe
             : Takeover::kPilot;
}

}  // namespace homeward::control
