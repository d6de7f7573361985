#pragma once
// The lockstep mission: bench, perception and control in one process on simulated time,
// deterministic and as fast as the CPU allows. The same PerceptionCore and control loop body
// (ControlLoopBody) as the real processes run here, and the protocols still go through their
// codecs (AutopilotLink's MAVLink frames into the simulated autopilot's parser, GimbalLink's
// DroneCAN transfers into the simulated gimbal's receiver); only the ports differ
// (lockstep_ports.hpp: simulated time instead of threads and iceoryx). A scripted operator
// starts the mission, starts the learn phase at altitude, and GPS fails on the scenario's cue.

#include <functional>
#include <string>

#include "homeward/hil/mission_report.hpp"
#include "homeward/hil/scenario.hpp"
#include "homeward/ipc/stereo_frame.hpp"

namespace homeward::hil {

struct MissionOptions {
  std::string out_dir = "mission-out";
  std::string scenario_path;   // real time: the file homeward-hil loads
  std::string control_config;  // empty: defaults (config/control.yaml's values are the same)
  bool progress = true;        // a progress line every 10 simulated seconds
};

struct MissionOutcome {
  MissionRecord record;
  bool pass = false;
  std::string report_json;
};

/// camera_black's frame: no light, only clipped read noise.
void blacken(ipc::StereoFrame& frame);

MissionOutcome run_lockstep_mission(const Scenario& scenario, const MissionOptions& options);

}  // namespace homeward::hil
