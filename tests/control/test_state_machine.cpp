// The state machine, transition by transition, table-driven as PX4's failsafe tests are.

#include <gtest/gtest.h>

#include <functional>
#include <ostream>
#include <string>
#include <vector>

#include "homeward/control_rt/state_machine.hpp"

namespace homeward::control {
namespace {

using ipc::CommandType;

struct Event {
  std::string name;
  std::function<std::optional<Transition>(StateMachine&, int64_t)> apply;
};

Event cmd(CommandType c, const char* name) {
  return {name, [c](StateMachine& m, int64_t t) { return m.on_command(c, t); }};
}
Event safety(Action a, Cause c, const char* name) {
  return {name, [a, c](StateMachine& m, int64_t t) {
            SafetyVerdict v;
            v.action = a;
            v.cause = c;
            return m.on_safety(v, t);
          }};
}
const Event kLearn = cmd(CommandType::kLearn, "learn");
const Event kReturn = cmd(CommandType::kReturn, "return");
const Event kHoldCmd = cmd(CommandType::kHold, "hold");
const Event kResume = cmd(CommandType::kResume, "resume");
const Event kRelease = cmd(CommandType::kReleaseToPilot, "release");
const Event kTakeAuthority = cmd(CommandType::kTakeAuthority, "take authority");
const Event kGpsLost{"gps lost", [](StateMachine& m, int64_t t) { return m.on_gps_lost(t); }};
const Event kArrived{"arrived", [](StateMachine& m, int64_t t) { return m.on_arrived_home(t); }};
const Event kSafetyHold = safety(Action::kHold, Cause::kSnapshotStale, "safety hold");
const Event kSafetyManual = safety(Action::kManual, Cause::kLocalizationLost, "safety manual");
const Event kSafetyClear = safety(Action::kContinue, Cause::kNone, "safety clear");
const Event kPilot{"pilot takeover", [](StateMachine& m, int64_t t) {
                     return m.on_takeover(Cause::kPilotTakeover, t);
                   }};
const Event kAutopilotLand{"autopilot failsafe", [](StateMachine& m, int64_t t) {
                             return m.on_takeover(Cause::kAutopilotFailsafe, t);
                           }};

struct Row {
  std::vector<Event> setup;  // brings the machine into the start state
  Event event;
  State expected;
  Cause cause;  // kNone: no transition expected
};

// How GoogleTest names a row in its output (instead of dumping its bytes).
void PrintTo(const Row& row, std::ostream* os) {
  *os << row.event.name << " -> " << to_string(row.expected);
}

class StateMachineTable : public ::testing::TestWithParam<Row> {};

TEST_P(StateMachineTable, Transition) {
  const Row& row = GetParam();
  StateMachine m;
  int64_t t = 0;
  for (const auto& e : row.setup) {
    e.apply(m, t += 10);
  }
  const State before = m.state();
  const auto tr = row.event.apply(m, t += 10);
  EXPECT_EQ(m.state(), row.expected) << row.event.name << " from " << to_string(before);
  if (row.cause == Cause::kNone) {
    EXPECT_FALSE(tr.has_value()) << row.event.name << " from " << to_string(before);
  } else {
    ASSERT_TRUE(tr.has_value()) << row.event.name << " from " << to_string(before);
    EXPECT_EQ(tr->from, before);
    EXPECT_EQ(tr->to, row.expected);
    EXPECT_EQ(tr->cause, row.cause);
    EXPECT_EQ(tr->t_ns, t);
  }
}

INSTANTIATE_TEST_SUITE_P(
    AllTransitions, StateMachineTable,
    ::testing::Values(
        // From IDLE.
        Row{{}, kLearn, State::kLearn, Cause::kOperatorLearn},
        Row{{}, kReturn, State::kReturn, Cause::kOperatorReturn},
        Row{{}, kHoldCmd, State::kIdle, Cause::kNone},
        Row{{}, kGpsLost, State::kIdle, Cause::kNone},
        Row{{}, kSafetyManual, State::kIdle, Cause::kNone},
        Row{{}, kRelease, State::kManual, Cause::kOperatorRelease},
        // From LEARN.
        Row{{kLearn}, kGpsLost, State::kReturn, Cause::kGpsLost},
        Row{{kLearn}, kReturn, State::kReturn, Cause::kOperatorReturn},
        Row{{kLearn}, kHoldCmd, State::kHold, Cause::kOperatorHold},
        Row{{kLearn}, kSafetyManual, State::kLearn, Cause::kNone},
        Row{{kLearn}, kArrived, State::kLearn, Cause::kNone},
        Row{{kLearn}, kRelease, State::kManual, Cause::kOperatorRelease},
        // From RETURN.
        Row{{kLearn, kGpsLost}, kArrived, State::kHomeHover, Cause::kArrivedHome},
        Row{{kLearn, kGpsLost}, kSafetyHold, State::kHold, Cause::kSnapshotStale},
        Row{{kLearn, kGpsLost}, kSafetyManual, State::kManual, Cause::kLocalizationLost},
        Row{{kLearn, kGpsLost}, kSafetyClear, State::kReturn, Cause::kNone},
        Row{{kLearn, kGpsLost}, kHoldCmd, State::kHold, Cause::kOperatorHold},
        Row{{kLearn, kGpsLost}, kLearn, State::kReturn, Cause::kNone},
        Row{{kLearn, kGpsLost}, kRelease, State::kManual, Cause::kOperatorRelease},
        // From HOLD entered by the safety monitor: it lifts it when clear.
        Row{{kLearn, kGpsLost, kSafetyHold},
            kSafetyClear,
            State::kReturn,
            Cause::kLocalizationRecovered},
        Row{{kLearn, kGpsLost, kSafetyHold},
            kSafetyManual,
            State::kManual,
            Cause::kLocalizationLost},
        Row{{kLearn, kGpsLost, kSafetyHold}, kResume, State::kReturn, Cause::kOperatorResume},
        // From HOLD the operator asked for: only the operator lifts it.
        Row{{kLearn, kGpsLost, kHoldCmd}, kSafetyClear, State::kHold, Cause::kNone},
        Row{{kLearn, kGpsLost, kHoldCmd}, kResume, State::kReturn, Cause::kOperatorResume},
        Row{{kLearn, kHoldCmd}, kResume, State::kLearn, Cause::kOperatorResume},
        // From HOME_HOVER.
        Row{{kLearn, kGpsLost, kArrived}, kSafetyHold, State::kHold, Cause::kSnapshotStale},
        Row{{kLearn, kGpsLost, kArrived, kSafetyHold},
            kSafetyClear,
            State::kHomeHover,
            Cause::kLocalizationRecovered},
        Row{{kLearn, kGpsLost, kArrived}, kRelease, State::kManual, Cause::kOperatorRelease},
        Row{{kLearn, kGpsLost, kArrived}, kArrived, State::kHomeHover, Cause::kNone},
        // From MANUAL.
        Row{{kRelease}, kTakeAuthority, State::kHold, Cause::kOperatorTakeAuthority},
        Row{{kRelease}, kLearn, State::kLearn, Cause::kOperatorLearn},
        Row{{kRelease}, kReturn, State::kReturn, Cause::kOperatorReturn},
        Row{{kRelease}, kSafetyHold, State::kManual, Cause::kNone},
        Row{{kRelease}, kRelease, State::kManual, Cause::kNone},
        // The pilot and the autopilot always win: MANUAL from any state, with their own cause.
        Row{{kLearn}, kPilot, State::kManual, Cause::kPilotTakeover},
        Row{{kLearn, kGpsLost}, kPilot, State::kManual, Cause::kPilotTakeover},
        Row{{kLearn, kGpsLost}, kAutopilotLand, State::kManual, Cause::kAutopilotFailsafe},
        Row{{kLearn, kGpsLost, kSafetyHold}, kPilot, State::kManual, Cause::kPilotTakeover},
        Row{{kLearn, kGpsLost, kArrived},
            kAutopilotLand,
            State::kManual,
            Cause::kAutopilotFailsafe},
        Row{{}, kPilot, State::kManual, Cause::kPilotTakeover},
        Row{{kRelease}, kPilot, State::kManual, Cause::kNone},
        // GPS lost while the operator holds the learn phase: the return starts.
        Row{{kLearn, kHoldCmd}, kGpsLost, State::kReturn, Cause::kGpsLost},
        // GPS lost in a HOLD of the return is nothing new.
        Row{{kLearn, kGpsLost, kHoldCmd}, kGpsLost, State::kHold, Cause::kNone}),
    [](const ::testing::TestParamInfo<Row>& row_info) {
      return "Row" + std::to_string(row_info.index);
    });

TEST(StateMachine, StartMissionIsSafeOnlyFromIdleOrManual) {
  StateMachine m;
  EXPECT_TRUE(m.accepts_start_mission());
  m.on_command(CommandType::kLearn, 10);
  EXPECT_FALSE(m.accepts_start_mission()) << "LEARN: the mission already flies";
  m.on_gps_lost(20);
  EXPECT_FALSE(m.accepts_start_mission()) << "RETURN: a GPS mission without GPS";
  m.on_command(CommandType::kHold, 30);
  EXPECT_FALSE(m.accepts_start_mission());
  m.on_command(CommandType::kReleaseToPilot, 40);
  EXPECT_TRUE(m.accepts_start_mission()) << "MANUAL: the operator hands the vehicle back";
}

}  // namespace
}  // namespace homeward::control
