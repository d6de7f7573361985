#pragma once
// Making the calling thread real-time: SCHED_FIFO at a priority, optionally pinned to a CPU.
// Shared by the control loop's runner and the drivers' I/O threads (which run below the loop,
// so that a setpoint the loop wrote goes to the wire at once and never waits behind a
// best-effort thread).

#include <string>

namespace homeward {

struct RealtimeGrant {
  bool fifo = false;    // SCHED_FIFO was granted
  bool pinned = false;  // the CPU affinity was set
  std::string why_not;  // what could not be had, empty when all was
};

/// priority 0 leaves the thread under the default scheduler (nothing is asked); cpu -1 leaves
/// it free to run anywhere.
RealtimeGrant make_current_thread_realtime(int priority, int cpu);

}  // namespace homeward
