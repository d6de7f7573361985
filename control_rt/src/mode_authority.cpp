#include "homeward/control_rt/mode_authority.hpp"

namespace homeward::control {

using drivers::FlightMode;

void ModeAuthority::on_request(FlightMode mode, FlightMode reported) {
  if (mode == FlightMode::kManual) {
    state_ = State::kNone;  // released to the pilot
    mode_ = FlightMode::kUnknown;
    return;
  }
  state_ = reported == mode ? State::kHeld : State::kPending;
  mode_ = mode;
  before_ = reported;
}

void ModeAuthority::on_rejected() {
  state_ = State::kNone;
  mode_ = FlightMode::kUnknown;
}

Takeover ModeAuthority::update(FlightMode reported, bool link_ok, bool gps_ok, bool learning) {
  if (!link_ok || reported == FlightMode::kUnknown || state_ == State::kNone) {
    return Takeover::kNone;
  }
  if (reported == mode_) {
    state_ = State::kHeld;
    return Takeover::kNone;
  }
  // While the request is in flight the autopilot still reports the mode it was in; any other
  // mode is someone else's choice.
  if (state_ == State::kPending && (reported == before_ || before_ == FlightMode::kUnknown)) {
    before_ = reported;  // the first mode heard since the request, if it was not known then
    return Takeover::kNone;
  }
  const bool ekf_failsafe = !gps_ok && (learning || state_ == State::kPending) &&
                            (reported == FlightMode::kLand || reported == FlightMode::kManual);
  if (ekf_failsafe) {
    if (state_ == State::kPending) {
      before_ = reported;  // the request goes on from the failsafe's mode
    } else {
      state_ = State::kNone;
      mode_ = FlightMode::kUnknown;
    }
    return Takeover::kNone;
  }
  state_ = State::kNone;
  mode_ = FlightMode::kUnknown;
  locked_out_ = true;
  ++takeovers_;
  return reported == FlightMode::kLand || reported == FlightMode::kReturnToLaunch
             ? Takeover::kAutopilotFailsafe
             : Takeover::kPilot;
}

}  // namespace homeward::control
