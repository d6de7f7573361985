// What control tells perception to do, state by state: a user would see a map cut short (a
// return control denied stopped the mapping), a return flown on a map that was never loaded,
// or a learn after a return appended to the route already flown home.

#include <gtest/gtest.h>

#include "homeward/control_rt/perception_mode_selector.hpp"

namespace homeward::control {
namespace {

using ipc::PerceptionMode;

struct Row {
  PerceptionMode current;
  State state;
  State resume;
  FlightMode autopilot;
  PerceptionMode expected;
};

TEST(PerceptionModeSelector, EveryStateAsTheTableSays) {
  const Row rows[] = {
      // Nothing asked yet: a control process that has just started changes nothing.
      {PerceptionMode::kIdle, State::kIdle, State::kReturn, FlightMode::kLoiter,
       PerceptionMode::kIdle},
      {PerceptionMode::kMap, State::kIdle, State::kReturn, FlightMode::kMission,
       PerceptionMode::kMap},
      {PerceptionMode::kLocalize, State::kIdle, State::kReturn, FlightMode::kOffboard,
       PerceptionMode::kLocalize},
      // The learn, and the operator's hold of it (the autopilot loiters under GPS).
      {PerceptionMode::kIdle, State::kLearn, State::kReturn, FlightMode::kMission,
       PerceptionMode::kMap},
      {PerceptionMode::kLocalize, State::kLearn, State::kReturn, FlightMode::kMission,
       PerceptionMode::kMap},
      {PerceptionMode::kMap, State::kHold, State::kLearn, FlightMode::kLoiter,
       PerceptionMode::kMap},
      // The hand-over: mapping goes on until the autopilot is in homeward's OFFBOARD.
      {PerceptionMode::kMap, State::kReturn, State::kReturn, FlightMode::kMission,
       PerceptionMode::kMap},
      {PerceptionMode::kMap, State::kReturn, State::kReturn, FlightMode::kAltitude,
       PerceptionMode::kMap},
      {PerceptionMode::kMap, State::kReturn, State::kReturn, FlightMode::kOffboard,
       PerceptionMode::kLocalize},
      {PerceptionMode::kMap, State::kHold, State::kReturn, FlightMode::kOffboard,
       PerceptionMode::kLocalize},
      // Once localizing, it stays so on vision, whatever the autopilot reports meanwhile.
      {PerceptionMode::kLocalize, State::kReturn, State::kReturn, FlightMode::kAltitude,
       PerceptionMode::kLocalize},
      {PerceptionMode::kLocalize, State::kHold, State::kReturn, FlightMode::kOffboard,
       PerceptionMode::kLocalize},
      {PerceptionMode::kLocalize, State::kHomeHover, State::kReturn, FlightMode::kOffboard,
       PerceptionMode::kLocalize},
      // A return from IDLE (a restarted control, the map on disk): localize at once.
      {PerceptionMode::kIdle, State::kReturn, State::kReturn, FlightMode::kLoiter,
       PerceptionMode::kLocalize},
      // The pilot: what perception was doing goes on.
      {PerceptionMode::kMap, State::kManual, State::kReturn, FlightMode::kAltitude,
       PerceptionMode::kMap},
      {PerceptionMode::kLocalize, State::kManual, State::kReturn, FlightMode::kAltitude,
       PerceptionMode::kLocalize},
  };
  for (const Row& r : rows) {
    EXPECT_EQ(next_perception_mode(r.current, r.state, r.resume, r.autopilot), r.expected)
        << "from " << to_string(r.current) << " in " << to_string(r.state) << " (resume "
        << to_string(r.resume) << ", autopilot " << to_string(r.autopilot) << ")";
  }
}

}  // namespace
}  // namespace homeward::control
