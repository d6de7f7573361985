#pragma once
// The mission state machine of DESIGN.md: IDLE -> LEARN -> RETURN -> HOME_HOVER, with HOLD
// (hover while localization recovers) and MANUAL (the pilot flies) reachable from any state.
// Pure logic: each event returns the transition it causes, if any, stamped with the time given.

#include <cstdint>
#include <optional>

#include "homeward/control_rt/safety_monitor.hpp"
#include "homeward/control_rt/transition.hpp"
#include "homeward/ipc/operator_command.hpp"

namespace homeward::control {

class StateMachine {
 public:
  State state() const { return state_; }
  /// The state HOLD returns to (RETURN, HOME_HOVER or LEARN).
  State resume_state() const { return resume_; }
  /// True when the current HOLD was entered by the safety monitor (it may lift it again).
  bool hold_by_safety() const { return hold_by_safety_; }
  int64_t entered_ns() const { return entered_ns_; }

  std::optional<Transition> on_command(ipc::CommandType command, int64_t now_ns);
  std::optional<Transition> on_gps_lost(int64_t now_ns);
  std::optional<Transition> on_arrived_home(int64_t now_ns);
  /// The autopilot left the mode homeward held (ModeAuthority): MANUAL from any state, with
  /// the takeover's own cause (kPilotTakeover or kAutopilotFailsafe).
  std::optional<Transition> on_takeover(Cause cause, int64_t now_ns);
  /// Where starting the GPS mission is safe: on the ground or hovering before the learn phase
  /// (IDLE), or when the operator hands a pilot-flown vehicle back to the mission (MANUAL).
  bool accepts_start_mission() const { return state_ == State::kIdle || state_ == State::kManual; }
  /// True in the learn phase: LEARN, or a HOLD that resumes it (the autopilot's own loiter).
  bool learning() const {
    return state_ == State::kLearn || (state_ == State::kHold && resume_ == State::kLearn);
  }
  /// Applies a safety verdict: HOLD or MANUAL, or, in a HOLD the monitor caused, the way back
  /// once the verdict is clear again.
  std::optional<Transition> on_safety(const SafetyVerdict& verdict, int64_t now_ns);

 private:
  std::optional<Transition> go(State to, Cause cause, int64_t now_ns);
  State state_ = State::kIdle;
  State resume_ = State::kReturn;
  bool hold_by_safety_ = false;
  int64_t entered_ns_ = 0;
};

}  // namespace homeward::control
