// A power cut's witness, preloaded (LD_PRELOAD) into a process whose files are to lose, at the
// cut, everything not yet flushed: each successful fdatasync or fsync appends "PATH SIZE" to
// $HOMEWARD_POWER_CUT_LOG, SIZE being the file's size before the call (bytes written while the
// call runs may not be covered by it). After killing the process, the test truncates each file to
// its last logged size: what a disk holds after the power goes, at worst.
//
// $HOMEWARD_SYNC_DELAY_MS, if set, makes each flush take that long first: a companion's eMMC
// (50-500 ms), to measure what a flush on the frame thread costs (homeward-mission preloaded
// with it: report.json's timing.handover_frame_ms).

#include <dlfcn.h>
#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <ctime>

namespace {

using SyncFn = int (*)(int);

void note(int fd, off_t size) {
  const char* log = std::getenv("HOMEWARD_POWER_CUT_LOG");
  if (log == nullptr) {
    return;
  }
  char link[64];
  std::snprintf(link, sizeof(link), "/proc/self/fd/%d", fd);
  char path[4096];
  const ssize_t n = ::readlink(link, path, sizeof(path) - 1);
  if (n <= 0) {
    return;
  }
  path[n] = '\0';
  char line[4200];
  const int len =
      std::snprintf(line, sizeof(line), "%s %lld\n", path, static_cast<long long>(size));
  const int out = ::open(log, O_WRONLY | O_APPEND | O_CREAT | O_CLOEXEC, 0644);
  if (out >= 0) {
    (void)!::write(out, line, static_cast<std::size_t>(len));  // one write: one whole line
    ::close(out);
  }
}

int witnessed(const char* name, int fd) {
  static thread_local bool inside = false;
  const auto real = reinterpret_cast<SyncFn>(::dlsym(RTLD_NEXT, name));
  if (const char* delay = std::getenv("HOMEWARD_SYNC_DELAY_MS"); delay != nullptr && !inside) {
    const long ms = std::strtol(delay, nullptr, 10);
    const timespec ts{ms / 1000, (ms % 1000) * 1000000L};
    ::nanosleep(&ts, nullptr);
  }
  struct stat st {};
  const bool regular = !inside && ::fstat(fd, &st) == 0 && S_ISREG(st.st_mode);
  const int rc = real(fd);
  if (rc == 0 && regular) {
    inside = true;
    note(fd, st.st_size);
    inside = false;
  }
  return rc;
}

}  // namespace

extern "C" int fdatasync(int fd) { return witnessed("fdatasync", fd); }
extern "C" int fsync(int fd) { return witnessed("fsync", fd); }
