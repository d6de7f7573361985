#pragma once
// The real-time mission: RouDi, homeward-hil, homeward-perception and homeward-control as
// separate processes on the wall clock, the runner as the scripted operator (OperatorCommand
// over iceoryx) and as the recorder (BenchTruth, ControlStatus and LocalizationSnapshot). It
// measures what lockstep cannot: perception's frame-to-snapshot latency, the snapshot's age at
// control, and control's wake-up latency, all under the load of the whole system.

#include "homeward/hil/lockstep_mission.hpp"

namespace homeward::hil {

/// Throws std::runtime_error when a process cannot start.
MissionOutcome run_realtime_mission(const Scenario& scenario, const MissionOptions& options);

}  // namespace homeward::hil
