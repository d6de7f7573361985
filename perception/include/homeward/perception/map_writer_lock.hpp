#pragma once
// One writer per map. Every process that writes a map directory (homeward-perception, a
// homeward-replay learn or append) holds an exclusive flock(2) on a lock file beside it,
// PARENT/.NAME.lock, for as long as it may write; a second writer is refused, naming the
// holder's pid. The lock lives beside the directory, not in it, so that it holds across the
// moves a writer makes: a new map written under a temporary name and renamed into place, or an
// earlier route's map moved aside before a new one begins. The kernel drops the lock when its
// holder exits, however it exits (a crash, SIGKILL), so a stale lock file is never an obstacle:
// it is reused, never deleted (deleting it would let two writers lock two different files).

#include <sys/types.h>

#include <stdexcept>
#include <string>

namespace homeward::perception {

/// Why a map's lock could not be taken: another holds it (busy, with its pid when known), or
/// the lock file cannot be made (a read-only disk, no permission).
class MapLockError : public std::runtime_error {
 public:
  MapLockError(const std::string& what, bool busy, pid_t holder)
      : std::runtime_error(what), busy_(busy), holder_(holder) {}
  bool busy() const { return busy_; }
  pid_t holder() const { return holder_; }  // 0 when not known

 private:
  bool busy_;
  pid_t holder_;
};

class MapWriterLock {
 public:
  /// Takes map_dir's lock at once (never waits), creating its parent directory if need be.
  /// Throws MapLockError.
  explicit MapWriterLock(const std::string& map_dir);
  ~MapWriterLock();
  MapWriterLock(const MapWriterLock&) = delete;
  MapWriterLock& operator=(const MapWriterLock&) = delete;

  /// PARENT/.NAME.lock for map_dir (a trailing slash and "." segments do not change it).
  static std::string lock_path(const std::string& map_dir);
  const std::string& path() const { return path_; }

 private:
  std::string path_;
  int fd_ = -1;
};

}  // namespace homeward::perception
