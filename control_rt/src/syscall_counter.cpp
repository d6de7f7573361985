#include "homeward/control_rt/syscall_counter.hpp"

#include <linux/perf_event.h>
#include <sys/ioctl.h>
#include <sys/mount.h>
#include <sys/stat.h>
#include <sys/syscall.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <fstream>

namespace homeward::control {
namespace {

std::string tracefs() {
  for (const char* dir : {"/sys/kernel/tracing", "/sys/kernel/debug/tracing"}) {
    struct stat st {};
    if (stat((std::string(dir) + "/events").c_str(), &st) == 0) {
      return dir;
    }
  }
  // Not mounted: mount it where the kernel expects it (root only; harmless if it fails).
  if (mount("nodev", "/sys/kernel/tracing", "tracefs", 0, nullptr) == 0) {
    return "/sys/kernel/tracing";
  }
  return "";
}

long tracepoint_id(const std::string& root, const std::string& event) {
  std::ifstream in(root + "/events/" + event + "/id");
  long id = -1;
  in >> id;
  return in ? id : -1;
}

int open_counter(long id, int tid) {
  perf_event_attr attr{};
  attr.type = PERF_TYPE_TRACEPOINT;
  attr.size = sizeof(attr);
  attr.config = static_cast<uint64_t>(id);
  attr.disabled = 1;
  attr.exclude_kernel = 0;
  return static_cast<int>(syscall(SYS_perf_event_open, &attr, tid, -1, -1, 0));
}

uint64_t read_counter(int fd) {
  uint64_t v = 0;
  if (fd < 0 || read(fd, &v, sizeof(v)) != static_cast<ssize_t>(sizeof(v))) {
    return 0;
  }
  return v;
}

}  // namespace

SyscallCounter::SyscallCounter(int tid) {
  if (tid == 0) {
    tid = static_cast<int>(syscall(SYS_gettid));
  }
  const std::string root = tracefs();
  if (root.empty()) {
    why_ = "tracefs is not available";
    return;
  }
  const long all = tracepoint_id(root, "raw_syscalls/sys_enter");
  const long futex = tracepoint_id(root, "syscalls/sys_enter_futex");
  const long sleep = tracepoint_id(root, "syscalls/sys_enter_clock_nanosleep");
  const long write = tracepoint_id(root, "syscalls/sys_enter_write");
  if (all < 0 || futex < 0 || sleep < 0 || write < 0) {
    why_ = "the syscall tracepoints are not in " + root;
    return;
  }
  fd_total_ = open_counter(all, tid);
  fd_futex_ = open_counter(futex, tid);
  fd_sleep_ = open_counter(sleep, tid);
  fd_write_ = open_counter(write, tid);
  if (fd_total_ < 0 || fd_futex_ < 0 || fd_sleep_ < 0 || fd_write_ < 0) {
    why_ = std::string("perf_event_open: ") + std::strerror(errno);
    return;
  }
  available_ = true;
}

SyscallCounter::~SyscallCounter() {
  for (int fd : {fd_total_, fd_futex_, fd_sleep_, fd_write_}) {
    if (fd >= 0) {
      close(fd);
    }
  }
}

void SyscallCounter::reset() {
  for (int fd : {fd_total_, fd_futex_, fd_sleep_, fd_write_}) {
    if (fd >= 0) {
      ioctl(fd, PERF_EVENT_IOC_RESET, 0);
    }
  }
}

// The total counter is enabled last and disabled first, so that of the counters' own ioctls
// only the one that disables it is counted (its entry precedes the disabling).
void SyscallCounter::enable() {
  for (int fd : {fd_futex_, fd_sleep_, fd_write_, fd_total_}) {
    if (fd >= 0) {
      ioctl(fd, PERF_EVENT_IOC_ENABLE, 0);
    }
  }
}

void SyscallCounter::disable() {
  for (int fd : {fd_total_, fd_futex_, fd_sleep_, fd_write_}) {
    if (fd >= 0) {
      ioctl(fd, PERF_EVENT_IOC_DISABLE, 0);
    }
  }
}

uint64_t SyscallCounter::total() const { return read_counter(fd_total_); }
uint64_t SyscallCounter::futex() const { return read_counter(fd_futex_); }
uint64_t SyscallCounter::clock_nanosleep() const { return read_counter(fd_sleep_); }
uint64_t SyscallCounter::write() const { return read_counter(fd_write_); }

}  // namespace homeward::control
