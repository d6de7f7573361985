#pragma once
// The autopilot driver: a thread that owns the serial port, the MAVLink parser and the
// AutopilotLink, and exchanges fixed-size messages with the control loop through SPSC rings,
// so the loop never blocks, locks or makes a system call for the autopilot.
//
// Threads: exactly one thread (the control loop) calls push_setpoint, push_mode_request,
// latest_telemetry and take_mode_result; exactly one other (the ground link's helper) calls
// push_mission and take_mission_result; the driver's own thread does all I/O.

#include <atomic>
#include <cstdint>
#include <thread>

#include "homeward/common/latest_value.hpp"
#include "homeward/common/spsc_ring.hpp"
#include "homeward/drivers/autopilot/autopilot_link.hpp"
#include "homeward/drivers/mavlink/frame.hpp"
#include "homeward/drivers/serial/serial_port.hpp"

namespace homeward::drivers {

struct AutopilotDriverStats {
  SerialStats serial;
  mavlink::ParserStats parser;
};

class AutopilotDriver {
 public:
  explicit AutopilotDriver(const AutopilotConfig& config);
  ~AutopilotDriver();
  AutopilotDriver(const AutopilotDriver&) = delete;
  AutopilotDriver& operator=(const AutopilotDriver&) = delete;

  /// Starts the I/O thread. The port is opened (and reopened after loss) by that thread.
  void start();
  void stop();

  // Control-loop side: wait-free, allocation-free.
  void push_setpoint(const AttitudeSetpoint& sp) noexcept { setpoints_.write(sp); }
  bool push_mode_request(const ModeRequest& r) noexcept { return mode_requests_.try_push(r); }
  bool latest_telemetry(AutopilotTelemetry& out) noexcept { return telemetry_.read(out); }
  bool take_mode_result(ModeResult& out) noexcept { return mode_results_.try_pop(out); }

  // Ground-link side: a waypoint mission to upload, and the upload's MAV_MISSION_RESULT.
  bool push_mission(const mission::Mission& m) noexcept { return missions_.try_push(m); }
  bool take_mission_result(uint8_t& out) noexcept { return mission_results_.try_pop(out); }

  /// The I/O thread's counters, updated every 5 ms. For one monitoring thread.
  AutopilotDriverStats stats();

 private:
  void run();

  AutopilotConfig config_;
  SerialPort port_;
  mavlink::Parser parser_;
  AutopilotLink link_;
  LatestValue<AttitudeSetpoint> setpoints_;
  SpscRing<ModeRequest, 8> mode_requests_;
  LatestValue<AutopilotTelemetry> telemetry_;
  SpscRing<ModeResult, 8> mode_results_;
  SpscRing<mission::Mission, 2> missions_;
  SpscRing<uint8_t, 4> mission_results_;
  mission::Mission mission_;  // the driver thread's copy of the one being uploaded
  LatestValue<AutopilotDriverStats> stats_;
  AutopilotDriverStats last_stats_;
  std::atomic<bool> running_{false};
  std::thread thread_;
};

}  // namespace homeward::drivers
