#pragma once
// The control loop's real-time measurement: the real ControlLoopBody in the RtLoop, with the
// real AutopilotDriver and GimbalDriver, its inputs taken through iceoryx from a LoopScript that
// drives every state and fault path inside the counted cycles. For the loop thread in steady
// state it counts heap allocations (the interposed allocator: link homeward_alloc_counter),
// page faults (getrusage(RUSAGE_THREAD)) and system calls (the kernel's syscall tracepoints),
// and records wake-up latency and compute time; every transition in those cycles is counted by
// state entered and by cause. homeward-rtbench and the allocation test run it.

#include <cstdint>
#include <map>
#include <string>

#include "homeward/common/latency_histogram.hpp"
#include "homeward/control_rt/control_config.hpp"

namespace homeward::hil {

struct RtLoopBenchOptions {
  double rate_hz = 1000.0;
  double duration_s = 100.0;  // of steady state
  double warmup_s = 0.5;
  int priority = 80;
  int cpu = -1;     // the loop's CPU
  int io_cpu = -1;  // the drivers' I/O threads and the scripted world's
  bool lock_memory = true;
  bool log_script = false;
  std::string can_path = "/tmp/homeward-rtbench-can.sock";
  /// The loop writes its flight log here, as homeward-control does (empty: none).
  std::string flight_log;
};

struct RtLoopBenchResult {
  uint64_t cycles = 0, deadline_misses = 0, skipped_periods = 0;
  LatencyHistogram wakeup, compute;
  uint64_t allocations = 0, page_faults = 0;
  bool syscalls_counted = false;
  std::string syscalls_why;
  // futex(2), clock_nanosleep(2) (one per cycle), write(2) (the WakeSignal to the autopilot's
  // I/O thread, one per setpoint pushed) and any other.
  uint64_t futex = 0, sleeps = 0, writes = 0, other_syscalls = 0;
  bool realtime = false, memory_locked = false, script_realtime = false;
  std::string warning;
  uint64_t script_rounds = 0;
  /// Transitions inside the counted cycles, by the state entered and by cause (their names).
  std::map<std::string, uint64_t> states_entered, causes;
  uint64_t transitions_dropped = 0;
  /// The drivers' I/O threads over the whole run: command-to-wire (the loop's push_setpoint to
  /// the write(2) on the serial fd) and each thread's timed wake-up lateness.
  LatencyHistogram command_to_wire, autopilot_wakeup, gimbal_wakeup;
  bool autopilot_fifo = false, gimbal_fifo = false;
  uint64_t log_written = 0, log_dropped = 0;
};

/// Runs the loop for warm-up plus duration; iceoryx's runtime must be initialised (RouDi up).
RtLoopBenchResult run_rt_loop_bench(const RtLoopBenchOptions& options,
                                    const control::ControlConfig& config = {});

}  // namespace homeward::hil
