#pragma once
// The record keeping both mission runners share: a control transition into the record (and one
// line on stdout), the localization control used on a tick, and the mission's conclusion (the
// judge's verdict, the home error, the map's check after the flight, the faults' rows).

#include <string>

#include "homeward/control_rt/transition.hpp"
#include "homeward/hil/fault_injector.hpp"
#include "homeward/hil/mission_judge.hpp"
#include "homeward/hil/mission_report.hpp"
#include "homeward/ipc/localization_snapshot.hpp"

namespace homeward::hil {

/// Appends the transition at t_s (mission time) and prints it, as an operator reads it.
void record_transition(MissionRecord& record, double t_s, control::State from, control::State to,
                       control::Cause cause);

/// Perception's estimate as control had it: the leaf in the trunk frame, localized or not.
void record_localization(TickSample& sample, const ipc::LocalizationSnapshot& snapshot);

/// The end of a mission: the verdict and the home error into record; the map on disk must
/// still load whole (every record written reads back, nothing rewritten), which each fault's
/// row states; the rows into record.
void conclude_mission(const MissionJudge& judge, const std::string& map_dir,
                      double altitude_offset_m, FaultInjector& faults, MissionRecord& record);

}  // namespace homeward::hil
