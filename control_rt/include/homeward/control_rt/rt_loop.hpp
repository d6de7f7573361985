#pragma once
// The hard-real-time loop runner: a thread at SCHED_FIFO with locked memory and a pre-faulted
// stack, optionally pinned to a CPU, waking on absolute CLOCK_MONOTONIC deadlines with
// clock_nanosleep(TIMER_ABSTIME). Each cycle records its wake-up latency (the time past the
// deadline, as cyclictest measures it) and its compute time in fixed histograms.
//
// After a stall longer than a period the loop does not run the missed cycles back to back: like
// cyclictest it skips to the next deadline in the future, and counts every skipped period as a
// deadline miss. A cycle whose compute ends after the next deadline is a miss too.
//
// Without the privileges (not root, no CAP_SYS_NICE / RLIMIT_RTPRIO, RLIMIT_MEMLOCK too low) it
// runs with normal scheduling and says so once, in warning().

#include <atomic>
#include <cstdint>
#include <string>
#include <thread>

#include "homeward/common/latency_histogram.hpp"

namespace homeward::control {

struct RtLoopOptions {
  double rate_hz = 50.0;
  int priority = 80;
  int cpu = -1;
  bool lock_memory = true;
  int prefault_stack_kib = 256;
  /// Hold /dev/cpu_dma_latency at 0 while the loop runs, keeping the CPUs out of deep idle
  /// states whose exit latency would add to every wake-up (as cyclictest does by default).
  bool cpu_dma_latency_zero = true;
  uint64_t max_cycles = 0;  // 0: until stop()
  /// Cycles at the start that are not recorded (caches, page tables and first-time paths).
  uint64_t warmup_cycles = 0;
};

struct RtLoopStats {
  uint64_t cycles = 0;           // recorded (after warm-up)
  uint64_t deadline_misses = 0;  // late computes plus skipped periods
  uint64_t skipped_periods = 0;
  LatencyHistogram wakeup;
  LatencyHistogram compute;
  bool realtime = false;  // SCHED_FIFO was granted
  bool memory_locked = false;
  int tid = 0;  // the loop thread's kernel id
};

/// One cycle's work, called from the loop thread only. A class rather than a std::function, so
/// that the call is one virtual dispatch to an object whose state was all allocated before the
/// first cycle, and the benchmark measures the very body the process runs (wrapping it).
class LoopBody {
 public:
  virtual void cycle(int64_t now_ns, int64_t deadline_ns) = 0;
  /// Around the recorded (steady-state) cycles, on the loop thread: where a test or the
  /// benchmark opens and closes its per-thread counters.
  virtual void steady_state_begin() {}
  virtual void steady_state_end() {}

 protected:
  ~LoopBody() = default;
};

class RtLoop {
 public:
  /// The body outlives the loop.
  RtLoop(const RtLoopOptions& options, LoopBody& body);
  ~RtLoop();
  RtLoop(const RtLoop&) = delete;
  RtLoop& operator=(const RtLoop&) = delete;

  void start();
  void stop();
  /// Waits until max_cycles have run (or stop()).
  void join();
  bool running() const { return running_.load(); }

  /// Valid after join() or stop().
  const RtLoopStats& stats() const { return stats_; }
  /// What the loop could not get (SCHED_FIFO, mlock, pinning), empty until the loop thread has
  /// finished setting itself up: the thread writes it, the owner reads it once published.
  const std::string& warning() const;

 private:
  void run();
  void prepare();

  RtLoopOptions options_;
  LoopBody& body_;
  RtLoopStats stats_;
  std::string warning_;
  std::atomic<bool> prepared_{false};  // release after warning_ is written, acquire to read it
  int dma_latency_fd_ = -1;
  std::atomic<bool> running_{false};
  std::atomic<bool> stop_{false};
  std::thread thread_;
};

}  // namespace homeward::control
