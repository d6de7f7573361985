#pragma once
// Who flies the vehicle: the flight mode the autopilot reports, against the one homeward asked
// for. DESIGN.md's authority rule, as PX4's failsafe framework treats user intent (a user
// takeover is honoured at once and cleared only by a new request of the user's own): homeward
// holds authority only in a mode it requested and the autopilot confirmed in its HEARTBEAT; a
// mode change it did not request ends that authority at once, and after such a takeover it
// requests no mode again until the operator hands the vehicle back.
//
// Pure logic, no clock: ControlCore tells it every request, every acknowledgement, and once a
// cycle the mode the autopilot reports.

#include <cstdint>

#include "homeward/drivers/autopilot/autopilot_types.hpp"

namespace homeward::control {

enum class Takeover : uint8_t {
  kNone = 0,
  kPilot,  // the pilot's RC mode switch (or the ground's): any mode homeward did not ask for
  kAutopilotFailsafe,  // the autopilot's own LAND or RTL (battery, RC loss, EKF, geofence...)
};

class ModeAuthority {
 public:
  /// homeward asked for `mode`; `reported` is what the autopilot reports now. A request for
  /// MANUAL hands the vehicle to the pilot: homeward holds no authority after it.
  void on_request(drivers::FlightMode mode, drivers::FlightMode reported);
  /// The autopilot refused the last request (or never answered it).
  void on_rejected();
  /// Once a cycle. `link_ok`: the reported mode is current. Without GPS (`gps_ok` false) the
  /// autopilot's EKF failsafe (ArduPilot FS_EKF_ACTION, default 1 = LAND, 2 = ALT_HOLD) leaves
  /// any mode that needs a position: in the learn phase (`learning`), or while homeward's own
  /// request for the return is still in flight, a change to LAND or to the pilot's altitude
  /// mode is that failsafe, the very event homeward's return answers, and not a takeover.
  Takeover update(drivers::FlightMode reported, bool link_ok, bool gps_ok, bool learning);
  /// The operator hands authority back (take-authority, return, start mission).
  void hand_back() { locked_out_ = false; }

  /// True while homeward may request a mode at all.
  bool may_request() const { return !locked_out_; }
  /// True when `mode` is the one homeward holds or has asked for and not been refused.
  bool holds_or_pending(drivers::FlightMode mode) const {
    return state_ != State::kNone && mode_ == mode;
  }
  bool held() const { return state_ == State::kHeld; }
  drivers::FlightMode mode() const { return mode_; }
  uint32_t takeovers() const { return takeovers_; }

 private:
  enum class State : uint8_t { kNone, kPending, kHeld };
  State state_ = State::kNone;
  drivers::FlightMode mode_ = drivers::FlightMode::kUnknown;
  drivers::FlightMode before_ = drivers::FlightMode::kUnknown;  // reported when requested
  bool locked_out_ = false;
  uint32_t takeovers_ = 0;
};

}  // namespace homeward::control
