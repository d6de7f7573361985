#pragma once
// Who flies the vehicle: the flight mode the autopilot reports, against the one homeward asked
// for. DESIGN.md's authority rule, kept as PX4's failsafe framework keeps user intent (a user's
// takeover is honoured at once, is sticky, and is cleared only by a new request of the user's
// own): homeward holds authority only in a mode it requested and the autopilot confirmed in its
// HEARTBEAT; any other mode the autopilot reports ends that authority at once, and after such a
// takeover homeward requests no mode again until the operator hands the vehicle back.
//
// One exception, and only one: the exact mode the autopilot's own position-loss failsafe
// switches to (ArduPilot FS_EKF_ACTION, PX4 COM_POSCTL_NAVL), in the learn phase or while
// homeward's own request is in flight, within a window after the GPS loss, and corroborated by
// the firmware in that very HEARTBEAT (MAV_STATE_CRITICAL: both firmwares report it while a
// failsafe is active). That is the event homeward's return answers, not a pilot. Any other mode
// then, the pilot's ALT_HOLD or STABILIZE above all, is the pilot's and wins.
//
// And the end of the learn's mission where the firmware leaves the mission mode by itself: PX4
// switches AUTO.MISSION to AUTO.LOITER once the last item is reached ("Mission finished,
// loitering", navigator's mission.cpp; measured in v1.15.4 SITL on the bench), ArduPilot stays
// in AUTO. Only the profile's end-of-mission mode, only from the mission homeward started, and
// only while the autopilot's MISSION_CURRENT names the mission's last item: a pilot's Hold on
// an earlier leg is the pilot's (on the last leg it cannot be told from the mission's end).
// The hold then stands for the mission homeward started: the pilot's next switch is a
// takeover, the position-loss failsafe from it is excused as from the mission.
//
// Pure logic, no clock: ControlCore tells it every request, every acknowledgement, and once a
// cycle (before the operator's commands) what the autopilot reports.

#include <cstdint>

#include "homeward/common/config.hpp"
#include "homeward/drivers/autopilot/autopilot_link.hpp"
#include "homeward/drivers/autopilot/autopilot_types.hpp"

namespace homeward::control {

enum class Takeover : uint8_t {
  kNone = 0,
  kPilot,  // the pilot's RC mode switch (or the ground's): a mode homeward did not ask for
  kAutopilotFailsafe,  // the autopilot's own LAND or RTL (battery, RC loss, geofence...)
};

/// The autopilot's position-loss failsafe, as its parameters set it. Named as the firmware
/// names them; the values read from the firmware at link-up replace these
/// (firmware_parameter_check.hpp), which stand in where a parameter never arrives.
struct AuthorityConfig {
  int fs_ekf_action = 1;            // ArduPilot FS_EKF_ACTION: 1 LAND, 2 ALT_HOLD, 3 LAND always
  int com_posctl_navl = 0;          // PX4 COM_POSCTL_NAVL: 0 Altitude, 1 Land
  double failsafe_window_s = 15.0;  // after the GPS loss (ArduCopter's EKF failsafe: ~8 s)

  void read(const ConfigNode& node);
  void validate(const ConfigNode& node) const;
};

/// The mode the autopilot's position-loss failsafe switches to.
FlightMode position_loss_failsafe_mode(drivers::AutopilotProfile profile,
                                       const AuthorityConfig& config);

/// What the autopilot reports this cycle, and the mission's situation.
struct AuthorityInputs {
  FlightMode reported = FlightMode::kUnknown;
  bool link_ok = false;          // the reported mode is current
  bool failsafe_active = false;  // the same HEARTBEAT says MAV_STATE_CRITICAL
  bool gps_loss_recent = false;  // GPS lost, within failsafe_window_s
  bool learning = false;         // LEARN, or a HOLD that resumes it
  bool at_last_item = false;     // MISSION_CURRENT names the mission's last item
};

/// The mode the autopilot switches to by itself when its mission is done (kUnknown: it stays
/// in the mission mode, as ArduPilot's AUTO does).
FlightMode mission_end_mode(drivers::AutopilotProfile profile);

class ModeAuthority {
 public:
  explicit ModeAuthority(FlightMode failsafe_mode = FlightMode::kLand,
                         FlightMode mission_end_mode = FlightMode::kUnknown)
      : failsafe_mode_(failsafe_mode), mission_end_mode_(mission_end_mode) {}

  /// homeward asked for `mode`; `reported` is what the autopilot reports now. A request for
  /// the release mode (`release`) hands the vehicle to the pilot: homeward holds no authority
  /// after it.
  void on_request(FlightMode mode, FlightMode reported, bool release);
  /// The autopilot refused the last request (or never answered it).
  void on_rejected();
  /// Once a cycle, before the operator's commands.
  Takeover update(const AuthorityInputs& in);
  /// The firmware's position-loss failsafe as its parameters were read.
  void set_failsafe_mode(FlightMode mode) { failsafe_mode_ = mode; }
  /// The operator hands authority back (take-authority, return, start mission).
  void hand_back() { locked_out_ = false; }

  /// True while homeward may request a mode at all.
  bool may_request() const { return !locked_out_; }
  /// True when `mode` is the one homeward holds or has asked for and not been refused.
  bool holds_or_pending(FlightMode mode) const { return state_ != State::kNone && mode_ == mode; }
  bool held() const { return state_ == State::kHeld; }
  FlightMode mode() const { return mode_; }
  FlightMode failsafe_mode() const { return failsafe_mode_; }
  uint32_t takeovers() const { return takeovers_; }
  /// The autopilot's position-loss failsafe, recognised and excused (not a takeover).
  uint32_t failsafes_excused() const { return failsafes_excused_; }
  /// The learn's mission ended by the firmware's own end-of-mission switch.
  uint32_t missions_ended() const { return missions_ended_; }

 private:
  enum class State : uint8_t { kNone, kPending, kHeld };
  bool is_position_loss_failsafe(const AuthorityInputs& in) const;
  bool is_mission_end(const AuthorityInputs& in) const;
  void clear() {
    state_ = State::kNone;
    mode_ = FlightMode::kUnknown;
  }

  FlightMode failsafe_mode_;
  FlightMode mission_end_mode_;
  State state_ = State::kNone;
  FlightMode mode_ = FlightMode::kUnknown;
  FlightMode before_ = FlightMode::kUnknown;  // reported when requested
  bool locked_out_ = false;
  uint32_t takeovers_ = 0;
  uint32_t failsafes_excused_ = 0;
  uint32_t missions_ended_ = 0;
};

}  // namespace homeward::control
