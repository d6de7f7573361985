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

#include "homeward/common/clock.hpp"
#include "homeward/common/latency_histogram.hpp"
#include "homeward/common/latest_value.hpp"
#include "homeward/common/spsc_ring.hpp"
#include "homeward/common/wake_signal.hpp"
#include "homeward/drivers/autopilot/autopilot_link.hpp"
#include "homeward/drivers/autopilot/autopilot_port.hpp"
#include "homeward/drivers/mavlink/frame.hpp"
#include "homeward/drivers/serial/serial_port.hpp"

namespace homeward::drivers {

struct AutopilotDriverStats {
  SerialStats serial;
  mavlink::ParserStats parser;
  // The I/O thread's timing, refreshed once a second: command-to-wire (from the loop's
  // push_setpoint to the write(2) that carries the setpoint) and the lateness of its timed
  // wake-ups (a poll timeout's end past the time asked), microseconds.
  double command_to_wire_p50_us = 0.0, command_to_wire_p99_us = 0.0, command_to_wire_max_us = 0.0;
  double wakeup_p99_us = 0.0, wakeup_max_us = 0.0;
};

/// The I/O thread's full histograms (io_timing(), after stop()).
struct DriverIoTiming {
  LatencyHistogram command_to_wire;  // autopilot only
  LatencyHistogram wakeup;
  bool fifo = false;  // the thread got SCHED_FIFO at its io_priority
};

class AutopilotDriver final : public AutopilotPort {
 public:
  explicit AutopilotDriver(const AutopilotConfig& config);
  ~AutopilotDriver() override;
  AutopilotDriver(const AutopilotDriver&) = delete;
  AutopilotDriver& operator=(const AutopilotDriver&) = delete;

  /// Starts the I/O thread. The port is opened (and reopened after loss) by that thread.
  void start();
  void stop();

  // Control-loop side: wait-free, allocation-free. A setpoint or a mode request wakes the I/O
  // thread (one eventfd write), so that it goes out now rather than at the next poll timeout.
  void push_setpoint(const AttitudeSetpoint& sp) noexcept override {
    setpoints_.write(StampedSetpoint{sp, monotonic_now_ns()});
    wake_.notify();
  }
  bool push_mode_request(const ModeRequest& r) noexcept override {
    const bool pushed = mode_requests_.try_push(r);
    wake_.notify();
    return pushed;
  }
  bool latest_telemetry(AutopilotTelemetry& out) noexcept override { return telemetry_.read(out); }
  bool take_mode_result(ModeResult& out) noexcept override { return mode_results_.try_pop(out); }

  // Ground-link side: a waypoint mission to upload, and the upload's MAV_MISSION_RESULT.
  bool push_mission(const mission::Mission& m) noexcept { return missions_.try_push(m); }
  bool take_mission_result(uint8_t& out) noexcept { return mission_results_.try_pop(out); }

  /// The I/O thread's counters, updated every 5 ms. For one monitoring thread.
  AutopilotDriverStats stats();
  /// The I/O thread's histograms: read after stop() (the thread writes them while it runs).
  const DriverIoTiming& io_timing() const { return timing_; }
  /// Whether the I/O thread got SCHED_FIFO: 0 not yet known, 1 yes, -1 no (or not asked).
  int io_realtime() const { return io_realtime_.load(); }

 private:
  struct StampedSetpoint {
    AttitudeSetpoint setpoint;
    int64_t pushed_ns = 0;
  };
  void run();
  void exchange(uint8_t* out, uint8_t* in, std::size_t in_size);
  void publish(int64_t now_ns, int64_t& next_telemetry_ns, int64_t& next_timing_ns);

  AutopilotConfig config_;
  SerialPort port_;
  mavlink::Parser parser_;
  AutopilotLink link_;
  LatestValue<StampedSetpoint> setpoints_;
  WakeSignal wake_;
  DriverIoTiming timing_;
  int64_t pending_wire_ns_ = 0;  // when the setpoint not yet on the wire was pushed
  std::atomic<int> io_realtime_{0};
  SpscRing<ModeRequest, 8> mode_requests_;
  LatestValue<AutopilotTelemetry> telemetry_;
  SpscRing<ModeResult, 8> mode_results_;
  SpscRing<mission::Mission, 2> missions_;
  SpscRing<uint8_t, 4> mission_results_;
  mission::Mission mission_;  // the driver thread's copy of the one being uploaded
  LatestValue<AutopilotDriverStats> stats_;
  AutopilotDriverStats last_stats_;  // the monitoring thread's copy
  AutopilotDriverStats io_stats_;    // the I/O thread's
  std::atomic<bool> running_{false};
  std::thread thread_;
};

}  // namespace homeward::drivers
