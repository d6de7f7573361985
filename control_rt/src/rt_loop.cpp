#include "homeward/control_rt/rt_loop.hpp"

#include <fcntl.h>
#include <sys/mman.h>
#include <sys/syscall.h>
#include <time.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>

#include "homeward/common/clock.hpp"
#include "homeward/common/realtime_thread.hpp"

namespace homeward::control {
namespace {

timespec to_timespec(int64_t ns) {
  return timespec{static_cast<time_t>(ns / kNsPerSecond), static_cast<long>(ns % kNsPerSecond)};
}

// Touches the stack the loop will use, so that its pages are mapped (and, with mlockall, locked)
// before the first deadline rather than faulted in during one.
__attribute__((noinline)) void prefault_stack(int kib) {
  volatile unsigned char* buffer =
      static_cast<volatile unsigned char*>(alloca(static_cast<std::size_t>(kib) * 1024));
  for (int i = 0; i < kib * 1024; i += 4096) {
    buffer[i] = 0;
  }
}

}  // namespace

RtLoop::RtLoop(const RtLoopOptions& options, LoopBody& body) : options_(options), body_(body) {}

RtLoop::~RtLoop() { stop(); }

void RtLoop::start() {
  if (running_.exchange(true)) {
    return;
  }
  stop_ = false;
  prepared_.store(false, std::memory_order_relaxed);
  warning_.clear();  // before the thread exists: nothing else reads or writes it now
  thread_ = std::thread([this] { run(); });
}

void RtLoop::stop() {
  stop_ = true;
  join();
}

void RtLoop::join() {
  if (thread_.joinable()) {
    thread_.join();
  }
  running_ = false;
}

void RtLoop::prepare() {
  stats_.tid = static_cast<int>(syscall(SYS_gettid));
  if (options_.cpu_dma_latency_zero) {
    // The PM QoS request lasts while the file stays open (kernel Documentation/power/pm_qos).
    dma_latency_fd_ = open("/dev/cpu_dma_latency", O_WRONLY | O_CLOEXEC);
    const int32_t zero = 0;
    if (dma_latency_fd_ < 0 || write(dma_latency_fd_, &zero, sizeof(zero)) != sizeof(zero)) {
      warning_ += "cannot hold /dev/cpu_dma_latency at 0; ";
    }
  }
  if (options_.lock_memory) {
    if (mlockall(MCL_CURRENT | MCL_FUTURE) == 0) {
      stats_.memory_locked = true;
    } else {
      warning_ += std::string("mlockall failed (") + std::strerror(errno) +
                  "): page faults may stall the loop; ";
    }
  }
  prefault_stack(options_.prefault_stack_kib);
  // The same grant the drivers' I/O threads ask for (realtime_thread.hpp): the CPU, then FIFO.
  const RealtimeGrant grant = make_current_thread_realtime(options_.priority, options_.cpu);
  stats_.realtime = grant.fifo;
  warning_ += grant.why_not;
  if (!grant.fifo) {
    warning_ += "running with normal scheduling, latency is not bounded; ";
  }
}

const std::string& RtLoop::warning() const {
  static const std::string kNotYet;
  return prepared_.load(std::memory_order_acquire) ? warning_ : kNotYet;
}

void RtLoop::run() {
  prepare();
  prepared_.store(true, std::memory_order_release);
  const int64_t period = static_cast<int64_t>(1e9 / options_.rate_hz);
  int64_t deadline = monotonic_now_ns() + period;
  uint64_t cycle = 0;
  bool steady = false;
  while (!stop_.load(std::memory_order_relaxed)) {
    if (options_.max_cycles > 0 && cycle >= options_.warmup_cycles + options_.max_cycles) {
      break;
    }
    const timespec ts = to_timespec(deadline);
    while (clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME, &ts, nullptr) == EINTR) {
    }
    const int64_t woke = monotonic_now_ns();
    if (!steady && cycle >= options_.warmup_cycles) {
      steady = true;
      body_.steady_state_begin();
    }
    body_.cycle(woke, deadline);
    const int64_t done = monotonic_now_ns();
    const int64_t next = deadline + period;
    if (steady) {
      stats_.wakeup.record(woke - deadline);
      stats_.compute.record(done - woke);
      ++stats_.cycles;
    }
    deadline = next;
    // A compute that ends after the next deadline misses it. After a stall the loop skips to
    // the next deadline in the future instead of running late cycles back to back; every
    // skipped period counts as a missed deadline.
    while (deadline <= done) {
      deadline += period;
      if (steady) {
        ++stats_.skipped_periods;
        ++stats_.deadline_misses;
      }
    }
    ++cycle;
  }
  if (steady) {
    body_.steady_state_end();
  }
  if (dma_latency_fd_ >= 0) {
    close(dma_latency_fd_);
    dma_latency_fd_ = -1;
  }
}

}  // namespace homeward::control
