#pragma once
// The fault matrix: every fault kind, injected one at a time into the same short mission, with
// what the system must do about it and how soon it must notice (the safety monitor's timeout
// for that input plus one control period). homeward-mission --faults flies it and writes
// faults.json and faults.md.

#include <string>
#include <vector>

#include "homeward/hil/lockstep_mission.hpp"
#include "homeward/hil/scenario.hpp"
#include "homeward/hil/sim_autopilot.hpp"

namespace homeward::hil {

struct MatrixEntry {
  FaultSpec fault;
  double detect_within_ms = -1.0;  // < 0: no detection required (the fault is tolerated)
  bool realtime_only = false;
  bool lockstep_only = false;
  // The frame captured just before the fault still goes through perception and its snapshot
  // arrives after the fault, so the staleness watchdog starts that much later: in real time
  // the limit takes this run's measured frame-to-snapshot p99 in place of the nominal 40 ms.
  bool in_flight_frame = false;
  // A pilot takeover or the autopilot's own failsafe: control must be MANUAL within this long
  // of the fault, and send no mode request after it.
  bool takeover = false;
  double manual_within_ms = -1.0;
};

/// The matrix for the safety configuration in config/control.yaml, on the autopilot (and its
/// firmware parameters) that the base mission's bench plays.
std::vector<MatrixEntry> fault_matrix(const SimAutopilotConfig& autopilot = SimAutopilotConfig{});

struct MatrixResult {
  MatrixEntry entry;
  FaultRecord record;
  bool detected_in_time = true;
  double limit_ms = -1.0;  // the detection limit applied (real time adds its margins)
  bool pass = false;
  std::string skipped;  // why it was not flown here
};

/// Flies the entries whose type is in `types` (all when empty) on `base`, one run each, into
/// out_dir/<type>/, and writes out_dir/faults.json and out_dir/faults.md.
std::vector<MatrixResult> run_fault_matrix(const Scenario& base, const MissionOptions& options,
                                           bool realtime, const std::vector<std::string>& types);

/// One entry on the lockstep bench (what the CI test calls).
MatrixResult run_fault_entry(const Scenario& base, const MatrixEntry& entry,
                             const MissionOptions& options, bool realtime);

}  // namespace homeward::hil
