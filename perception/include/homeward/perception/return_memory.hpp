#pragma once
// The memory manager of the return (issue #5, item 3): the landmarks of the privileged vertices
// around the trunk stay resident, the ones ahead in the direction of travel are loaded before
// localization needs them, and the ones behind are evicted, so that memory stays flat however
// long the route is and the localization thread never reads the disk on its critical path.
//
// The graph's structure is read-only during the return; the landmarks move out of the graph's
// vertices into this cache when it is made, so that the loader thread and the localization
// thread share only the cache, under its mutex. Landmarks that were never stored (a full disk
// during the learn phase) are pinned: evicting them would lose them.
//
// background = false loads on the caller's thread inside want(), for the bench's deterministic
// lockstep mode and for replay: the same policy, without the thread.

#include <condition_variable>
#include <cstdint>
#include <map>
#include <memory>
#include <mutex>
#include <set>
#include <string>
#include <thread>
#include <vector>

#include "homeward/perception/pose_graph.hpp"

namespace homeward::perception {

struct ReturnMemoryStats {
  uint64_t loads = 0;      // records read from disk into the cache
  uint64_t evictions = 0;  // vertices dropped from the cache
  uint64_t misses = 0;     // a vertex localization wanted was not resident (counted by users)
  std::size_t resident = 0;
};

/// What to keep resident around the trunk, most urgent first: the trunk, then outwards
/// alternately ahead (in the direction of travel) and behind, `ahead` and `behind` vertices
/// deep, the deeper ahead ones last.
std::vector<uint64_t> prefetch_order(const PoseGraph& graph, uint64_t trunk, bool towards_start,
                                     int ahead, int behind);

class ReturnMemory {
 public:
  ReturnMemory(PoseGraph& graph, std::string map_dir, bool background);
  ~ReturnMemory();
  ReturnMemory(const ReturnMemory&) = delete;
  ReturnMemory& operator=(const ReturnMemory&) = delete;

  /// The vertices to keep resident, most urgent first (they load in that order); every other
  /// stored vertex is evicted. Background: returns at once.
  void want(std::vector<uint64_t> ids);
  /// The landmarks if resident, else null (and nothing is read).
  std::shared_ptr<const StereoLandmarks> resident(uint64_t id) const;
  /// Reads a vertex's landmarks now, without caching them (the placement search, which tries
  /// the whole route once and must not grow the cache). Null if unreadable (see problems()).
  std::shared_ptr<const StereoLandmarks> read_now(uint64_t id);
  /// Blocks until the loader has done the last want() (tests and benchmarks).
  void wait_idle();
  /// Every one of these vertices that can be read is resident (unreadable ones, and ones
  /// never stored and not in memory, do not count against it).
  bool all_resident(const std::vector<uint64_t>& ids) const;

  void count_miss();
  ReturnMemoryStats stats() const;
  /// One line per record that could not be read back: path, offset, what is wrong.
  std::vector<std::string> problems() const;

 private:
  void loader();
  /// Loads what the current wish list lacks; called with lock held, releases it around I/O.
  void load_wanted(std::unique_lock<std::mutex>& lock);
  std::shared_ptr<const StereoLandmarks> read(uint64_t id, const RecordLocation& where);

  const PoseGraph& graph_;
  const std::string dir_;
  mutable std::mutex mutex_;
  std::condition_variable wake_;
  std::condition_variable idle_;
  std::map<uint64_t, std::shared_ptr<const StereoLandmarks>> cache_;
  std::set<uint64_t> pinned_;  // never stored: cannot be evicted
  std::set<uint64_t> unreadable_;
  std::vector<uint64_t> wanted_;
  uint64_t generation_ = 0;
  uint64_t done_generation_ = 0;
  bool stop_ = false;
  ReturnMemoryStats stats_;
  std::vector<std::string> problems_;
  std::thread thread_;
};

}  // namespace homeward::perception
