#pragma once
// homeward-hil's shell: the bench on the wall clock, beside the real homeward-perception and
// homeward-control. The autopilot speaks MAVLink on a pseudo-terminal (homeward-control opens
// its slave as it would /dev/ttyUSB0), the gimbal speaks DroneCAN on a CAN transport
// (userspace bus or SocketCAN), the camera publishes StereoFrames to iceoryx at its rate, and
// the ground truth goes out as BenchTruth. Physics and devices run at 500 Hz on one thread, the
// renderer on another.

#include <atomic>
#include <string>

#include "homeward/common/camera_mount.hpp"
#include "homeward/hil/scenario.hpp"

namespace homeward::hil {

struct RealtimeBenchOptions {
  std::string pty_link = "/tmp/homeward-hil-autopilot";  // a symlink to the pty's slave
  std::string can_bus = "ucan:/tmp/homeward-hil-can.sock";
  bool host_can_hub = true;  // serve the userspace bus (else join one, or SocketCAN)
  CameraMount mount;
  // The autopilot starts without a mission: the operator uploads it through the companion
  // (else it starts with the scenario's route, as if uploaded before the bench started).
  bool mission_from_operator = false;
  // Where ArduPilot SITL keeps its files (bench.autopilot.backend: sitl): its eeprom, its log
  // (arducopter.log) and the bench.parm written for the run. Empty: a folder in /tmp.
  std::string autopilot_dir;
};

struct RealtimeBenchStats {
  uint64_t frames = 0;
  double render_p50_ms = 0.0;
  double render_p99_ms = 0.0;
  uint64_t physics_overruns = 0;  // steps that started more than one step late
};

/// Runs until stop; iceoryx's runtime must be initialised. Returns an exit code.
int run_realtime_bench(const Scenario& scenario, const RealtimeBenchOptions& options,
                       const std::atomic<bool>& stop, RealtimeBenchStats& stats);

}  // namespace homeward::hil
