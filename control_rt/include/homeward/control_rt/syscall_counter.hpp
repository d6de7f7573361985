#pragma once
// Counts one thread's system calls with the kernel's own syscall tracepoints through
// perf_event_open(2): all of them (raw_syscalls:sys_enter), futex(2), clock_nanosleep(2) and
// write(2). Needs tracefs (mounted here if it is not) and the privilege to open tracepoint events
// (root, or perf_event_paranoid <= 1); where that is missing, available() is false and why() says
// so.

#include <cstdint>
#include <string>

namespace homeward::control {

class SyscallCounter {
 public:
  /// Opens the counters for thread tid (the calling thread's kernel id when 0).
  explicit SyscallCounter(int tid = 0);
  ~SyscallCounter();
  SyscallCounter(const SyscallCounter&) = delete;
  SyscallCounter& operator=(const SyscallCounter&) = delete;

  bool available() const { return available_; }
  const std::string& why() const { return why_; }
  void reset();
  void enable();
  void disable();
  /// All system calls, including the one ioctl that disable() makes on this thread.
  uint64_t total() const;
  uint64_t futex() const;
  uint64_t clock_nanosleep() const;
  /// write(2): the loop's one per setpoint, to wake the autopilot's I/O thread (WakeSignal).
  uint64_t write() const;

 private:
  int fd_total_ = -1;
  int fd_futex_ = -1;
  int fd_sleep_ = -1;
  int fd_write_ = -1;
  bool available_ = false;
  std::string why_;
};

}  // namespace homeward::control
