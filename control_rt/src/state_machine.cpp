#include "homeward/control_rt/state_machine.hpp"

namespace homeward::control {

using ipc::CommandType;

std::optional<Transition> StateMachine::go(State to, Cause cause, int64_t now_ns) {
  if (to == state_) {
    return std::nullopt;
  }
  Transition t{now_ns, state_, to, cause};
  if (to == State::kHold && state_ != State::kHold) {
    resume_ = state_ == State::kIdle || state_ == State::kManual ? State::kReturn : state_;
  }
  state_ = to;
  entered_ns_ = now_ns;
  if (to != State::kHold) {
    hold_by_safety_ = false;
  }
  return t;
}

std::optional<Transition> StateMachine::on_command(CommandType command, int64_t now_ns) {
  switch (command) {
    case CommandType::kLearn:
      if (state_ == State::kIdle || state_ == State::kManual) {
        return go(State::kLearn, Cause::kOperatorLearn, now_ns);
      }
      return std::nullopt;
    case CommandType::kReturn:
      if (state_ == State::kIdle || state_ == State::kLearn || state_ == State::kManual) {
        return go(State::kReturn, Cause::kOperatorReturn, now_ns);
      }
      if (state_ == State::kHold) {
        resume_ = State::kReturn;
        return go(State::kReturn, Cause::kOperatorReturn, now_ns);
      }
      return std::nullopt;
    case CommandType::kHold:
      if (state_ == State::kLearn || state_ == State::kReturn || state_ == State::kHomeHover) {
        hold_by_safety_ = false;
        return go(State::kHold, Cause::kOperatorHold, now_ns);
      }
      return std::nullopt;
    case CommandType::kResume:
      if (state_ == State::kHold) {
        return go(resume_, Cause::kOperatorResume, now_ns);
      }
      return std::nullopt;
    case CommandType::kReleaseToPilot:
      return go(State::kManual, Cause::kOperatorRelease, now_ns);
    case CommandType::kTakeAuthority:
      // The pilot hands control back: hover first, then the operator resumes or returns.
      if (state_ == State::kManual) {
        resume_ = State::kReturn;
        hold_by_safety_ = false;
        return go(State::kHold, Cause::kOperatorTakeAuthority, now_ns);
      }
      return std::nullopt;
    default:
      return std::nullopt;
  }
}

std::optional<Transition> StateMachine::on_gps_lost(int64_t now_ns) {
  // The emergency: the autopilot reports GPS lost while the route is being learned, whether
  // the mission flies or the operator holds it (the autopilot's loiter needs GPS too).
  if (learning()) {
    return go(State::kReturn, Cause::kGpsLost, now_ns);
  }
  return std::nullopt;
}

std::optional<Transition> StateMachine::on_arrived_home(int64_t now_ns) {
  if (state_ == State::kReturn) {
    return go(State::kHomeHover, Cause::kArrivedHome, now_ns);
  }
  return std::nullopt;
}

std::optional<Transition> StateMachine::on_takeover(Cause cause, int64_t now_ns) {
  if (state_ == State::kManual) {
    return std::nullopt;
  }
  return go(State::kManual, cause, now_ns);
}

std::optional<Transition> StateMachine::on_safety(const SafetyVerdict& v, int64_t now_ns) {
  const bool active =
      state_ == State::kReturn || state_ == State::kHold || state_ == State::kHomeHover;
  if (!active) {
    return std::nullopt;
  }
  if (v.action == Action::kManual) {
    return go(State::kManual, v.cause, now_ns);
  }
  if (v.action == Action::kHold && state_ != State::kHold) {
    auto t = go(State::kHold, v.cause, now_ns);
    hold_by_safety_ = true;
    return t;
  }
  if (v.action == Action::kContinue && state_ == State::kHold && hold_by_safety_) {
    return go(resume_, Cause::kLocalizationRecovered, now_ns);
  }
  return std::nullopt;
}

}  // namespace homeward::control
