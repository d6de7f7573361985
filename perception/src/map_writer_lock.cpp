#include "homeward/perception/map_writer_lock.hpp"

#include <fcntl.h>
#include <sys/file.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <string>

namespace homeward::perception {
namespace fs = std::filesystem;

namespace {

// The pid the holder wrote into the lock file; 0 if it cannot be read (it may be writing it).
pid_t read_holder(int fd) {
  char text[32] = {};
  const ssize_t n = ::pread(fd, text, sizeof(text) - 1, 0);
  if (n <= 0) {
    return 0;
  }
  char* end = nullptr;
  const long pid = std::strtol(text, &end, 10);
  return pid > 0 && end != text ? static_cast<pid_t>(pid) : 0;
}

[[noreturn]] void fail(const std::string& what, int fd, bool busy = false, pid_t holder = 0) {
  if (fd >= 0) {
    ::close(fd);
  }
  throw MapLockError(what, busy, holder);
}

}  // namespace

std::string MapWriterLock::lock_path(const std::string& map_dir) {
  fs::path dir = fs::absolute(fs::path(map_dir)).lexically_normal();
  if (!dir.has_filename()) {
    dir = dir.parent_path();  // "map/" names "map"
  }
  // Appended piecewise: "." + name + ".lock" trips GCC 12's -Wrestrict false positive.
  std::string name(".");
  name.append(dir.filename().string()).append(".lock");
  return (dir.parent_path() / name).string();
}

MapWriterLock::MapWriterLock(const std::string& map_dir) : path_(lock_path(map_dir)) {
  std::error_code ec;
  fs::create_directories(fs::path(path_).parent_path(), ec);
  if (ec) {
    fail(map_dir + ": the map's directory cannot be created: " + ec.message(), -1);
  }
  // O_NOFOLLOW: a symbolic link planted at the lock's name is refused, not followed to a file
  // this process would then truncate.
  const int fd = ::open(path_.c_str(), O_RDWR | O_CREAT | O_NOFOLLOW | O_CLOEXEC, 0644);
  if (fd < 0) {
    fail(map_dir + ": cannot take the map's writer lock " + path_ + ": " + std::strerror(errno),
         -1);
  }
  struct stat st {};
  if (::fstat(fd, &st) != 0 || !S_ISREG(st.st_mode)) {
    fail(map_dir + ": the map's writer lock " + path_ + " is not a regular file", fd);
  }
  if (::flock(fd, LOCK_EX | LOCK_NB) != 0) {
    const int err = errno;
    if (err == EWOULDBLOCK) {
      const pid_t holder = read_holder(fd);
      fail(map_dir + " is being written by another process (" +
               (holder > 0 ? "pid " + std::to_string(holder) : std::string("pid unknown")) +
               ", holding " + path_ + "); a map has one writer at a time",
           fd, true, holder);
    }
    fail(map_dir + ": cannot lock " + path_ + ": " + std::strerror(err), fd);
  }
  // Ours now: say who holds it, for the next one refused.
  const std::string pid = std::to_string(static_cast<long>(::getpid())) + "\n";
  if (::ftruncate(fd, 0) != 0 ||
      ::pwrite(fd, pid.data(), pid.size(), 0) != static_cast<ssize_t>(pid.size())) {
    fail(map_dir + ": cannot write the map's writer lock " + path_ + ": " + std::strerror(errno),
         fd);
  }
  fd_ = fd;
}

MapWriterLock::~MapWriterLock() {
  if (fd_ >= 0) {
    ::close(fd_);  // drops the flock
  }
}

}  // namespace homeward::perception
